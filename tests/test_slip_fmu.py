"""C3Pslip.fmu (FMI 2.0) and C3Pslip3.fmu (FMI 3.0), the wheel-slip model of c3p-model.md §11
(fmu-interface.md "Slip model"), against the independent sympy reference reference/slip_sympy.py
and against themselves where the reference has nothing to say (CS vs ME, the FMU's Jacobian vs
differences of its own f).  Names and layouts come from the spec (slip_fmu_helpers.py)."""
from __future__ import annotations

import zipfile
from ctypes import c_double

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu
from scipy.integrate import cumulative_simpson

from fmi3_helpers import raw_md
from fmi_cases import expect_error
from fmu_helpers import ERROR, OK, call_status, expand, run_scenario, scenario_params
from me_helpers import inputs_dict
from reference import extensions_sympy as E
from reference import slip_sympy as S
from reference.scenarios import SCENARIOS
from slip_fmu_helpers import (DD_OUTPUTS, DERIVATIVES, DERIVATIVES3, INPUTS, INPUTS3, KNOWNS,
                              SLIP_OUTPUTS, STATES, STATES3, UNKNOWNS, fmu_fd_jacobian,
                              fmu_jacobian, fmu_params, me_instance, point, ref_derivative_jacobian,
                              ref_output_jacobian, ref_outputs, rel, row_scaled, ulp_sensitivity,
                              TS_6B, ramp_run, advance)
from test_reference_slip import FRICTION

RTOL = 1e-12        # f and outputs vs the reference, unless the problem's own round-off is larger
DD_REF, DD_FD = 1e-9, 1e-7   # Jacobian vs the reference (as the other FMUs), vs 6th-order differences


def _unit(v):
    return v.unit or (v.declaredType.unit if v.declaredType is not None else None)


def _tol(c, metric):
    """1e-12, or 10 x the reference's spread under 1-ulp perturbations of x and u where that is
    larger: near rolling the slip velocity is a difference of O(|v|) terms and the friction's slope
    mu N / v_c amplifies its rounding (measured up to 8e-11 for slips of 1e-3 rad/s); mode 1 adds
    the DLS solve's condition number.  Two correct implementations differ by that much."""
    return max(RTOL, 10.0 * ulp_sensitivity(c, metric))


# ====================================================================== 1. descriptions
def test_fmi2_description(slip_fmu_file, slip_fmu, fmu):
    """Both interfaces as C3Pslip, the 21 states in spec order with their derivative links, mu and
    v_c with the spec's defaults and units, C3P.fmu's table first, fmpy's validation clean."""
    assert validate_fmu(slip_fmu_file) == []
    md = slip_fmu.md
    assert md.coSimulation.modelIdentifier == "C3Pslip" == md.modelExchange.modelIdentifier
    assert "binaries/linux64/C3Pslip.so" in zipfile.ZipFile(slip_fmu_file).namelist()
    assert md.numberOfContinuousStates == 21 and md.numberOfEventIndicators == 0
    assert [u.variable.name for u in md.derivatives] == DERIVATIVES
    assert [u.variable.derivative.name for u in md.derivatives] == STATES
    for x in (md.coSimulation, md.modelExchange):
        assert x.providesDirectionalDerivative and x.canGetAndSetFMUstate and x.canSerializeFMUstate
    v = slip_fmu.vars
    for name, start, unit in (("mu", 0.8, "1"), ("v_c", 1e-3, "m/s")):
        p = v[name]
        assert (p.causality, p.variability, p.type) == ("parameter", "fixed", "Real"), name
        assert float(p.start) == start and _unit(p) == unit, name
        assert p.min is not None and float(p.min) >= 0.0, name   # min/max = what is accepted
    assert float(v["v_c"].min) > 0.0
    for name, val in E.EXTENSION_DEFAULTS.items():                # §10 parameters, all off
        assert float(v[name].start) == val, name
    by_vr = lambda f: [x.name for x in sorted(f.md.modelVariables, key=lambda x: x.valueReference)]
    base = by_vr(fmu)
    assert by_vr(slip_fmu) == base + ["mu", "v_c"] + SLIP_OUTPUTS[:3 + 6] + ["slip_indicator"] \
        + SLIP_OUTPUTS[9:-2] + ["power_slip"]
    for n in SLIP_OUTPUTS:
        assert (v[n].causality, v[n].variability) == ("output", "continuous"), n
    assert [_unit(v[n]) for n in ("v_sensed[1]", "v_sensed[3]", "slip_long[1]", "slip_lat[3]",
                                  "friction_force_long[2]", "friction_force_lat[3]", "power_slip")
            ] == ["m/s", "rad/s", "m/s", "m/s", "N", "N", "W"]


