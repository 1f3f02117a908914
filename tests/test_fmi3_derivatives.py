"""fmi3GetDirectionalDerivative (array knowns and unknowns, nSeed/nSensitivity = element counts)
and fmi3GetAdjointDerivative (= seedᵀ J) against the independent reference (reference/jacobian.py)
and against C3P.fmu's fmi2GetDirectionalDerivative, ME and CS."""
from __future__ import annotations

import zlib

import numpy as np
import pytest

from fmi3_helpers import (INPUTS3, STATES3)
from me_helpers import MeInstance, SINGULAR, inputs_dict, me_params, random_point
from reference import jacobian as RJ
from fmi3_helpers import record as _record, fig9p_start as _fig9p_start, outputs3 as _outputs3, unknowns3_me as _unknowns3_me


# ====================================================================== directional derivatives
RTOL_DD = 1e-9            # vs the reference Jacobian (on the scale of the row / column)
RTOL_DD_FMI2 = 1e-13      # vs C3P.fmu's fmi2GetDirectionalDerivative (same code: round-off)



DD_POINTS = ["random0", "random1", "random2", "zero", "radial", "equal_mod_180", "fig9p_start"]


def _record_deviations(interface, mode, devs):
    """The three figures of a derivative test for the summary: directional vs the reference,
    directional FMI 3.0 vs FMI 2.0, adjoint vs the reference."""
    for what, d in zip(("directional mode {} vs reference", "directional mode {} FMI 3.0 vs FMI 2.0",
                        "adjoint mode {} vs reference"), devs):
        _record(f"{interface} {what.format(mode)}", d)


def _point(name):
    if name.startswith("random"):
        return random_point(1300 + int(name[6:]))
    if name == "fig9p_start":
        return _fig9p_start()
    return random_point(1400 + DD_POINTS.index(name), ts=SINGULAR[name])


def _scaled_dev(got, exp, scale):
    return float(np.max(np.abs(np.asarray(got) - np.asarray(exp)) / (scale + 1e-300)))


