"""Derivatives, outputs and directional derivatives of C3P.fmu (fmu-interface.md "Model
Exchange", "Directional derivatives") against the independent reference (reference/jacobian.py):

* fmi2GetDerivatives and the outputs at random states / parameters, both modes, rel 1e-9, at the
  fig9p start and a trailing state; the inputs are not extrapolated in ME;
* fmi2GetDirectionalDerivative in ME (unknowns = derivatives and outputs, knowns = states and
  inputs) and CS (unknowns = outputs, knowns = inputs) against the reference Jacobian, at random
  and singular states, unit and random seeds, random subsets of unknowns and knowns; in CS also
  with the reference extrapolated, and the spec's example da/dtau = M_r^-1 J_inx^T.
"""
from __future__ import annotations

import zlib

import numpy as np
import pytest

from me_helpers import (MeInstance, me_params, inputs_dict, random_point, record, SINGULAR,
                        MODE1_POINTS)
from reference import jacobian as RJ
from reference import kinematics as K
from reference import closed_form as C
from reference.params import DEFAULT

RTOL_DX = 1e-9          # derivatives and outputs vs the reference equations
RTOL_DD = 1e-9          # directional derivatives vs the reference Jacobian


# ====================================================================== derivatives
def _check_dx_and_outputs(inst, c, mode, label):
    x, u = c["x"], c["u"]
    inst.set_x(x)
    inst.set(inputs_dict(u))
    assert np.array_equal(inst.get_x(), x)
    dx = inst.get_dx()
    f, y = RJ.rhs_outputs(x, u, mode, c["P"], c["K_p"], c["K_i"], c["lambda2"])
    worst = 0.0
    for blk in (slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12), slice(12, 15)):
        sc = max(np.max(np.abs(f[blk])), 1e-300)
        e = float(np.max(np.abs(dx[blk] - f[blk])) / sc) if np.any(f[blk]) else \
            float(np.max(np.abs(dx[blk])))
        worst = max(worst, e)
        assert e <= RTOL_DX, f"{label}: derivatives {blk}: rel err {e:.2e}\n{dx[blk]}\n{f[blk]}"
    # the derivative variables and outputs read through fmi2GetReal
    names = [n for n in RJ.UNKNOWNS]
    got = inst.get(names)
    bases = {}
    for n in names:
        bases.setdefault(n.split("[")[0], []).append(n)
    floors = dict(det_J_inx=c["P"].h / c["P"].r ** 3)
    for base, ns in bases.items():
        idx = [names.index(n) for n in ns]
        ref = np.array([y[n] for n in ns])
        sc = max(np.max(np.abs(ref)), floors.get(base, 0.0), 1e-300)
        e = float(np.max(np.abs(got[idx] - ref)) / sc)
        worst = max(worst, e)
        assert e <= RTOL_DX, f"{label}: {base}: rel err {e:.2e}: {got[idx]} vs {ref}"
    # the derivative variables through fmi2GetReal equal fmi2GetDerivatives (to round-off)
    gd = inst.get(RJ.DERIVATIVES)
    assert np.max(np.abs(gd - dx)) <= 1e-13 * max(np.max(np.abs(dx)), 1e-300), (gd, dx)
    return worst


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(6))
def test_get_derivatives_random_states(me, mode, k):
    c0 = random_point(10 * k)
    inst = MeInstance(me, f"dx{mode}")
    inst.initialize(me_params(c0["P"], mode, c0["K_p"], c0["K_i"], c0["lambda2"]))
    try:
        inst.set_time(0.25 * k)
        for j in range(4):
            c = dict(random_point(10 * k + j), P=c0["P"], K_p=c0["K_p"], K_i=c0["K_i"],
                     lambda2=c0["lambda2"])
            if j == 3:
                c["x"][3:6] = SINGULAR["radial"]
            record(f"derivatives mode {mode}",
                    _check_dx_and_outputs(inst, c, mode, f"mode {mode} point {k}.{j}"))
    finally:
        inst.free()