def test_fmi3_description(slip_fmu3_file, slip_fmu3):
    """FMI 3.0, both interfaces as C3Pslip with adjoint derivatives, the states as whole FMI 3.0
    variables in spec order, slip_residual an array of 6, v_sensed as three scalars."""
    assert validate_fmu(slip_fmu3_file) == []
    assert "binaries/x86_64-linux/C3Pslip.so" in zipfile.ZipFile(slip_fmu3_file).namelist()
    root = raw_md(slip_fmu3_file)
    assert root.get("fmiVersion") == "3.0" and root.get("instantiationToken")
    for tag in ("ModelExchange", "CoSimulation"):
        el = root.find(tag)
        assert el is not None and el.get("modelIdentifier") == "C3Pslip", tag
        for a in ("providesDirectionalDerivatives", "providesAdjointDerivatives",
                  "canGetAndSetFMUState", "canSerializeFMUState"):
            assert el.get(a) == "true", (tag, a)
    md = slip_fmu3.md
    assert md.numberOfContinuousStates == 21
    assert [u.variable.name for u in md.derivatives] == DERIVATIVES3
    assert [u.variable.derivative.name for u in md.derivatives] == STATES3
    v = slip_fmu3.vars
    assert float(v["mu"].start) == 0.8 and float(v["v_c"].start) == 1e-3
    dims = {n: [d.start for d in v[n].dimensions] for n in ("slip_residual", "slip_long",
            "slip_lat", "friction_force_long", "friction_force_lat", "theta_s_dot", "theta_x_dot")}
    assert dims == dict(slip_residual=[6], slip_long=[3], slip_lat=[3], friction_force_long=[3],
                        friction_force_lat=[3], theta_s_dot=[3], theta_x_dot=[3])
    for n in ("X_dot_sensed", "Y_dot_sensed", "phi_dot_sensed", "slip_indicator", "power_slip"):
        assert v[n].causality == "output" and not v[n].dimensions, n


# ====================================================================== 2. f and outputs vs reference
POINTS = [(1.0, False), (0.1, False), (1e-3, False), (0.3, True)]   # (slip [rad/s], torque limit)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(len(POINTS)))
def test_me_derivatives_match_the_reference(request, version, mode, k):
    """fmi2GetDerivatives / fmi3GetContinuousStateDerivatives at random states and parameters
    (§10 on, mu and v_c drawn, one wheel at tau_max in the last point) = the reference's dx/dt."""
    c = point(k, mode, *POINTS[k])
    inst = me_instance(request.getfixturevalue("slip_fmu" if version == 2 else "slip_fmu3"), c)
    try:
        dx = inst.get_dx()
    finally:
        inst.free()
    f, _ = ref_outputs(c)
    assert np.array_equal(dx[:9], c["x"][9:18])            # dq/dt is the state qdot itself
    tol = _tol(c, lambda a, b: rel(a[0], b[0]))
    e = rel(dx, f)
    print(f"FMI {version} mode {mode} slip {POINTS[k][0]:g}: rel {e:.2e} (tol {tol:.1e})")
    assert e <= tol, f"dx/dt: rel {e:.2e} > {tol:.1e}\n{dx}\n{f}"
    if mode == 0:
        assert np.all(dx[18:] == 0.0)
    else:
        te = _tol(c, lambda a, b: rel(a[0][18:], b[0][18:]))
        assert rel(dx[18:], f[18:]) <= te, (dx[18:], f[18:])


OUT_GROUPS = ["v_sensed", "slip_residual", "slip_long", "slip_lat", "friction_force_long",
              "friction_force_lat", "tau_applied", "a", "theta_s_ddot", "theta_x_ddot",
              "normal_load", "slip_indicator", "power_slip", "kinetic_energy", "power_drive",
              "power_dissipated"]