def _check_jacobian(fmi3_full, J_ref, J_fmi2, rng, dd, adj, nk, nu, label, rowmax=None):
    """fmi3_full: the Jacobian from unit seeds; dd(seed)/adj(seed) evaluate the FMU with a seed
    over all knowns / unknowns.  Returns the largest deviations (vs ref, vs FMI 2.0, adjoint).
    Deviations are on the scale of round-off: an entry's error relative to the largest entry of
    its row (rowmax, by default over J_ref; CS passes the row over states and inputs, as
    test_model_exchange.py does); for the adjoint seedᵀ J, relative to sum_i |w_i| rowmax_i."""
    if rowmax is None:
        rowmax = np.max(np.abs(J_ref), axis=1)
    d_ref = _scaled_dev(fmi3_full, J_ref, rowmax[:, None])
    d_2 = float(np.max(np.abs(fmi3_full - J_fmi2) /
                       (np.maximum(rowmax, np.max(np.abs(J_fmi2), axis=1))[:, None] + 1e-300)))
    assert d_ref <= RTOL_DD, f"{label}: FMI 3.0 Jacobian vs reference {d_ref:.2e}"
    assert d_2 <= RTOL_DD_FMI2, f"{label}: FMI 3.0 vs FMI 2.0 directional derivatives {d_2:.2e}"
    d_adj = 0.0
    for _ in range(3):
        s = rng.normal(0, 1, nk)
        got = dd(s)
        d = _scaled_dev(got, J_ref @ s, rowmax * np.sum(np.abs(s)))
        assert d <= RTOL_DD, f"{label}: random seed: {d:.2e}"
        w = rng.normal(0, 1, nu)
        got = adj(w)
        scale = float(np.sum(np.abs(w) * rowmax))
        d_full = _scaled_dev(got, fmi3_full.T @ w, scale)
        d_r = _scaled_dev(got, J_ref.T @ w, scale)
        d_adj = max(d_adj, d_r)
        assert d_full <= RTOL_DD_FMI2 * 10, f"{label}: adjoint vs (directional J)ᵀ w: {d_full:.2e}"
        assert d_r <= RTOL_DD, f"{label}: adjoint vs reference Jᵀ w: {d_r:.2e}"
    return d_ref, d_2, d_adj


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("name", DD_POINTS)
def test_fmi3_directional_and_adjoint_derivatives_me(fmu3, fmu, mode, name):
    """ME: unknowns = the derivatives and outputs, knowns = the states and inputs, all as whole
    FMI 3.0 variables (arrays among them); the Jacobian from unit seeds = the reference = C3P.fmu's;
    random seeds; the adjoint seedᵀ J; random subsets of whole variables."""
    c = _point(name)
    x, u = c["x"], c["u"]
    params = me_params(c["P"], mode, c["K_p"], c["K_i"], c["lambda2"])
    inst = fmu3.instance(f"dd{mode}", kind="me")
    inst.initialize(params)
    i2 = MeInstance(fmu, f"dd2_{mode}")
    i2.initialize(params)
    try:
        inst.set_x(x)
        inst.set(inputs_dict(u))
        i2.set_x(x)
        i2.set(inputs_dict(u))
        U3 = _unknowns3_me(fmu3)
        K3 = STATES3 + INPUTS3
        u2 = fmu3.flat_names(U3)
        k2 = fmu3.flat_names(K3)
        assert k2 == RJ.KNOWNS, k2
        nu, nk = len(u2), len(k2)
        J_ref = RJ.jacobian_matrix(x, u, mode, u2, c["P"], c["K_p"], c["K_i"], c["lambda2"])
        J3 = np.column_stack([inst.dd(U3, K3, np.eye(nk)[j]) for j in range(nk)])
        J2 = np.column_stack([i2.dd(u2, [k], [1.0]) for k in k2])
        rng = np.random.default_rng(zlib.crc32(name.encode()) + mode)
        devs = _check_jacobian(J3, J_ref, J2, rng, lambda s: inst.dd(U3, K3, s),
                               lambda w: inst.adjoint(U3, K3, w), nk, nu, f"ME {mode} {name}")
        # subsets of whole variables, in another order, arrays and scalars mixed
        for _ in range(4):
            us = [U3[i] for i in rng.permutation(len(U3))[: rng.integers(1, len(U3) + 1)]]
            ks = [K3[i] for i in rng.permutation(len(K3))[: rng.integers(1, len(K3) + 1)]]
            ri = [u2.index(n) for n in fmu3.flat_names(us)]
            ci = [k2.index(n) for n in fmu3.flat_names(ks)]
            sub = J3[np.ix_(ri, ci)]
            s = rng.normal(0, 1, len(ci))
            assert np.allclose(inst.dd(us, ks, s), sub @ s, rtol=1e-13, atol=1e-13 * (
                np.max(np.abs(sub)) * np.sum(np.abs(s)) + 1e-300))
            w = rng.normal(0, 1, len(ri))
            assert np.allclose(inst.adjoint(us, ks, w), sub.T @ w, rtol=1e-13, atol=1e-13 * (
                np.max(np.abs(sub)) * np.sum(np.abs(w)) + 1e-300))
        assert np.array_equal(inst.get_x(), x)       # the calls did not touch the state
    finally:
        inst.free()
        i2.free()
    _record_deviations("ME", mode, devs)
    print(f"ME mode {mode} {name}: vs reference {devs[0]:.2e}, vs FMI 2.0 {devs[1]:.2e}, "
          f"adjoint vs reference {devs[2]:.2e}")


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("name", DD_POINTS)
def test_fmi3_directional_and_adjoint_derivatives_cs(fmu3, fmu, mode, name):
    """CS: unknowns = the outputs, knowns = the inputs (tau an array), after initialization at the
    point and after a step (inputs re-set, so the reference in effect is exactly u)."""
    c = _point(name)
    x, u = c["x"], c["u"]
    params = me_params(c["P"], mode, c["K_p"], c["K_i"], c["lambda2"],
                       extra=dict(X_0=x[0], Y_0=x[1], phi_0=x[2], theta_s_0=list(x[3:6]),
                                  theta_x_0=list(x[6:9]), v_0=list(x[9:12])))
    inst = fmu3.instance(f"cs_dd{mode}")
    i2 = fmu.instance(f"cs_dd2_{mode}")
    rng = np.random.default_rng(zlib.crc32(name.encode()) + 17 * mode)
    worst = (0.0, 0.0, 0.0)
    try:
        for i in (inst, i2):
            i.initialize(params, inputs_dict(u))
        U3 = _outputs3(fmu3)
        u2 = fmu3.flat_names(U3)
        nu, nk = len(u2), len(RJ.INPUTS)
        assert fmu3.flat_names(INPUTS3) == RJ.INPUTS
        for stage in ("at init", "after a step"):
            if stage == "after a step":
                for i in (inst, i2):
                    i.step(0.02, 0.0)
                    i.set(inputs_dict(u))
            xs = inst.get(RJ.STATES)
            assert np.array_equal(xs, i2.get(RJ.STATES))
            J_ref = RJ.jacobian_matrix(xs, u, mode, u2, c["P"], c["K_p"], c["K_i"], c["lambda2"],
                                       knowns=RJ.INPUTS)
            rowmax = np.max(np.abs(RJ.jacobian_matrix(xs, u, mode, u2, c["P"], c["K_p"],
                                                      c["K_i"], c["lambda2"])), axis=1)
            J3 = np.column_stack([inst.dd(U3, INPUTS3, np.eye(nk)[j]) for j in range(nk)])
            J2 = np.column_stack([i2.s.getDirectionalDerivative(i2.vr(u2), i2.vr([k]), [1.0])
                                  for k in RJ.INPUTS])
            d = _check_jacobian(J3, J_ref, J2, rng, lambda s: inst.dd(U3, INPUTS3, s),
                                lambda w: inst.adjoint(U3, INPUTS3, w), nk, nu,
                                f"CS {mode} {name} {stage}", rowmax=rowmax)
            worst = tuple(max(a, b) for a, b in zip(worst, d))
            assert np.array_equal(inst.get(RJ.STATES), xs)
    finally:
        inst.free()
        i2.free()
    _record_deviations("CS", mode, worst)