@pytest.mark.parametrize("name", list(MODE1_POINTS))
def test_mode1_derivatives_fig9p_start_and_trailing(me, name):
    c = MODE1_POINTS[name]()
    inst = MeInstance(me, name)
    inst.initialize(me_params(DEFAULT, 1), inputs_dict(c["u"]))
    try:
        _check_dx_and_outputs(inst, c, 1, name)
        if name == "fig9p_start":
            # at rest: the PI demands K_p v_ref; der(e_int) = v_ref
            assert np.array_equal(inst.get([f"der(e_int[{i}])" for i in (1, 2, 3)]),
                                  [0.5, 0.5, 0.0])
        _check_dd_me(inst, c, 1, name, rng=np.random.default_rng(3))
    finally:
        inst.free()


def test_me_inputs_not_extrapolated(me):
    """ME: the importer supplies v_ref(t); a_ref is only the PI feed-forward.  Advancing time
    (fmi2SetTime, fmi2CompletedIntegratorStep) with the inputs left alone changes nothing."""
    c = random_point(77)
    c["u"][6:9] = (0.3, -0.2, 0.1)                  # a_ref != 0
    inst = MeInstance(me, "noextra")
    inst.initialize(me_params(c["P"], 1, c["K_p"], c["K_i"], c["lambda2"]), inputs_dict(c["u"]))
    try:
        _check_dx_and_outputs(inst, c, 1, "t = 0")
        dx0 = inst.get_dx()
        for t in (0.5, 2.0, 10.0):
            inst.set_time(t)
            inst.s.completedIntegratorStep()
            assert np.array_equal(inst.get_dx(), dx0), t
        _check_dx_and_outputs(inst, c, 1, "t = 10")
    finally:
        inst.free()


# ====================================================================== directional derivatives
def _dd_dev(got, J, seed, rowmax):
    """Per unknown i: |got - J s| / (rowmax_i |s|_1), rowmax_i = the largest |entry| of row i of
    the full Jacobian (over all knowns): the error on the scale of the row, as round-off is (an
    exactly zero row must give exactly 0)."""
    exp = J @ seed
    scale = rowmax * np.sum(np.abs(seed)) + 1e-300
    dev = np.abs(got - exp) / scale
    return float(np.max(dev)), exp, int(np.argmax(dev))


def _check_dd_me(inst, c, mode, label, rng, n_random=6):
    """inst is in ContinuousTimeMode at c's state and inputs."""
    unknowns = RJ.UNKNOWNS
    Jfull = RJ.jacobian_matrix(c["x"], c["u"], mode, unknowns, c["P"], c["K_p"], c["K_i"],
                               c["lambda2"])
    worst = 0.0
    rowmax = np.max(np.abs(Jfull), axis=1)
    # full Jacobian column by column (unit seeds)
    cols = np.column_stack([inst.dd(unknowns, [k], [1.0]) for k in RJ.KNOWNS])
    for j, k in enumerate(RJ.KNOWNS):
        e, exp, bad = _dd_dev(cols[:, j], Jfull[:, [j]], np.array([1.0]), rowmax)
        worst = max(worst, e)
        if not e <= RTOL_DD:
            raise AssertionError(f"{label}: d/d{k}: dev {e:.2e}; worst unknown {unknowns[bad]}: "
                                 f"FMU {cols[bad, j]!r} vs reference {exp[bad]!r}")
    # random seeds, random subsets (and orders) of unknowns and knowns
    for _ in range(n_random):
        ui = rng.permutation(len(unknowns))[: rng.integers(1, len(unknowns) + 1)]
        ki = rng.permutation(len(RJ.KNOWNS))[: rng.integers(1, len(RJ.KNOWNS) + 1)]
        seed = rng.normal(0, 1, len(ki)) * 10.0 ** rng.uniform(-3, 3)
        got = inst.dd([unknowns[i] for i in ui], [RJ.KNOWNS[i] for i in ki], seed)
        e, exp, _ = _dd_dev(got, Jfull[np.ix_(ui, ki)], seed, rowmax[ui])
        worst = max(worst, e)
        assert e <= RTOL_DD, f"{label}: random seed: dev {e:.2e}\n{got}\n{exp}"
    # the state was not touched by the calls
    assert np.array_equal(inst.get_x(), c["x"])
    record(f"ME directional derivatives mode {mode}", worst)
    return worst