@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(3))
def test_me_slip_outputs_match_the_reference(slip_fmu, mode, k):
    """The slip outputs (and T, the powers, tau_applied, a) at the points of the test above."""
    c = point(k, mode, *POINTS[k])
    inst = me_instance(slip_fmu, c)
    _, y = ref_outputs(c)
    worst = (0.0, "")
    try:
        for g in OUT_GROUPS:
            names = [n for n in y if n.split("[")[0] == g]
            got, exp = inst.get(names), np.array([y[n] for n in names])
            tol = _tol(c, lambda a, b: rel([a[1][n] for n in names], [b[1][n] for n in names]))
            assert rel(got, exp) <= tol, f"{g}: rel {rel(got, exp):.2e} > {tol:.1e}: {got} vs {exp}"
            worst = max(worst, (rel(got, exp), g))
    finally:
        inst.free()
    print(f"mode {mode} slip {POINTS[k][0]:g}: largest rel deviation {worst[0]:.1e} ({worst[1]})")


# ====================================================================== 3. directional derivatives
@pytest.mark.parametrize("mode", [0, 1])
@pytest.mark.parametrize("k", range(3))
def test_me_directional_derivatives(slip_fmu, mode, k):
    """ME fmi2GetDirectionalDerivative (unknowns: the 21 derivatives and the slip outputs, T, the
    powers, tau_applied; knowns: the 21 states and 9 inputs) = 6th-order differences of the FMU's
    own f and outputs, = the reference's symbolic Jacobian (derivatives) and complex step
    (outputs); a random seed gives J s; the state is untouched."""
    c = point(10 + k, mode, (1.0, 0.1, 0.3)[k], clamp=k == 2)
    inst = me_instance(slip_fmu, c)
    try:
        J = fmu_jacobian(inst, UNKNOWNS, KNOWNS)
        s = np.random.default_rng(k).normal(0, 1, len(KNOWNS))
        got = inst.dd(UNKNOWNS, KNOWNS, s)
        assert np.max(np.abs(got - J @ s) / (np.max(np.abs(J), axis=1) * np.sum(np.abs(s))
                                               + 1e-300)) <= 1e-13
        d_fd = row_scaled(J, fmu_fd_jacobian(inst, UNKNOWNS))
        assert np.array_equal(inst.get_x(), c["x"])
    finally:
        inst.free()
    nd = len(DERIVATIVES)
    d_f = row_scaled(J[:nd], ref_derivative_jacobian(c))
    d_y = row_scaled(J[nd:], ref_output_jacobian(c, DD_OUTPUTS))
    print(f"mode {mode} point {k}: vs differences {d_fd:.1e}, vs reference f {d_f:.1e}, y {d_y:.1e}")
    assert d_fd <= DD_FD and d_f <= DD_REF and d_y <= DD_REF, (d_fd, d_f, d_y)


@pytest.mark.parametrize("kind", ["me", "cs"])
@pytest.mark.parametrize("mode", [0, 1])
def test_fmi3_adjoint_is_the_transpose_of_the_directional(slip_fmu3, slip_fmu, kind, mode):
    """fmi3GetAdjointDerivative(w) = Jᵀ w with J from fmi3GetDirectionalDerivative (whole FMI 3.0
    variables, unit seeds), and that J = C3Pslip.fmu's fmi2 one; ME (derivatives and outputs over
    states and inputs) and CS (outputs over inputs, at the rolling initial state)."""
    c = point(20, mode, 0.5)
    outs3 = [v.name for v in slip_fmu3.md.modelVariables if v.causality == "output"]
    if kind == "me":
        i3, i2 = me_instance(slip_fmu3, c, "adj3"), me_instance(slip_fmu, c, "adj2")
        U3, K3 = DERIVATIVES3 + [n for n in outs3 if n not in DERIVATIVES3], STATES3 + INPUTS3
    else:
        x = c["x"]
        p = fmu_params(c["P"], mode, c["K_p"], c["K_i"], c["lambda2"], dict(
            X_0=x[0], Y_0=x[1], phi_0=x[2], theta_s_0=list(x[3:6]), theta_x_0=list(x[6:9]),
            v_0=list(x[9:12])))
        i3, i2 = slip_fmu3.instance("adj3_cs"), slip_fmu.instance("adj2_cs")
        for i in (i3, i2):
            i.initialize(p, inputs_dict(c["u"]))
        U3, K3 = outs3, INPUTS3
    try:
        u2, k2 = slip_fmu3.flat_names(U3), slip_fmu3.flat_names(K3)
        assert k2 == (KNOWNS if kind == "me" else INPUTS), k2
        nk = len(k2)
        J3 = np.column_stack([i3.dd(U3, K3, e) for e in np.eye(nk)])
        J2 = np.column_stack([i2.s.getDirectionalDerivative(i2.vr(u2), i2.vr([k]), [1.0])
                              for k in k2])
        assert np.any(J3) and row_scaled(J3, J2) <= 1e-13, row_scaled(J3, J2)
        rowmax = np.max(np.abs(J3), axis=1)
        for w in np.random.default_rng(mode).normal(0, 1, (3, len(u2))):
            got = i3.adjoint(U3, K3, w)
            assert np.max(np.abs(got - J3.T @ w)) <= 1e-13 * (np.abs(w) @ rowmax + 1e-300)
    finally:
        i3.free()
        i2.free()