def test_fmi3_cs_da_dtau_array_seed(fmu3):
    """∂a/∂τ = M_r⁻¹ J_inxᵀ in mode 0 (fmu-interface.md), here with the whole array tau as the
    one known: seed (1, 0, 0) etc. and the three platform accelerations as unknowns."""
    from reference import closed_form as C, kinematics as K
    from reference.spec_values import STATES as TS
    q, pd = np.array(TS["TS2"]["q"]), np.array(TS["TS2"]["pdot"])
    inst = fmu3.instance("dadtau")
    inst.initialize(dict(mode=0, X_0=q[0], Y_0=q[1], phi_0=q[2], theta_s_0=list(q[3:6]),
                         theta_x_0=list(q[6:9]), v_0=list(pd)))
    a = ["X_ddot", "Y_ddot", "phi_ddot"]
    got = np.column_stack([inst.dd(a, ["tau"], e) for e in np.eye(3)])
    exp = np.linalg.solve(C.M_r(q[2], q[3:6]), K.J_inx(q[2], q[3:6]).T)
    assert np.max(np.abs(got - exp)) <= 1e-12 * np.max(np.abs(exp)), (got, exp)
    # the adjoint with the unit seed on X_ddot is the first row
    assert np.max(np.abs(inst.adjoint(a, ["tau"], [1.0, 0.0, 0.0]) - exp[0])) \
        <= 1e-12 * np.max(np.abs(exp))
    inst.free()
