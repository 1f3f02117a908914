"""C3P3.fmu (FMI 3.0) with the real-robot extensions (c3p-model.md §10; fmu-interface.md
"Real-robot extensions" and "FMI 3.0 (C3P3.fmu)"), every extension on (x_G, y_G, b_s, f_s, b_x,
f_x, c_rr, omega_c, k_ax, and tau_max clamping some wheels), both modes, random points (those of
test_extensions_fmu._point, other seeds):

* Model Exchange: fmi3GetContinuousStateDerivatives and every output (power_drive,
  power_dissipated, the array normal_load, the array tau_applied after the limit, the
  accelerations) equal C3P.fmu's fmi2 values bit for bit (same runtime) and the independent
  reference reference/extensions_sympy.py to rel 1e-12 (the tolerance rule of
  test_extensions_fmu.py: or 4 eps cond of the DLS matrix in mode 1 where that is larger);
* fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative, ME (unknowns = derivatives and
  outputs, knowns = states and inputs, whole FMI 3.0 variables) and CS (outputs w.r.t. inputs, at
  initialization), against the reference's complex-step Jacobian (1e-9 on the scale of the row),
  slope exactly 0 on the clamped wheels, the adjoint consistent with the directional derivative
  (vᵀ(J w) = (Jᵀ v)ᵀ w);
* the modelDescription: the §10 parameters with their units and defaults, normal_load a Float64
  array of dimension 3 in N, power_drive / power_dissipated in W, the units N and N.m.s/rad
  defined.
"""
from __future__ import annotations

import zlib

import numpy as np
import pytest

from fmi3_helpers import INPUTS3, STATES3, outputs3, raw_md, record, unknowns3_me
from me_helpers import MeInstance, inputs_dict
from reference import extensions_sympy as E
from test_extensions_fmu import _point, _rel, _tol

N = 3
RTOL_DD = 1e-9            # directional / adjoint derivatives vs the reference Jacobian
RTOL_DD_FMI2 = 1e-13      # FMI 3.0 vs C3P.fmu's fmi2GetDirectionalDerivative (same code)
RTOL_ADJ = 1e-12          # adjoint vs directional (the same Jacobian, another summation order)
POINTS = range(3)
SEED0 = 300               # test_extensions_fmu uses 0..3, 20..23, 40..42


def _params(c, mode, version, extra=None):
    return E.fmu_parameters(c["P"], version=version, mode=mode, K_p=c["K_p"], K_i=c["K_i"],
                            lambda2=c["lambda2"], extra=extra)


def _bits(a):
    return np.ascontiguousarray(np.asarray(a, dtype=np.float64)).view(np.uint64)


def _clamped(y, P):
    tau = np.array([y[f"tau_applied[{i}]"] for i in range(1, N + 1)])
    return np.abs(tau) == P.tau_max


def _limit(c, mode):
    """tau_max between the two smallest |tau_cmd| at c's (x, u) (N - 1 wheels clamp), as
    test_extensions_fmu._point does; for a point whose state was changed after _point."""
    _, y = E.rhs_outputs_ext(c["x"], c["u"], mode, c["P"], c["K_p"], c["K_i"], c["lambda2"])
    mags = np.sort(np.abs([y[f"tau_cmd[{i}]"] for i in range(1, N + 1)]))
    return dict(c, P=c["P"].with_(tau_max=float(0.5 * (mags[0] + mags[1]))))


# ====================================================================== description
PARAM_UNITS = {"x_G": "m", "y_G": "m", "b_s": "N.m.s/rad", "f_s": "N.m", "b_x": "N.m.s/rad",
               "f_x": "N.m", "c_rr": "1", "omega_c": "rad/s", "k_ax": "N.m.s/rad",
               "tau_max": "N.m"}
BASE_UNITS = {"N": dict(kg=1, m=1, s=-2), "N.m.s/rad": dict(kg=1, m=2, s=-1, rad=-1),
              "N.m": dict(kg=1, m=2, s=-2), "W": dict(kg=1, m=2, s=-3)}


def _unit(v):
    return v.unit or (v.declaredType.unit if v.declaredType is not None else None)