# ====================================================================== 4. CS vs ME
CMP = ["X", "Y", "phi", "theta_s", "theta_x", "v", "theta_s_dot", "theta_x_dot"]


def test_cs_rodas4_equals_me_cvode(slip_fmu):
    """fig9p (mode 1, v_ref = (0.5, 0.5, 0) from the near-singular 135° start, the casters flip)
    for 2 s: CS (Rodas4, rel_tol 1e-10, abs_tol 1e-12, 5 ms steps) vs fmpy's CVode on the ME
    interface (BDF, rtol 1e-10, atol 1e-10).  Two integrators of one f at 1e-10: 3e-5 (scaled by
    max(1, |value|)) as for C3P.fmu's fig9p, where the flips amplify the solvers' error."""
    sc, T = SCENARIOS["fig9p"], 2.0
    n = int(round(T / sc.dt))
    cs, _ = run_scenario(slip_fmu, sc, S.SDEFAULT, n_steps=n)
    sig = np.array([(t, 0, 0, 0, 0.5, 0.5, 0, 0, 0, 0) for t in (0.0, T)],
                   dtype=[("time", float)] + [(m, float) for m in INPUTS])
    names = STATES[:18]
    me = simulate_fmu(slip_fmu.path, fmi_type="ModelExchange", solver="CVode",
                      relative_tolerance=1e-10, stop_time=T, output_interval=sc.dt,
                      start_values=expand(scenario_params(sc, S.SDEFAULT)), input=sig,
                      output=names, model_description=slip_fmu.md)
    idx = [int(np.flatnonzero(np.abs(me["time"] - t) <= 1e-9)[-1]) for t in cs["t"]]
    got = np.column_stack([me[m][idx] for m in names])
    exp = np.column_stack([np.reshape(cs[g], (n + 1, -1)) for g in CMP])
    dev = np.abs(got - exp) / np.maximum(1.0, np.max(np.abs(exp), axis=0))
    groups = {g: float(np.max(dev[:, [j for j, m in enumerate(names) if m.split("[")[0] == g]]))
              for g in CMP}
    print("CS vs ME (scaled): " + ", ".join(f"{g} {d:.2e}" for g, d in groups.items()))
    assert max(groups.values()) <= 3e-5, groups
    assert np.max(np.abs(cs["theta_s"][-1] - cs["theta_s"][0])) > 2.0      # the flip happened


# ====================================================================== 5. the v_c -> 0 limit
V_CS = (1e-3, 5e-4, 2.5e-4)


@pytest.mark.parametrize("sc_id, seconds, largest", [("fig6b", 1.0, 1e-5), ("torque_const", 1.0, 1e-5),
                                                     ("fig9p", 3.0, 1e-4)])
def test_tends_to_the_no_slip_fmu_in_proportion_to_v_c(slip_fmu, fmu, sc_id, seconds, largest):
    """fig6b (mode 1, open loop K_p = K_i = 0 as scenarios.py defines it) and torque_const (mode
    0 from the same start), 1 s, and fig9p (the closed loop through the caster flips), 3 s, mu = 5
    (far from sliding): the largest pose difference to C3P.fmu halves with v_c (ratio in
    [1.5, 2.6]; the reference shows 2.0 for fig6b and torque_const, 3.4e-7 and 2.5e-7 m at
    v_c = 1e-3; fig9p: 1.3e-5 m, ratios 2.000, its flips amplify the contact's compliance)."""
    sc = SCENARIOS[sc_id]
    n = int(round(seconds / sc.dt))
    ref, _ = run_scenario(fmu, sc, n_steps=n)
    devs = []
    for v_c in V_CS:
        out, _ = run_scenario(slip_fmu, sc, S.SDEFAULT.with_(mu=5.0, v_c=v_c), n_steps=n)
        devs.append(max(float(np.max(np.abs(out[g] - ref[g]))) for g in ("X", "Y", "phi")))
    ratios = [a / b for a, b in zip(devs, devs[1:])]
    print(f"{sc_id}: max pose difference " + ", ".join(f"v_c {v:.2e}: {d:.3e}"
                                                       for v, d in zip(V_CS, devs))
          + "; ratios " + ", ".join(f"{r:.3f}" for r in ratios))
    assert devs[0] < largest and all(1.5 < r < 2.6 for r in ratios), (devs, ratios)


