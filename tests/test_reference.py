"""The reference itself: pinned against c3p-model.md §8, checked against the independent sympy
derivation (Kane with 6 nonholonomic constraints; Lagrange + projection), and the reference
simulation against the §7 reference outcomes.  None of this needs the FMU."""
from __future__ import annotations

import math

import numpy as np
import pytest

from reference import kinematics as K
from reference import closed_form as C
from reference import inverse as INV
from reference import dynamics_sympy as DS
from reference.params import DEFAULT, random_params
from reference.spec_values import STATES, VALUES, TAU, PDD_DES, LAMBDA2
from reference.scenarios import SCENARIOS
from reference.simulate import simulate


def close_spec(actual, expected, what):
    """Spec §8 numbers have 13 significant digits; exact zeros print as ~1e-17 round-off."""
    a = np.asarray(actual, float)
    e = np.asarray(expected, float)
    scale = max(np.max(np.abs(e)), 1e-300)
    err = np.abs(a - e)
    ok = err <= 2e-12 * np.abs(e) + 1e-12 * scale
    assert ok.all(), f"{what}: max err {err.max():.3e}\nactual={a}\nexpected={e}"


def _state(ts_name):
    s = STATES[ts_name]
    q = np.array(s["q"])
    return q, np.array(s["pdot"])


# ---------------------------------------------------------------- §8 reference values
@pytest.mark.parametrize("name", ["TS1", "TS2", "TS3"])
def test_spec_section8_values(name):
    q, pd = _state(name)
    V = VALUES[name]
    phi, ts = q[2], q[3:6]
    close_spec(K.J_inx(phi, ts), V["J_inx"], "J_inx")
    close_spec(K.J_ins(phi, ts), V["J_ins"], "J_ins")
    det = K.det_J_inx(phi, ts)
    assert abs(det - V["det"]) <= 2e-12 * abs(V["det"]) + 1e-9, (det, V["det"])
    close_spec(C.M_r(phi, ts), V["M_r"], "M_r")
    close_spec(C.h_r(phi, ts, pd), V["h_r"], "h_r")
    close_spec(K.g_cs(phi, ts, pd), V["g_cs"], "g_cs")
    close_spec(K.J_ins(phi, ts) @ pd, V["qsdot"], "qsdot")
    close_spec(K.J_inx(phi, ts) @ pd, V["qxdot"], "qxdot")
    close_spec(C.forward_dynamics(phi, ts, pd, TAU), V["pdd_fwd"], "forward pdd")
    tau = INV.dls_tau(phi, ts, pd, PDD_DES, LAMBDA2)
    close_spec(tau, V["tau_dls"], "DLS tau")
    close_spec(C.forward_dynamics(phi, ts, pd, tau), V["pdd_achieved"], "achieved pdd")
    for T in (C.kinetic_energy_reduced(phi, ts, pd), C.kinetic_energy_bodies(phi, ts, pd)):
        assert abs(T - V["T"]) <= 2e-12 * V["T"], (T, V["T"])


def test_spec_section8_unconstrained_M_and_C():
    """TS2 9x9 M(q) and the velocity term G(q, S pdot) of eq. (12), from the sympy Lagrangian."""
    q, pd = _state("TS2")
    S, _ = DS.speeds(q[2], q[3:6], pd, X=q[0], Y=q[1], tx=q[6:9])
    M, G, T = DS.lagrange_M_G_T(q[2], q[3:6], S @ pd, X=q[0], Y=q[1], tx=q[6:9])
    close_spec(M, VALUES["TS2"]["M9"], "9x9 M")
    close_spec(G, VALUES["TS2"]["C9"], "C(q, qdot)")
    assert abs(T - VALUES["TS2"]["T"]) <= 2e-12 * VALUES["TS2"]["T"]
    # wheel rows of M are [0 ... 0, I_wx I3] (spec §4)
    assert np.all(M[6:, :6] == 0) and np.allclose(M[6:, 6:], DEFAULT.I_wx * np.eye(3), rtol=1e-15)


def test_derived_leg_constants():
    P = DEFAULT
    assert P.k_w == pytest.approx(1.75, rel=1e-15)
    assert P.k_a == pytest.approx(1.0, rel=1e-15)
    assert P.k_c == pytest.approx(12.5, rel=1e-15)