def test_fmi3_description_declares_the_extensions(fmu3):
    v = fmu3.vars
    assert set(PARAM_UNITS) == set(E.EXTENSION_NAMES)
    for n, u in PARAM_UNITS.items():
        assert n in v, n
        assert v[n].type == "Float64" and not v[n].dimensions, (n, v[n].type, v[n].dimensions)
        assert v[n].causality == "parameter", (n, v[n].causality)
        assert _unit(v[n]) == u, (n, _unit(v[n]), u)
        assert float(v[n].start) == E.EXTENSION_DEFAULTS[n], (n, v[n].start)
    nl = v["normal_load"]
    assert nl.type == "Float64" and [d.start for d in nl.dimensions] == [3], \
        (nl.type, [d.start for d in nl.dimensions])
    assert nl.causality == "output" and _unit(nl) == "N", (nl.causality, _unit(nl))
    for n in ("power_drive", "power_dissipated"):
        assert v[n].type == "Float64" and not v[n].dimensions
        assert v[n].causality == "output" and _unit(v[n]) == "W", (n, v[n].causality, _unit(v[n]))
    assert [d.start for d in v["tau_applied"].dimensions] == [3]
    assert _unit(v["tau_applied"]) == "N.m"
    # ModelStructure lists them as outputs
    outs = {u.variable.name for u in fmu3.md.outputs}
    assert {"normal_load", "power_drive", "power_dissipated", "tau_applied"} <= outs, outs
    # UnitDefinitions: N and N.m.s/rad (and the others used here) with their SI base units
    root = raw_md(fmu3.path)
    defs = {u.get("name"): u for u in root.find("UnitDefinitions")}
    for name, exps in BASE_UNITS.items():
        assert name in defs, f"unit {name!r} not in <UnitDefinitions>: {sorted(defs)}"
        b = defs[name].find("BaseUnit")
        assert b is not None, name
        got = {k: int(x) for k, x in b.attrib.items() if k not in ("factor", "offset")}
        assert got == exps, (name, got, exps)
        assert float(b.get("factor", 1.0)) == 1.0 and float(b.get("offset", 0.0)) == 0.0
    used = {_unit(x) for x in fmu3.md.modelVariables if _unit(x)}
    assert used <= set(defs), used - set(defs)


# ====================================================================== ME values
def _names(fmu3):
    U3 = unknowns3_me(fmu3)
    u2 = fmu3.flat_names(U3)
    ref = E.unknown_names(N)
    # FMI 3.0 has v_body[3] once, as phi_dot (fmu-interface.md); everything else is there
    assert set(u2) <= set(ref) and set(ref) - set(u2) == {"v_body[3]"}, \
        (sorted(set(u2) - set(ref)), sorted(set(ref) - set(u2)))
    return U3, u2


def _instances(fmu3, fmu, c, mode, tag):
    i3 = fmu3.instance(f"ext3_{tag}{mode}", kind="me")
    i3.initialize(_params(c, mode, 3))
    i2 = MeInstance(fmu, f"ext2_{tag}{mode}")
    i2.initialize(_params(c, mode, 2))
    return i3, i2