DD_POINTS = [f"random{k}" for k in range(5)] + list(SINGULAR) + ["undamped", "fig9p_start",
                                                                    "trailing"]


def _dd_point(name, k):
    if name.startswith("random"):
        return random_point(500 + int(name[6:]))
    if name == "undamped":            # lambda2 = 0 (allowed) at a regular configuration
        return dict(random_point(550), lambda2=0.0)
    if name in MODE1_POINTS:
        return MODE1_POINTS[name]()
    return random_point(600 + k, ts=SINGULAR[name])


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("name", DD_POINTS)
def test_directional_derivatives_me(me, mode, name):
    c = _dd_point(name, DD_POINTS.index(name))
    inst = MeInstance(me, f"dd{mode}")
    inst.initialize(me_params(c["P"], mode, c["K_p"], c["K_i"], c["lambda2"]))
    try:
        inst.set_x(c["x"])
        inst.set(inputs_dict(c["u"]))
        worst = _check_dd_me(inst, c, mode, f"ME mode {mode} {name}",
                             rng=np.random.default_rng(zlib.crc32(name.encode()) + mode))
        print(f"ME mode {mode} {name}: largest deviation {worst:.2e}")
    finally:
        inst.free()


def _cs_init(fmu, c, mode):
    x = c["x"]
    inst = fmu.instance(f"cs_dd{mode}")
    p = me_params(c["P"], mode, c["K_p"], c["K_i"], c["lambda2"],
                  extra=dict(X_0=x[0], Y_0=x[1], phi_0=x[2], theta_s_0=list(x[3:6]),
                             theta_x_0=list(x[6:9]), v_0=list(x[9:12])))
    inst.initialize(p, inputs_dict(c["u"]))
    return inst


def _check_dd_cs(inst, c, mode, label, rng):
    unknowns, knowns = RJ.OUTPUTS, RJ.INPUTS
    x = inst.get(RJ.STATES)          # the instance's own state (e_int included)
    J = RJ.jacobian_matrix(x, c["u"], mode, unknowns, c["P"], c["K_p"], c["K_i"], c["lambda2"],
                           knowns=knowns)
    worst = 0.0
    rowmax = np.max(np.abs(RJ.jacobian_matrix(x, c["u"], mode, unknowns, c["P"], c["K_p"],
                                              c["K_i"], c["lambda2"])), axis=1)
    for j, k in enumerate(knowns):
        got = np.array(inst.s.getDirectionalDerivative(inst.vr(unknowns), inst.vr([k]), [1.0]))
        e, exp, _ = _dd_dev(got, J[:, [j]], np.array([1.0]), rowmax)
        worst = max(worst, e)
        assert e <= RTOL_DD, f"{label}: d/d{k}: dev {e:.2e}\n{got}\n{exp}"
    for _ in range(4):
        ui = rng.permutation(len(unknowns))[: rng.integers(1, len(unknowns) + 1)]
        ki = rng.permutation(len(knowns))[: rng.integers(1, len(knowns) + 1)]
        seed = rng.normal(0, 1, len(ki))
        got = np.array(inst.s.getDirectionalDerivative(inst.vr([unknowns[i] for i in ui]),
                                                       inst.vr([knowns[i] for i in ki]),
                                                       list(seed)))
        e, exp, _ = _dd_dev(got, J[np.ix_(ui, ki)], seed, rowmax[ui])
        worst = max(worst, e)
        assert e <= RTOL_DD, f"{label}: random seed: dev {e:.2e}\n{got}\n{exp}"
    assert np.array_equal(inst.get(RJ.STATES), x)
    record(f"CS directional derivatives mode {mode}", worst)
    return worst


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("name", DD_POINTS)
def test_directional_derivatives_cs(fmu, mode, name):
    c = _dd_point(name, DD_POINTS.index(name))
    inst = _cs_init(fmu, c, mode)
    rng = np.random.default_rng(zlib.crc32(name.encode()) + 17 * mode)
    try:
        w = _check_dd_cs(inst, c, mode, f"CS mode {mode} {name} at init", rng)
        # after a step (e_int != 0 in mode 1); re-setting the inputs restarts the reference
        # extrapolation there, so the inputs in effect are exactly u
        inst.step(0.02, 0.0)
        inst.set(inputs_dict(c["u"]))
        w = max(w, _check_dd_cs(inst, c, mode, f"CS mode {mode} {name} after a step", rng))
        print(f"CS mode {mode} {name}: largest deviation {w:.2e}")
    finally:
        inst.free()