# ---------------------------------------------------------------- vs the sympy derivation
def _random_cases(n, seed):
    rng = np.random.default_rng(seed)
    for k in range(n):
        P = DEFAULT if k % 2 == 0 else random_params(rng)
        X, Y = rng.uniform(-3, 3, 2)
        phi = rng.uniform(-math.pi, math.pi)
        ts = rng.uniform(-2 * math.pi, 2 * math.pi, 3)
        tx = rng.uniform(-10, 10, 3)
        pd = rng.normal(0, 0.5, 3)
        tau = rng.normal(0, 1, 3)
        yield P, X, Y, phi, ts, tx, pd, tau


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def test_sympy_constraints_give_eqs_2_and_3():
    """The constraint solution of the 3-D no-slip geometry is eqs (2), (3); qdot = S pdot makes the
    contact material points stand still."""
    worst = 0.0
    for P, X, Y, phi, ts, tx, pd, tau in _random_cases(60, 1):
        S, _ = DS.speeds(phi, ts, pd, P, X, Y, tx)
        worst = max(worst, rel(S[3:6], K.J_ins(phi, ts, P)), rel(S[6:9], K.J_inx(phi, ts, P)))
        res = DS.constraint_residual(phi, ts, K.S_matrix(phi, ts, P) @ pd, P, X, Y, tx)
        assert np.max(np.abs(res)) < 1e-14 * (1 + np.max(np.abs(pd)))
    assert worst < 1e-13


def test_closed_form_equals_sympy_projection_and_kane():
    """§5 closed form vs Lagrange+projection (M_r, h_r) and vs Kane's 9 accelerations; eq. (7)
    against Kane's joint accelerations; kinetic energy three ways."""
    worst = dict(M_r=0.0, h_r=0.0, pdd=0.0, qdd=0.0, T=0.0)
    for P, X, Y, phi, ts, tx, pd, tau in _random_cases(60, 2):
        Mr_s, hr_s = DS.projected(phi, ts, pd, P, X, Y, tx)
        Mr, hr = C.M_r(phi, ts, P), C.h_r(phi, ts, pd, P)
        worst["M_r"] = max(worst["M_r"], rel(Mr, Mr_s))
        worst["h_r"] = max(worst["h_r"], rel(hr, hr_s))
        acc = DS.kane_accelerations(phi, ts, pd, tau, P, X, Y, tx)
        pdd = C.forward_dynamics(phi, ts, pd, tau, P)
        worst["pdd"] = max(worst["pdd"], rel(pdd, acc[:3]))
        qxdd, qsdd = K.joint_accelerations(phi, ts, pd, pdd, P)
        worst["qdd"] = max(worst["qdd"], rel(np.concatenate([qsdd, qxdd]), acc[3:]))
        _, _, T_l = DS.lagrange_M_G_T(phi, ts, K.S_matrix(phi, ts, P) @ pd, P, X, Y, tx)
        T_r = C.kinetic_energy_reduced(phi, ts, pd, P)
        T_b = C.kinetic_energy_bodies(phi, ts, pd, P)
        worst["T"] = max(worst["T"], abs(T_r - T_l) / T_l, abs(T_b - T_l) / T_l)
        # the fast simulation path is the same closed form
        M2, h2, J2, tsd2, txd2 = C.terms(phi, ts, pd, P)
        assert rel(M2, Mr) < 1e-15 and rel(h2, hr) < 1e-14
        assert rel(J2, K.J_inx(phi, ts, P)) < 1e-15
        assert rel(tsd2, K.J_ins(phi, ts, P) @ pd) < 1e-13
    print("closed form vs sympy, worst relative errors:", worst)
    assert max(worst.values()) < 1e-12, worst


def test_M_r_symmetric_positive_definite():
    for P, X, Y, phi, ts, tx, pd, tau in _random_cases(100, 3):
        M = C.M_r(phi, ts, P)
        assert np.allclose(M, M.T, rtol=0, atol=1e-14 * np.abs(M).max())
        assert np.linalg.eigvalsh(M).min() > 0


def test_g_cs_closed_form_equals_definition():
    for P, X, Y, phi, ts, tx, pd, tau in _random_cases(60, 4):
        assert rel(K.g_cs(phi, ts, pd, P), K.g_cs_definition(phi, ts, pd, P)) < 1e-13


def test_eq6_and_forward_kinematics_eq5():
    """A^+ A = I (eq. 5 exact without slip); eq. (6) pdd = J_fx qxdd + J_fs qsdd + A^+ g_cs."""
    for P, X, Y, phi, ts, tx, pd, tau in _random_cases(40, 5):
        qxd = K.J_inx(phi, ts, P) @ pd
        qsd = K.J_ins(phi, ts, P) @ pd
        pd2, resid = K.forward_kinematics(phi, ts, qxd, qsd, P)
        assert rel(pd2, pd) < 1e-13 and np.max(np.abs(resid)) < 1e-12 * np.max(np.abs(qxd))
        pdd = C.forward_dynamics(phi, ts, pd, tau, P)
        qxdd, qsdd = K.joint_accelerations(phi, ts, pd, pdd, P)
        Jfx, Jfs = K.forward_jacobians(phi, ts, P)
        A = K.A_stack(phi, ts, P)
        g = np.linalg.solve(A.T @ A, A.T @ K.g_cs(phi, ts, pd, P))
        assert rel(Jfx @ qxdd + Jfs @ qsdd + g, pdd) < 1e-12
    # slip shows up in the residual
    phi, ts = 0.2, np.radians([10, 70, -40])
    qxd = K.J_inx(phi, ts) @ [0.1, 0.2, 0.3] + np.array([0.0, 0.01, 0.0])
    _, resid = K.forward_kinematics(phi, ts, qxd, K.J_ins(phi, ts) @ [0.1, 0.2, 0.3])
    assert np.linalg.norm(resid) > 1e-3