def _set_point(insts, c, t):
    for i in insts:
        i.set_time(t)
        i.set_x(c["x"])
        i.set(inputs_dict(c["u"]))


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", POINTS)
def test_fmi3_me_derivatives_and_outputs_with_every_extension(fmu3, fmu, mode, k):
    c = _point(SEED0 + k, True, mode)
    U3, u2 = _names(fmu3)
    for n in ("power_drive", "power_dissipated", "normal_load", "tau_applied", "X_ddot",
              "Y_ddot", "phi_ddot", "theta_s_ddot", "theta_x_ddot"):
        assert n in U3, n
    i3, i2 = _instances(fmu3, fmu, c, mode, "dx")
    worst = 0.0
    try:
        rng = np.random.default_rng(9300 + k)
        for j in range(3):
            cj = c if j == 0 else dict(c, x=c["x"] + rng.normal(0, 0.2, c["x"].size),
                                       u=c["u"] + rng.normal(0, 0.2, c["u"].size))
            label = f"mode {mode} point {k}.{j}"
            _set_point((i3, i2), cj, 0.3 * k + 0.1 * j)
            dx3, dx2 = i3.get_dx(), i2.get_dx()
            y3, y2 = i3.get3(U3), i2.get(u2)
            assert np.array_equal(_bits(dx3), _bits(dx2)), \
                f"{label}: derivatives FMI 3.0 vs FMI 2.0 differ: {dx3 - dx2}"
            diff = [u2[m] for m in np.flatnonzero(_bits(y3) != _bits(y2))]
            assert not diff, f"{label}: FMI 3.0 outputs differ from FMI 2.0's: {diff}"
            # the reference
            f, y = E.rhs_outputs_ext(cj["x"], cj["u"], mode, c["P"], c["K_p"], c["K_i"],
                                     c["lambda2"])
            tol = _tol(cj, mode)
            n2 = 2 * N
            for blk in (slice(0, 3), slice(3, 3 + N), slice(3 + N, 3 + n2),
                        slice(3 + n2, 6 + n2), slice(6 + n2, 9 + n2)):
                if not np.any(f[blk]):
                    assert np.all(dx3[blk] == 0.0), (label, blk, dx3[blk])
                    continue
                e = _rel(dx3[blk], f[blk])
                worst = max(worst, e)
                assert e <= tol, f"{label}: derivatives {blk}: rel err {e:.2e}\n{dx3[blk]}\n{f[blk]}"
            groups: dict = {}
            for m, nm in enumerate(u2):
                groups.setdefault(nm.split("[")[0], []).append(m)
            floors = dict(det_J_inx=c["P"].h / c["P"].r ** 3)
            for g, idx in groups.items():
                ref = np.array([y[u2[m]] for m in idx])
                e = _rel(y3[idx], ref, floors.get(g, 0.0))
                worst = max(worst, e)
                assert e <= tol, f"{label}: {g}: rel err {e:.2e}: {y3[idx]} vs {ref}"
            assert y["power_dissipated"] > 0.0
            if j == 0:   # the limit acts on some wheels, not all
                cl = _clamped(y, c["P"])
                assert cl.any() and not cl.all(), (cl, c["P"].tau_max)
                assert np.array_equal(_clamped(dict(zip(u2, y3)), c["P"]), cl)
            # the normal loads carry the weight
            P = c["P"]
            nl = y3[[u2.index(f"normal_load[{i}]") for i in range(1, N + 1)]]
            m_tot = P.M_p + N * (P.m_l + P.m_w)
            assert abs(nl.sum() - m_tot * E.G_ACC) <= 1e-12 * m_tot * E.G_ACC
    finally:
        i3.free()
        i2.free()
    record(f"ME extensions mode {mode} derivatives and outputs vs reference (rel)", worst)


# ====================================================================== derivatives
def _check_adjoint(dd, adj, J_fmu, J_ref, rowmax, rng, label):
    """Random seeds: J s and wᵀ J against the reference, the adjoint against the directional
    Jacobian and vᵀ(J w) = (Jᵀ v)ᵀ w; returns the largest deviations (directional, adjoint,
    consistency)."""
    nu, nk = J_ref.shape
    d_dd = d_adj = d_cons = 0.0
    for _ in range(3):
        s = rng.normal(0, 1, nk) * 10.0 ** rng.uniform(-2, 2)
        got = dd(s)
        d = float(np.max(np.abs(got - J_ref @ s) / (rowmax * np.sum(np.abs(s)) + 1e-300)))
        assert d <= RTOL_DD, f"{label}: J s: {d:.2e}"
        d_dd = max(d_dd, d)
        w = rng.normal(0, 1, nu) * 10.0 ** rng.uniform(-2, 2)
        got = adj(w)
        scale = float(np.sum(np.abs(w) * rowmax)) + 1e-300
        d = float(np.max(np.abs(got - J_ref.T @ w))) / scale
        assert d <= RTOL_DD, f"{label}: adjoint vs reference Jᵀ w: {d:.2e}"
        d_adj = max(d_adj, d)
        d = float(np.max(np.abs(got - J_fmu.T @ w))) / scale
        assert d <= RTOL_ADJ, f"{label}: adjoint vs (directional J)ᵀ w: {d:.2e}"
        # vᵀ(J s) = (Jᵀ v)ᵀ s with both calls of the FMU
        lhs, rhs = float(w @ dd(s)), float(got @ s)
        scale = float(np.abs(w) @ np.abs(J_ref) @ np.abs(s)) + 1e-300
        d = abs(lhs - rhs) / scale
        assert d <= RTOL_ADJ, f"{label}: vᵀ(J w) {lhs!r} vs (Jᵀ v)ᵀ w {rhs!r}: {d:.2e}"
        d_cons = max(d_cons, d)
    return d_dd, d_adj, d_cons