# ====================================================================== 6. energy
def test_energy_balance_along_a_cs_run(slip_fmu):
    """Mode 0, constant torques (0.9, -0.6, 0.3) N m from a moving start, mu = 0.1 (mu N r =
    0.39 N m: wheel 1 spins and slides), §10 friction and CoM offset on, 0.5 s in 1 ms steps:
    T(t) - T(t0) = ∫ P_drive - P_diss - P_slip (Simpson), from t0 = 2 ms (after the contact's
    initial layer of ~1e-5 s, which a 1 ms grid cannot integrate).  Tolerance 1e-8 of the energy
    throughput ∫|P_drive| + P_diss + P_slip (82 J): the same quadrature on the reference's
    trajectory (slip_simulate) is off by 2.4e-8 J (3e-10); the rest is room for the solver's local
    errors at rel_tol 1e-10."""
    P = S.SDEFAULT.with_(mu=0.1, **FRICTION)
    h, n, k0 = 1e-3, 500, 2
    inst = slip_fmu.instance("energy")
    inst.initialize(fmu_params(P, 0, extra=dict(
        X_0=0.1, Y_0=-0.2, phi_0=0.3, theta_s_0=list(TS_6B), v_0=[0.1, 0.05, 0.2],
        rel_tol=1e-10, abs_tol=1e-12)), {"tau": [0.9, -0.6, 0.3]})
    names = ["kinetic_energy", "power_drive", "power_dissipated", "power_slip", "slip_indicator"]
    rows = [inst.get(names)]
    try:
        for j in range(n):
            inst.step(h, j * h)
            rows.append(inst.get(names))
    finally:
        inst.free()
    T, Pd, Pdiss, Ps, ind = np.array(rows)[k0:].T
    t = np.arange(k0, n + 1) * h
    W = cumulative_simpson(Pd - Pdiss - Ps, x=t, initial=0.0)
    err = float(np.max(np.abs(T - T[0] - W)))
    through = float(cumulative_simpson(np.abs(Pd) + Pdiss + Ps, x=t)[-1])
    W_slip = float(cumulative_simpson(Ps, x=t)[-1])
    print(f"|T - T0 - W| <= {err:.2e} J of {through:.2f} J throughput (W_slip {W_slip:.2f} J, "
          f"T {T[-1]:.3f} J, slip indicator up to {ind.max():.3g})")
    assert np.all(Ps >= 0.0) and np.all(Pdiss >= 0.0)
    assert W_slip > 1.0 and ind.max() > 1.0                 # it really slides
    assert err <= 1e-8 * through


# ====================================================================== 7. slip detection
def test_slip_indicator_detects_slip(slip_fmu):
    """mu = 0.2 with a 4 m/s² ramp (118 N needed, 58 N available: the wheels spin) against mu =
    0.8 with 0.1 m/s²: the indicator starts at 0 (rolling), rises far above in the hard run
    (reference: 1.5e3 rad/s) and stays small in the gentle one (reference: 7.7e-4); it is the
    norm of slip_residual throughout."""
    peaks = {}
    for key, mu, acc in (("hard", 0.2, 4.0), ("gentle", 0.8, 0.1)):
        inst, rows = ramp_run(slip_fmu, mu, acc, name=key)
        inst.free()
        ind, res = rows[:, 0], rows[:, 1:]
        assert ind[0] <= 1e-12, (key, ind[0])
        assert np.all(np.abs(np.linalg.norm(res, axis=1) - ind) <= 1e-14 * ind + 1e-300), key
        peaks[key] = float(ind.max())
    print(f"slip indicator peak: hard {peaks['hard']:.3g}, gentle {peaks['gentle']:.3g} rad/s")
    assert peaks["hard"] > 1.0 and peaks["gentle"] < 1e-2
    assert peaks["hard"] > 1e3 * peaks["gentle"]