def test_stacked_jacobian_full_rank():
    rng = np.random.default_rng(6)
    smin = min(
        np.linalg.svd(K.A_stack(rng.uniform(-3, 3), rng.uniform(-4, 4, 3)), compute_uv=False)[-1]
        for _ in range(2000)
    )
    assert smin > 13.0   # spec §2.4: min over a 4-degree grid 13.12


def test_energy_identity():
    """pdot . h_r = 1/2 pdot^T Mr_dot pdot (spec §5): constraint forces do no work."""
    for P, X, Y, phi, ts, tx, pd, tau in _random_cases(40, 7):
        tsd = K.J_ins(phi, ts, P) @ pd
        eps = 1e-30
        Mdot = np.imag(C.M_r(phi + 1j * eps * pd[2], ts + 1j * eps * tsd, P)) / eps
        lhs = pd @ C.h_r(phi, ts, pd, P)
        rhs = 0.5 * pd @ Mdot @ pd
        assert abs(lhs - rhs) <= 1e-12 * (abs(rhs) + np.abs(Mdot).max() * (pd @ pd))


# ---------------------------------------------------------------- §2.2 singularities
def test_det_formula_and_singular_sets():
    rng = np.random.default_rng(8)
    for _ in range(50):
        phi, ts = rng.uniform(-3, 3), rng.uniform(-4, 4, 3)
        d = K.det_J_inx(phi, ts)
        assert abs(d - K.det_J_inx_formula(ts)) <= 1e-12 * max(abs(d), 1e4)
    for deg in ([0, 0, 0], [-45, -45, -45], [30, 210, 30], [-60, 60, 180], [-90, -90, 90]):
        assert abs(K.det_J_inx(0.4, np.radians(deg))) < 1e-9 * 1e4, deg
    ts = np.radians([45, -45, 90])
    assert K.det_J_inx(0.0, ts) == pytest.approx(1.268e4, rel=1e-3)
    assert np.linalg.svd(K.J_inx(0.0, ts), compute_uv=False)[-1] == pytest.approx(14.3, abs=0.05)
    # un-actuated direction at equal angles: the common axle direction (cos th, sin th, 0) (body)
    for th in np.radians([0.0, -45.0, -90.0, 33.0]):
        J = K.J_inx(0.0, [th, th, th])
        assert np.max(np.abs(J @ [math.cos(th), math.sin(th), 0.0])) < 1e-12


# ---------------------------------------------------------------- §6 DLS
def test_dls_properties():
    q, pd = _state("TS2")
    phi, ts = q[2], q[3:6]
    mu = INV.dls_mu(phi, ts)
    assert mu == pytest.approx([21.7, 38.7, 54.8], abs=0.05)
    q3, pd3 = _state("TS3")
    assert INV.dls_mu(q3[2], q3[3:6])[0] == pytest.approx(0.095, abs=5e-4)
    rng = np.random.default_rng(9)
    for _ in range(30):
        phi, ts, pd, pdd = rng.uniform(-3, 3), rng.uniform(-4, 4, 3), rng.normal(size=3), rng.normal(size=3)
        t1 = INV.dls_tau(phi, ts, pd, pdd, 1e-2)
        t2 = INV.dls_tau_second_form(phi, ts, pd, pdd, 1e-2)
        assert rel(t1, t2) < 1e-10
        # lambda -> 0: exact computed torque J^-T F where J is regular
        J = K.J_inx(phi, ts)
        if abs(np.linalg.det(J)) > 1e3:
            F = C.M_r(phi, ts) @ pdd + C.h_r(phi, ts, pd)
            assert rel(INV.dls_tau(phi, ts, pd, pdd, 0.0), np.linalg.solve(J.T, F)) < 1e-9


# ---------------------------------------------------------------- §7 reference outcomes
def _sim(name):
    return simulate(SCENARIOS[name])


def _settle_time(t, ang, final, tol_deg=5.0):
    off = np.where(np.abs(np.degrees(ang - final)) > tol_deg)[0]
    return t[off[-1] + 1] if len(off) else t[0]