@pytest.mark.parametrize("name", ["random0", "radial", "fig9p_start"])
def test_cs_directional_derivatives_with_reference_extrapolation(fmu, name):
    """CS mode 1, v_ref set at t_set and not re-set: the reference in effect is
    v_ref + a_ref (t - t_set) (fmu-interface.md), so d/da_ref = J_a_ref + (t - t_set) J_v_ref."""
    c = _dd_point(name, DD_POINTS.index(name))
    inst = _cs_init(fmu, c, 1)
    try:
        for _ in range(5):
            inst.step(0.02, inst.t)
        dt = inst.t                                   # t_set = 0 (set in initialization)
        x = inst.get(RJ.STATES)
        u = np.array(c["u"], float)
        u[3:6] = u[3:6] + u[6:9] * dt
        assert np.max(np.abs(inst.get([f"v_ref_eff[{i}]" for i in (1, 2, 3)]) - u[3:6])) \
            <= 1e-14 * max(1.0, np.max(np.abs(u[3:6])))
        unknowns = RJ.OUTPUTS
        J = RJ.jacobian_matrix(x, u, 1, unknowns, c["P"], c["K_p"], c["K_i"], c["lambda2"],
                               knowns=RJ.INPUTS)
        J[:, 6:9] += dt * J[:, 3:6]
        rowmax = np.max(np.abs(RJ.jacobian_matrix(x, u, 1, unknowns, c["P"], c["K_p"], c["K_i"],
                                                  c["lambda2"])), axis=1)
        rowmax = np.maximum(rowmax, np.max(np.abs(J), axis=1))
        worst = 0.0
        for j, k in enumerate(RJ.INPUTS):
            got = np.array(inst.s.getDirectionalDerivative(inst.vr(unknowns), inst.vr([k]), [1.0]))
            e, exp, bad = _dd_dev(got, J[:, [j]], np.array([1.0]), rowmax)
            worst = max(worst, e)
            assert e <= RTOL_DD, f"{name}: d/d{k}: dev {e:.2e} at {unknowns[bad]}: " \
                                 f"{got[bad]!r} vs {exp[bad]!r}"
        record("CS directional derivatives mode 1", worst)
    finally:
        inst.free()


def test_cs_da_dtau_is_Mr_inv_JT(fmu):
    """The spec's example: in mode 0, da/dtau = M_r^-1 J_inx^T (TS2 of spec §8)."""
    from reference.spec_values import STATES as TS
    q, pd = np.array(TS["TS2"]["q"]), np.array(TS["TS2"]["pdot"])
    x = np.concatenate([q, pd, np.zeros(3)])
    c = dict(P=DEFAULT, x=x, u=np.zeros(9), K_p=4.0, K_i=4.0, lambda2=1e-2)
    inst = _cs_init(fmu, c, 0)
    try:
        a = [f"a[{i}]" for i in (1, 2, 3)]
        got = np.column_stack([inst.s.getDirectionalDerivative(inst.vr(a), inst.vr([f"tau[{j}]"]),
                                                               [1.0]) for j in (1, 2, 3)])
        exp = np.linalg.solve(C.M_r(q[2], q[3:6]), K.J_inx(q[2], q[3:6]).T)
        assert np.max(np.abs(got - exp)) <= 1e-12 * np.max(np.abs(exp)), (got, exp)
    finally:
        inst.free()
