"""Invariants along FMU trajectories: energy balance, the no-slip constraints and eq. (7) from the
outputs, and the steering behaviour of §7 (trailing alignment, opposite flips, singular final
states with bounded torques)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from reference import kinematics as K
from reference.params import DEFAULT
from reference.scenarios import SCENARIOS
from traj_common import fmu_run

ALL = ["fig6a", "fig6b", "fig7p", "fig9p", "torque_const", "torque_steps"]


def test_energy_balance_constant_torque(fmu):
    """Constant torques: T(t) - T(0) = tau . (theta_x(t) - theta_x(0)) to 1e-6 J."""
    sc = SCENARIOS["torque_const"]
    out, _ = fmu_run(fmu, "torque_const")
    tau = np.array(sc.torques[0][1])
    dT = out["kinetic_energy"] - out["kinetic_energy"][0]
    W = (out["theta_x"] - out["theta_x"][0]) @ tau
    err = np.max(np.abs(dT - W))
    print(f"\nenergy balance: max |dT - W| = {err:.2e} J (T_end = {out['kinetic_energy'][-1]:.3f} J)")
    assert err <= 1e-6
    assert out["kinetic_energy"][-1] > 0.1           # it did move
    assert np.allclose(out["power"], out["theta_x_dot"] @ tau, rtol=1e-12, atol=1e-14)


def test_energy_balance_piecewise_torque(fmu):
    """Piecewise-constant torques: sum over pieces of tau_k . delta theta_x."""
    sc = SCENARIOS["torque_steps"]
    out, _ = fmu_run(fmu, "torque_steps")
    t = out["t"]
    W = np.zeros_like(t)
    starts = [p[0] for p in sc.torques] + [math.inf]
    for k, (t0, tau) in enumerate(sc.torques):
        i0 = int(np.searchsorted(t, t0))
        m = (t >= t0) & (t <= starts[k + 1])
        W[m] = W[i0] + (out["theta_x"][m] - out["theta_x"][i0]) @ np.array(tau)
    dT = out["kinetic_energy"] - out["kinetic_energy"][0]
    assert np.max(np.abs(dT - W)) <= 1e-6


@pytest.mark.parametrize("sc_id", ALL)
def test_constraints_hold_along_trajectory(fmu, sc_id):
    """theta_s_dot = J_ins pdot, theta_x_dot = J_inx pdot (eqs 2, 3), eq. (7) for the
    accelerations and v_body = R^T v, at every sample, from the outputs alone."""
    out, _ = fmu_run(fmu, sc_id)
    worst = 0.0
    which = None
    for j in range(0, len(out["t"]), 4):
        phi, ts, v, a = out["phi"][j], out["theta_s"][j], out["v"][j], out["a"][j]
        A = K.A_stack(phi, ts, DEFAULT)
        scale = max(1e-12, np.max(np.abs(A)) * np.max(np.abs(v)))
        e1 = np.max(np.abs(out["theta_s_dot"][j] - A[3:] @ v)) / scale
        e2 = np.max(np.abs(out["theta_x_dot"][j] - A[:3] @ v)) / scale
        qxdd, qsdd = K.joint_accelerations(phi, ts, v, a, DEFAULT)
        # scale of the terms of eq. (7): A pdd, and inside g_cs products of size
        # |A|^2 |v|^2 min(r, d), which cancel near the aligned (singular) states
        acc_scale = max(1e-12, np.max(np.abs(A)) * np.max(np.abs(a)),
                        (np.max(np.abs(A)) * np.max(np.abs(v))) ** 2 * min(DEFAULT.r, DEFAULT.d))
        e3 = np.max(np.abs(np.concatenate([out["theta_x_ddot"][j] - qxdd,
                                           out["theta_s_ddot"][j] - qsdd]))) / acc_scale
        e4 = np.max(np.abs(out["v_body"][j] - K.body_velocity(phi, v))) / max(1e-12, np.max(np.abs(v)))
        e5 = abs(out["power"][j] - out["tau_applied"][j] @ out["theta_x_dot"][j]) / max(
            1e-12, np.abs(out["tau_applied"][j]).max() * np.abs(out["theta_x_dot"][j]).max())
        errs = (e1, e2, e3, e4, e5)
        if max(errs) > worst:
            worst, which = max(errs), (float(out["t"][j]), errs)
    assert worst <= 1e-9, (worst, "at t, (ts_dot, tx_dot, eq7, v_body, power):", which)


def test_pure_translation_keeps_steering(fmu):
    """Invariant 1: theta_s does not change under pure translation with every a_i perp v."""
    out, _ = fmu_run(fmu, "fig6a")
    assert np.max(np.abs(out["theta_s"])) < 1e-9
    assert np.max(np.abs(out["theta_s_dot"])) < 1e-9


def test_trailing_alignment_fig6b(fmu):
    """Invariant 2: after a travel of a few d each caster trails (w_i parallel to v)."""
    out, _ = fmu_run(fmu, "fig6b")
    t, ts, v = out["t"], out["theta_s"], out["v"]
    j = int(np.searchsorted(t, 2.0))
    for jj in (j, len(t) - 1):
        w = K.w_vec(out["phi"][jj], ts[jj])
        cosang = (w @ v[jj, :2]) / np.linalg.norm(v[jj, :2])
        assert np.all(cosang > math.cos(math.radians(1.0))), cosang   # trailing, not leading
    # tan(dtheta/2) decays with travelled distance: monotone after the transient
    dev = np.abs(np.tan((ts[:, 0] - ts[-1, 0]) / 2))
    k0 = int(np.searchsorted(t, 0.5))
    assert np.all(np.diff(dev[k0:j]) <= 1e-12)


def test_opposite_flips_fig9p(fmu):
    """fig9p: theta_s2 turns +180 deg, theta_s3 -180 deg (opposite directions), theta_s1 -180 deg."""
    out, _ = fmu_run(fmu, "fig9p")
    delta = np.degrees(out["theta_s"][-1] - out["theta_s"][0])
    assert delta[1] == pytest.approx(180.0, abs=1.0)
    assert delta[2] == pytest.approx(-180.0, abs=1.0)
    assert delta[0] == pytest.approx(-180.0, abs=1.0)


@pytest.mark.parametrize("sc_id", ["fig6b", "fig7p", "fig9p"])
def test_singular_final_state_bounded_torque(fmu, sc_id):
    """Invariant 3: straight-line motion ends singular (det -> 0); DLS keeps torques bounded."""
    out, _ = fmu_run(fmu, sc_id)
    det = out["det_J_inx"]
    assert abs(det[-1]) < 1e-2 * abs(det[0]), (det[0], det[-1])
    d_ref = K.det_J_inx(out["phi"][-1], out["theta_s"][-1])
    assert abs(det[-1] - d_ref) <= 1e-9 * DEFAULT.h / DEFAULT.r**3
    assert np.all(np.isfinite(out["tau_applied"]))
    assert np.max(np.abs(out["tau_applied"])) < 3.0