def test_reference_fig6a():
    r = _sim("fig6a")
    t, y = r["t"], r["y"]
    assert t[-1] == 6.0
    assert round(y[-1, 10], 6) == 0.543912       # Ydot(6)
    assert round(y[-1, 1], 6) == 2.393214        # Y(6)
    assert np.max(np.abs(y[:, 3:6])) < 1e-12      # steering stays 0
    assert round(np.max(np.abs(r["tau"])), 4) == 0.0686
    assert abs(0.544 - y[-1, 10]) == pytest.approx(8.8e-5, abs=1e-6)


def test_reference_fig6b():
    r = _sim("fig6b")
    t, y = r["t"], r["y"]
    fin = y[-1, 3:6]
    assert np.round(np.degrees(fin), 3).tolist() == [0.056, 0.056, 0.058]
    st = [_settle_time(t, y[:, 3 + i], fin[i]) for i in range(3)]
    assert st == pytest.approx([1.03, 1.04, 1.22], abs=0.011), st
    assert abs(y[-1, 9]) == pytest.approx(4.4e-4, abs=0.06e-4)   # lateral drift
    vr = np.where(t < 3.2, 0.17 * t, 0.544)
    assert np.max(np.abs(y[:, 10] - vr)) <= 1.25e-4


def test_reference_fig7_nominal_and_fig7p():
    r = _sim("fig7")
    t, y, tau = r["t"], r["y"], r["tau"]
    d = np.degrees(y[:, 3:6])
    assert np.round(d[-1], 3).tolist() == [-90.247] * 3
    assert round(y[-1, 10], 4) == -0.0023
    assert d[np.searchsorted(t, 1.0), 2] == pytest.approx(89.998, abs=0.0006)
    assert 2.3 <= _settle_time(t, y[:, 5], y[-1, 5]) <= 2.7
    assert np.min(r["dy"][:, 5]) == pytest.approx(-9.8, abs=0.05)
    assert np.max(np.abs(tau)) == pytest.approx(2.6, abs=0.05)
    st = [_settle_time(t, y[:, 3 + i], y[-1, 3 + i]) for i in range(2)]
    assert st[1] == pytest.approx(1.0, abs=0.06) and st[0] == pytest.approx(1.4, abs=0.03)
    # perturbed: caster 3 flips at about 1.9 s
    rp = _sim("fig7p")
    assert _settle_time(rp["t"], rp["y"][:, 5], rp["y"][-1, 5]) == pytest.approx(1.9, abs=0.1)
    assert np.ptp(rp["y"][-1, 3:6]) < 1e-6 and np.degrees(rp["y"][-1, 3]) == pytest.approx(-90, abs=1)


def test_reference_fig9_nominal_and_fig9p():
    r = _sim("fig9")
    y = r["y"]
    assert np.max(np.abs(y[:, 3:6] - np.radians(135))) < 1e-12        # no flip
    assert np.max(y[:, 9]) == pytest.approx(0.568, abs=5e-4)
    assert r["t"][np.argmax(y[:, 9])] == pytest.approx(1.0, abs=0.01)
    rp = _sim("fig9p")
    t, y = rp["t"], rp["y"]
    d = np.degrees(y[:, 3:6])
    assert d[-1, 1] == pytest.approx(315.0, abs=0.1) and d[-1, 2] == pytest.approx(-45.0, abs=0.1)
    assert d[-1, 0] == pytest.approx(-45.0, abs=0.1)
    assert np.round(np.mod(d[-1] + 180, 360) - 180, 2).tolist() == [-45.04] * 3
    # flip windows "0.5-0.67 s" (casters 2, 3) and "0.8-0.92 s" (caster 1): half-way (90 deg) point
    # inside the window, within 5 deg of the final angle at its end
    half = [t[np.argmax(np.abs(y[:, 3 + i] - y[0, 3 + i]) > math.pi / 2)] for i in range(3)]
    done = [_settle_time(t, y[:, 3 + i], y[-1, 3 + i]) for i in range(3)]
    assert 0.45 <= half[1] <= 0.67 and 0.45 <= half[2] <= 0.67, half
    assert 0.75 <= half[0] <= 0.92, half
    assert done == pytest.approx([0.92, 0.67, 0.67], abs=0.011), done
    assert np.max(np.abs(rp["tau"])) == pytest.approx(2.7, abs=0.05)
    assert np.abs(y[-1, 9:11] - 0.5).max() < 1e-3
    # "lateral residual 3.8e-4 m/s": the per-axis velocity error, which lies along (1, -1), the
    # now un-actuated axle direction (its norm is 5.3e-4)
    err = y[-1, 9:11] - 0.5
    assert err == pytest.approx([3.8e-4, -3.8e-4], abs=0.05e-4)