# ====================================================================== 8. FMU state, bad input
def test_fmu_state_round_trip_is_bit_identical(slip_fmu):
    """CS, mode 1, mid-slip (the hard ramp at 0.2 s): get/set, and serialize into a fresh and
    into a differently initialized instance, continue bit for bit; inputs are part of the state."""
    inst, _ = ramp_run(slip_fmu, 0.2, 4.0, t_end=0.2, name="src")
    st = inst.s.getFMUstate()
    a = advance(inst, 0.2)
    inst.s.setFMUstate(st)
    assert np.array_equal(advance(inst, 0.2), a)
    inst.set({"v_ref": [1.0, 1.0, 1.0], "a_ref": [0.0, 0.0, 0.0]})
    inst.s.setFMUstate(st)
    assert np.array_equal(advance(inst, 0.2), a)
    blob = inst.s.serializeFMUstate(st)
    other = slip_fmu.instance("other")
    other.initialize(fmu_params(S.SDEFAULT.with_(mu=0.5), 0), {"tau": [0.1, 0.2, 0.3]})
    fresh = slip_fmu.instance("fresh")
    try:
        for i in (other, fresh):
            i.s.setFMUstate(i.s.deSerializeFMUstate(blob))
            b = advance(i, 0.2)
            assert np.array_equal(b, a), (i.s.instanceName, np.max(np.abs(b - a)))
        assert other.get1("mu") == 0.2
    finally:
        for i in (inst, other, fresh):
            i.free()


@pytest.mark.parametrize("name,value", [("mu", float("nan")), ("v_c", float("inf")),
                                        ("mu", -0.1), ("v_c", 0.0)])
def test_bad_parameters_are_refused(slip_fmu, name, value):
    """Non-finite: fmi2SetReal refuses it (fmi2Error, a log line, not taken).  Below the
    accepted range (mu < 0, v_c <= 0; the XML's min): refused by fmi2SetReal, or else by
    fmi2ExitInitializationMode with an error log line naming the parameter.  Afterwards the
    instance initializes (after fmi2Reset where needed) and steps normally."""
    inst = slip_fmu.instance("bad")
    s = inst.s
    try:
        s.setupExperiment(startTime=0.0)
        inst.log.clear()
        st = call_status(lambda: inst.set({name: value}))
        if not np.isfinite(value):
            assert st == ERROR and any(lv == ERROR and "fmi2SetReal" in m
                                       for lv, _, m in inst.log), (st, inst.log)
            s.enterInitializationMode()
            assert inst.get1(name) == float(slip_fmu.vars[name].start)
            s.exitInitializationMode()
        else:
            assert float(slip_fmu.vars[name].min) > value          # outside what the XML admits
            if st == OK:
                s.enterInitializationMode()
                inst.log.clear()
                assert call_status(lambda: s.fmi2ExitInitializationMode(s.component)) == ERROR
                assert any(lv == ERROR and name in m for lv, _, m in inst.log), inst.log
            else:
                assert st == ERROR and any(lv == ERROR for lv, _, m in inst.log), (st, inst.log)
            s.reset()
            inst.initialize(fmu_params(S.SDEFAULT, 0), {"tau": [0.1, 0.0, 0.0]})
        inst.step(0.01, 0.0)
        assert np.all(np.isfinite(inst.get(["X", "v[1]", "slip_indicator"])))
    finally:
        inst.free()


def test_wrong_nx_is_refused_and_nothing_is_lost(slip_fmu):
    """ME: fmi2SetContinuousStates / fmi2GetDerivatives / fmi2GetContinuousStates with nx != 21
    are fmi2Error with a log line; state and derivatives are unchanged afterwards."""
    c = point(30, 0, 0.5)
    inst = me_instance(slip_fmu, c)
    s, comp = inst.s, inst.s.component
    try:
        dx0 = inst.get_dx()
        for nx in (20, 22):
            buf = (c_double * 40)(*([9.0] * 40))
            for fn in ("fmi2SetContinuousStates", "fmi2GetDerivatives", "fmi2GetContinuousStates"):
                expect_error(inst, fn, lambda: getattr(s, fn)(comp, buf, nx), nx)
        assert np.array_equal(inst.get_x(), c["x"]) and np.array_equal(inst.get_dx(), dx0)
    finally:
        inst.free()
