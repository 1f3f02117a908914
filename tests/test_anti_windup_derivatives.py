"""Directional (and, in FMI 3.0, adjoint) derivatives while the anti-windup acts
(fmu-interface.md, Robustness guarantees: the derivatives are those of the function the FMU
evaluates, including the `e_int_max` clamp and the conditional integration).

Mode 1, Model Exchange, `e_int_max` set, the integrator beyond its bound. On every axis each of
the three cases occurs in one of the three points (the cases rotate over the axes):
* clamped and held: |e_int| > e_int_max and the velocity error points outwards, so the law sees
  ±e_int_max (slope 0 in e_int) and d(e_int)/dt = 0 (slope 0 in v and v_ref);
* clamped, integrating back: |e_int| > e_int_max, the error points inwards, d(e_int)/dt = e;
* free: |e_int| < e_int_max.
The reference is central differences of the FMU's own fmi2GetDerivatives /
fmi3GetContinuousStateDerivatives (the points are far from every kink, so the function is smooth
around them): the full Jacobian of the derivatives over the states and inputs, column by column.
"""
from __future__ import annotations

import numpy as np
import pytest

from fmi3_helpers import DERIVATIVES3, INPUTS3, STATES3
from me_helpers import MeInstance, derivative_names, inputs_dict, me_params
from reference import jacobian as RJ

E_INT_MAX = np.array([0.05, 0.08, 0.5])      # m s, m s, rad s: the bounds per axis
H = 1e-6                                     # difference step (states and inputs)
RTOL = 1e-6                                  # central differences: O(H²) + round-off / H

# the cases of the three axes in each point: (e_int / e_int_max, velocity error e)
CASES = {"held": (2.0, 0.3), "back": (1.5, -0.25), "free": (0.3, 0.2)}
POINTS = [("held", "back", "free"), ("free", "held", "back"), ("back", "free", "held")]


def _point(cases):
    """A state x (ME order) and inputs u = [tau, v_ref, a_ref] with the given case per axis; ME
    has no extrapolation, so the error the law sees is v_ref − v."""
    x = np.array([0.3, -0.2, 0.7, 0.9, -1.3, 2.2, 0.1, 0.2, 0.3, 0.25, -0.15, 0.3, 0.0, 0.0, 0.0])
    u = np.array([0.3, -0.2, 0.5, 0.0, 0.0, 0.0, 0.1, 0.2, -0.3])
    for k, case in enumerate(cases):
        frac, e = CASES[case]
        x[12 + k] = frac * E_INT_MAX[k]
        u[3 + k] = x[9 + k] + e
    return x, u


def _params():
    p = me_params(mode=1, K_p=3.0, K_i=2.0, lambda2=1e-2)
    p.update({f"e_int_max[{k + 1}]": float(E_INT_MAX[k]) for k in range(3)})
    return p


def _differences(inst, x, u):
    """The Jacobian d(derivatives)/d(states, inputs) by central differences."""
    cols = []
    for j in range(len(x) + len(u)):
        side = []
        for s in (1.0, -1.0):
            xx, uu = x.copy(), u.copy()
            if j < len(x):
                xx[j] += s * H
            else:
                uu[j - len(x)] += s * H
            inst.set_x(xx)
            inst.set(inputs_dict(uu))
            side.append(inst.get_dx())
        cols.append((side[0] - side[1]) / (2 * H))
    inst.set_x(x)
    inst.set(inputs_dict(u))
    return np.column_stack(cols)


def _check(J, J_fd, label):
    scale = np.maximum(np.max(np.abs(J_fd), axis=1), 1.0)[:, None]
    dev = np.abs(J - J_fd) / scale
    i, j = np.unravel_index(np.argmax(dev), dev.shape)
    assert dev[i, j] <= RTOL, (f"{label}: d {RJ.DERIVATIVES[i]} / d {RJ.KNOWNS[j]}: directional "
                               f"{J[i, j]:.9e}, differences {J_fd[i, j]:.9e}")
    return float(dev.max())


def _assert_the_clamp_shows(J, cases):
    """The slopes the clamp sets to zero are zero, and the others are not (so the point
    exercises what it is meant to)."""
    for k, case in enumerate(cases):
        d_pdd_d_eint = J[9:12, 12 + k]
        d_deint = J[12 + k, [9 + k, 15 + 3 + k]]      # d(der e_int_k) / d(v_k, v_ref_k)
        if case == "free":
            assert np.any(d_pdd_d_eint != 0.0)
        else:
            assert np.all(d_pdd_d_eint == 0.0), (case, k, d_pdd_d_eint)
        if case == "held":
            assert np.all(d_deint == 0.0), (case, k, d_deint)
        else:
            assert list(d_deint) == [-1.0, 1.0], (case, k, d_deint)


@pytest.mark.parametrize("cases", POINTS, ids=["-".join(c) for c in POINTS])
def test_fmi2_directional_derivatives_while_the_anti_windup_acts(fmu, cases):
    x, u = _point(cases)
    inst = MeInstance(fmu, "aw2")
    inst.initialize(_params())
    try:
        inst.set_x(x)
        inst.set(inputs_dict(u))
        unknowns = derivative_names(fmu)
        assert unknowns == RJ.DERIVATIVES
        J = np.column_stack([inst.dd(unknowns, [k], [1.0]) for k in RJ.KNOWNS])
        dev = _check(J, _differences(inst, x, u), f"FMI 2.0 {cases}")
        _assert_the_clamp_shows(J, cases)
        # one random seed over all knowns at once: J s
        s = np.random.default_rng(5).normal(size=len(RJ.KNOWNS))
        assert np.allclose(inst.dd(unknowns, RJ.KNOWNS, s), J @ s, rtol=1e-12, atol=1e-12)
    finally:
        inst.free()
    print(f"FMI 2.0 {cases}: directional vs differences {dev:.1e}")


@pytest.mark.parametrize("cases", POINTS, ids=["-".join(c) for c in POINTS])
def test_fmi3_directional_and_adjoint_derivatives_while_the_anti_windup_acts(fmu3, cases):
    x, u = _point(cases)
    inst = fmu3.instance("aw3", kind="me")
    inst.initialize(_params())
    try:
        inst.set_x(x)
        inst.set(inputs_dict(u))
        K3 = STATES3 + INPUTS3
        nk = len(RJ.KNOWNS)
        J = np.column_stack([inst.dd(DERIVATIVES3, K3, np.eye(nk)[j]) for j in range(nk)])
        dev = _check(J, _differences(inst, x, u), f"FMI 3.0 {cases}")
        _assert_the_clamp_shows(J, cases)
        rng = np.random.default_rng(6)
        for _ in range(3):
            w = rng.normal(size=J.shape[0])
            assert np.allclose(inst.adjoint(DERIVATIVES3, K3, w), J.T @ w, rtol=1e-12, atol=1e-12)
    finally:
        inst.free()
    print(f"FMI 3.0 {cases}: directional vs differences {dev:.1e}")