def _check_slopes(J_fmu, J_ref, u2, cl, label, rowmax):
    """Unit-seed Jacobian vs the reference; tau_applied rows exactly 0 on the clamped wheels."""
    dev = np.abs(J_fmu - J_ref) / (rowmax[:, None] + 1e-300)
    bad = np.unravel_index(int(np.argmax(dev)), dev.shape)
    d = float(dev[bad])
    assert d <= RTOL_DD, (f"{label}: dev {d:.2e} at d{u2[bad[0]]}/d(known {bad[1]}): "
                          f"FMU {J_fmu[bad]!r} vs reference {J_ref[bad]!r}")
    for i in range(N):
        row = J_fmu[u2.index(f"tau_applied[{i + 1}]")]
        if cl[i]:
            assert np.all(row == 0.0), f"{label}: clamped wheel {i + 1}: slope {row}"
        else:
            assert np.any(row != 0.0), f"{label}: free wheel {i + 1}: no slope"
    return d


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", POINTS)
def test_fmi3_me_directional_and_adjoint_with_every_extension(fmu3, fmu, mode, k):
    c = _point(SEED0 + 20 + k, True, mode)
    U3, u2 = _names(fmu3)
    K3 = STATES3 + INPUTS3
    k2 = fmu3.flat_names(K3)
    assert k2 == E.known_names(N), k2
    nu, nk = len(u2), len(k2)
    i3, i2 = _instances(fmu3, fmu, c, mode, "dd")
    try:
        _set_point((i3, i2), c, 0.2 * k)
        _, y = E.rhs_outputs_ext(c["x"], c["u"], mode, c["P"], c["K_p"], c["K_i"], c["lambda2"])
        cl = _clamped(y, c["P"])
        assert cl.any() and not cl.all(), cl
        J_ref = E.jacobian_complex_step(c["x"], c["u"], mode, u2, c["P"], c["K_p"], c["K_i"],
                                        c["lambda2"])
        rowmax = np.max(np.abs(J_ref), axis=1)
        J3 = np.column_stack([i3.dd(U3, K3, np.eye(nk)[j]) for j in range(nk)])
        label = f"ME mode {mode} point {k}"
        d_ref = _check_slopes(J3, J_ref, u2, cl, label, rowmax)
        J2 = np.column_stack([i2.dd(u2, [kn], [1.0]) for kn in k2])
        d_2 = float(np.max(np.abs(J3 - J2) / (np.maximum(rowmax, np.max(np.abs(J2), axis=1))
                                              [:, None] + 1e-300)))
        assert d_2 <= RTOL_DD_FMI2, f"{label}: FMI 3.0 vs FMI 2.0 directional derivatives {d_2:.2e}"
        # the adjoint from unit seeds: the rows of J
        A3 = np.vstack([i3.adjoint(U3, K3, np.eye(nu)[m]) for m in range(nu)])
        d_a = float(np.max(np.abs(A3 - J_ref) / (rowmax[:, None] + 1e-300)))
        assert d_a <= RTOL_DD, f"{label}: adjoint unit seeds vs reference {d_a:.2e}"
        for i in np.flatnonzero(cl):
            m = u2.index(f"tau_applied[{i + 1}]")
            assert np.all(A3[m] == 0.0), (label, i, A3[m])
        rng = np.random.default_rng(zlib.crc32(b"fmi3ext") + 10 * k + mode)
        devs = _check_adjoint(lambda s: i3.dd(U3, K3, s), lambda w: i3.adjoint(U3, K3, w),
                              J3, J_ref, rowmax, rng, label)
        # subsets of whole variables (the new arrays among them), in another order
        for _ in range(4):
            us = [U3[m] for m in rng.permutation(len(U3))[: rng.integers(1, len(U3) + 1)]]
            us = list(dict.fromkeys(us + ["normal_load", "tau_applied", "power_dissipated"]))
            ks = [K3[m] for m in rng.permutation(len(K3))[: rng.integers(1, len(K3) + 1)]]
            ri = [u2.index(n) for n in fmu3.flat_names(us)]
            ci = [k2.index(n) for n in fmu3.flat_names(ks)]
            sub = J3[np.ix_(ri, ci)]
            s = rng.normal(0, 1, len(ci))
            w = rng.normal(0, 1, len(ri))
            sc = np.max(np.abs(sub)) + 1e-300
            assert np.allclose(i3.dd(us, ks, s), sub @ s, rtol=1e-13,
                               atol=1e-13 * sc * np.sum(np.abs(s)))
            assert np.allclose(i3.adjoint(us, ks, w), sub.T @ w, rtol=1e-13,
                               atol=1e-13 * sc * np.sum(np.abs(w)))
        assert np.array_equal(i3.get_x(), c["x"])       # the calls did not touch the state
    finally:
        i3.free()
        i2.free()
    for what, d in zip(("directional vs reference", "FMI 3.0 vs FMI 2.0", "adjoint vs reference",
                        "random seeds vs reference", "random adjoint vs reference",
                        "vᵀ(Jw) vs (Jᵀv)ᵀw"), (d_ref, d_2, d_a) + devs):
        record(f"ME extensions mode {mode} {what}", d)


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(2))
def test_fmi3_cs_directional_and_adjoint_with_every_extension(fmu3, mode, k):
    """CS at initialization (t = t_set: the inputs in effect are u; e_int = 0): outputs w.r.t.
    the inputs (tau an array)."""
    c = _point(SEED0 + 40 + k, True, mode)
    x = c["x"].copy()
    x[3 + 2 * N + 3:] = 0.0
    c = _limit(dict(c, x=x), mode)
    inst = fmu3.instance(f"ext3_cs{mode}")
    inst.initialize(_params(c, mode, 3, extra=dict(
        X_0=x[0], Y_0=x[1], phi_0=x[2], theta_s_0=list(x[3:3 + N]),
        theta_x_0=list(x[3 + N:3 + 2 * N]), X_dot_0=x[3 + 2 * N], Y_dot_0=x[4 + 2 * N],
        phi_dot_0=x[5 + 2 * N])), inputs_dict(c["u"]))
    try:
        states = E.state_names(N)
        assert np.array_equal(inst.get(states), x)
        U3 = outputs3(fmu3)
        u2 = fmu3.flat_names(U3)
        assert set(u2) <= set(E.output_names(N)), sorted(set(u2) - set(E.output_names(N)))
        assert fmu3.flat_names(INPUTS3) == E.input_names(N)
        nk = fmu3.layout(INPUTS3)[2]
        _, y = E.rhs_outputs_ext(x, c["u"], mode, c["P"], c["K_p"], c["K_i"], c["lambda2"])
        cl = _clamped(y, c["P"])
        assert cl.any() and not cl.all(), cl
        J_ref = E.jacobian_complex_step(x, c["u"], mode, u2, c["P"], c["K_p"], c["K_i"],
                                        c["lambda2"], knowns=E.input_names(N))
        rowmax = np.max(np.abs(E.jacobian_complex_step(x, c["u"], mode, u2, c["P"], c["K_p"],
                                                       c["K_i"], c["lambda2"])), axis=1)
        J3 = np.column_stack([inst.dd(U3, INPUTS3, np.eye(nk)[j]) for j in range(nk)])
        label = f"CS mode {mode} point {k}"
        d_ref = _check_slopes(J3, J_ref, u2, cl, label, rowmax)
        rng = np.random.default_rng(zlib.crc32(b"fmi3ext cs") + 10 * k + mode)
        devs = _check_adjoint(lambda s: inst.dd(U3, INPUTS3, s),
                              lambda w: inst.adjoint(U3, INPUTS3, w), J3, J_ref, rowmax, rng,
                              label)
        assert np.array_equal(inst.get(states), x)
    finally:
        inst.free()
    for what, d in zip(("directional vs reference", "random seeds vs reference",
                        "random adjoint vs reference", "vᵀ(Jw) vs (Jᵀv)ᵀw"), (d_ref,) + devs):
        record(f"CS extensions mode {mode} {what}", d)
