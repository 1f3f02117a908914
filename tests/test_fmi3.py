"""The FMI 3.0 FMU C3P3.fmu (fmu-interface.md "FMI 3.0 (C3P3.fmu)"), through fmpy's FMI 3.0 layer
(FMU3Slave, FMU3Model, ctypes on the fmi3* functions):

* validation and the description: fmiVersion 3.0, instantiationToken, both interfaces, arrays
  with Dimension, units, ModelStructure (Output / ContinuousStateDerivative / InitialUnknown
  consistent with C3P.fmu's, read through the FMI 2.0 -> 3.0 name mapping of the spec);
* fmpy simulate_fmu of C3P3.fmu in CS and ME against C3P.fmu (FMI 2.0) on the same grid, and the
  step-by-step scenario driver of the FMI 2.0 tests (fig9p, a torque run) through fmi3 calls;
* arrays: whole, mixed with scalars in one call, repeated; Int32 `mode`;
* fmi3GetDirectionalDerivative (array knowns/unknowns, nSeed/nSensitivity = element counts) and
  fmi3GetAdjointDerivative (= seedᵀ J) against the independent reference
  (reference/jacobian.py) and against C3P.fmu's fmi2GetDirectionalDerivative, ME and CS;
* FMU state get/set/serialize/deserialize through fmi3 functions, bit for bit;
* bad calls, one subprocess per case (fmi3_cases.py).
"""
from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
import zlib

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import fmi3_cases
from conftest import TESTS_DIR
from fmi3_helpers import (CASTER, DERIVATIVES3, INPUTS3, PLATFORM, STATES3, Fmu3, from2, to3,
                          raw_f64, raw_i32, raw_vrs, call_status, OK)
from fmu_helpers import OUT_SCALAR, OUT_VEC, expand, run_scenario, scenario_params
from me_helpers import MeInstance, SINGULAR, inputs_dict, me_params, random_point
from reference import jacobian as RJ
from reference.params import DEFAULT
from reference.scenarios import SCENARIOS
from test_fmi_behaviour import DEFAULTS, EXPECTED_UNITS, VEC_UNITS
from traj_common import fmu_run

MAX_DEV: dict = {}        # label -> largest deviation (printed by the terminal summary)


def _record(label, dev):
    MAX_DEV[label] = max(MAX_DEV.get(label, 0.0), float(dev))


def _raw_md(fmu_file):
    with zipfile.ZipFile(fmu_file) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


# ====================================================================== description
def test_fmi3_fmu_validates(fmu3_file):
    problems = validate_fmu(fmu3_file)
    assert problems == [], problems


def test_fmi3_package_and_interfaces(fmu3_file, fmu3, fmu):
    with zipfile.ZipFile(fmu3_file) as z:
        names = z.namelist()
    assert "modelDescription.xml" in names and "documentation/index.html" in names
    assert "binaries/x86_64-linux/C3P.so" in names, names
    assert not any("\\" in n for n in names)
    root = _raw_md(fmu3_file)
    assert root.get("fmiVersion") == "3.0"
    assert root.get("guid") is None
    token = root.get("instantiationToken")
    assert token and token == fmu3.md.instantiationToken
    assert root.get("variableNamingConvention") == "structured"
    for tag in ("ModelExchange", "CoSimulation"):
        el = root.find(tag)
        assert el is not None, f"no <{tag}>"
        assert el.get("modelIdentifier") == "C3P"
        for attr in ("canGetAndSetFMUState", "canSerializeFMUState",
                     "providesDirectionalDerivatives", "providesAdjointDerivatives"):
            assert el.get(attr) == "true", (tag, attr, el.attrib)
        assert el.get("canBeInstantiatedOnlyOncePerProcess") in (None, "false")
        assert el.get("needsExecutionTool") in (None, "false")
    cs = root.find("CoSimulation")
    assert cs.get("canHandleVariableCommunicationStepSize") == "true"
    assert cs.get("hasEventMode") in (None, "false")
    assert root.find("ScheduledExecution") is None
    assert fmu3.md.numberOfContinuousStates == 15
    assert fmu3.md.numberOfEventIndicators == 0
    # the same model: same modelName, generation tool (equations hash) and version as C3P.fmu
    r2 = _raw_md(fmu.path)
    for a in ("modelName", "generationTool", "version"):
        assert root.get(a) == r2.get(a), a


def _unit(v):
    return v.unit or (v.declaredType.unit if v.declaredType is not None else None)


def test_fmi3_variables_are_the_fmi2_variables_renamed(fmu3, fmu):
    """Every FMI 2.0 variable has its FMI 3.0 counterpart of the spec's mapping with the same
    unit, causality, variability and start; per-caster groups are Float64 arrays of one
    Dimension 3, platform quantities scalars; nothing else is added except `time`."""
    v3 = fmu3.vars
    problems = []
    seen = set()
    for v2 in fmu.md.modelVariables:
        n3, i = to3(v2.name)
        seen.add(n3)
        if n3 not in v3:
            problems.append(f"{v2.name} -> {n3}: missing")
            continue
        v = v3[n3]
        if (i is None) != (not v.dimensions):
            problems.append(f"{n3}: array {bool(v.dimensions)}, expected {i is not None}")
        if _unit(v) != _unit(v2):
            problems.append(f"{n3}: unit {_unit(v)!r} vs FMI 2.0 {_unit(v2)!r}")
        if v.causality != v2.causality or v.variability != v2.variability:
            problems.append(f"{n3}: {v.causality}/{v.variability} vs FMI 2.0 "
                            f"{v2.causality}/{v2.variability}")
        if v2.start is not None:
            starts = str(v.start).split()
            s = starts[i] if i is not None else starts[0] if starts else None
            if s is None or float(s) != float(v2.start):
                problems.append(f"{n3}: start {v.start!r} vs FMI 2.0 {v2.name} {v2.start!r}")
        want = {"Real": "Float64", "Integer": "Int32"}[v2.type]
        if v.type != want:
            problems.append(f"{n3}: type {v.type}, expected {want}")
    for n in CASTER:
        v = v3[n]
        if v.type != "Float64" or [d.start for d in v.dimensions] != [3]:
            problems.append(f"{n}: {v.type} with dimensions {[d.start for d in v.dimensions]}")
    for comps in PLATFORM.values():
        for c in comps:
            if v3[c].dimensions:
                problems.append(f"{c}: must be a scalar")
    extra = set(v3) - seen - {"time"}
    if extra:
        problems.append(f"not in C3P.fmu: {sorted(extra)}")
    t = v3["time"]
    if not (t.valueReference == 0 and t.causality == "independent"):
        problems.append(f"time: vr {t.valueReference}, causality {t.causality}")
    for n in ("mode", "max_internal_steps"):
        if v3[n].type != "Int32":
            problems.append(f"{n}: {v3[n].type}")
    assert not problems, "\n".join(problems)


def test_fmi3_units_as_specified(fmu3):
    units = dict(EXPECTED_UNITS)
    for base, us in VEC_UNITS.items():
        for i, u in enumerate(us):
            units[f"{base}[{i + 1}]"] = u
    wrong = {}
    for n2, u in units.items():
        n3, _ = to3(n2)
        if _unit(fmu3.vars[n3]) != u:
            wrong[n3] = (_unit(fmu3.vars[n3]), u)
    assert not wrong, wrong
    for n, d in DEFAULTS.items():
        assert float(fmu3.vars[n].start) == d, n
    defined = {u.name for u in fmu3.md.unitDefinitions}
    used = {_unit(v) for v in fmu3.md.modelVariables if _unit(v)}
    assert used <= defined, used - defined
    root = _raw_md(fmu3.path)
    for u in root.find("UnitDefinitions"):
        assert u.find("BaseUnit") is not None, u.get("name")


def _merge_kinds(kinds):
    kinds = set(kinds)
    return kinds.pop() if len(kinds) == 1 else "dependent"


def _structure(lst):
    return {u.variable.name: dict(zip([d.name for d in u.dependencies],
                                      u.dependenciesKind or ["dependent"] * len(u.dependencies)))
            for u in lst}


@pytest.mark.parametrize("section", ["outputs", "derivatives", "initialUnknowns"])
def test_fmi3_model_structure_is_fmi2s_by_whole_variables(fmu3, fmu, section):
    """Output / ContinuousStateDerivative / InitialUnknown of C3P3.fmu = C3P.fmu's, with the
    elements' dependencies united per whole FMI 3.0 variable (providesPerElementDependencies is
    false) and the kinds merged (one kind if all elements agree, else 'dependent')."""
    s3 = _structure(getattr(fmu3.md, section))
    s2 = _structure(getattr(fmu.md, section))
    order3 = [u.variable.name for u in getattr(fmu3.md, section)]
    if section == "derivatives":
        assert order3 == DERIVATIVES3, order3
        assert [u.variable.derivative.name for u in fmu3.md.derivatives] == STATES3
    if section == "outputs":
        assert set(order3) == {v.name for v in fmu3.md.modelVariables if v.causality == "output"}
    expected: dict = {}
    for n2, deps in s2.items():
        if n2 == "v_body[3]":           # = phi_dot in FMI 3.0, listed there once (as v[3])
            continue
        n3, _ = to3(n2)
        e = expected.setdefault(n3, {})
        for d, k in deps.items():
            e.setdefault(to3(d)[0], []).append(k)
    expected = {n: {d: _merge_kinds(k) for d, k in deps.items()} for n, deps in expected.items()}
    problems = []
    if set(s3) != set(expected):
        problems.append(f"unknowns: only FMI 3.0 {sorted(set(s3) - set(expected))}, "
                        f"only FMI 2.0 {sorted(set(expected) - set(s3))}")
    for n in set(s3) & set(expected):
        if set(s3[n]) != set(expected[n]):
            problems.append(f"{n}: dependencies only FMI 3.0 {sorted(set(s3[n]) - set(expected[n]))}"
                            f", only FMI 2.0 {sorted(set(expected[n]) - set(s3[n]))}")
        else:
            for d in s3[n]:
                if s3[n][d] != expected[n][d]:
                    problems.append(f"{n} wrt {d}: kind {s3[n][d]!r}, FMI 2.0 elements "
                                    f"give {expected[n][d]!r}")
    assert not problems, "\n".join(problems)


def test_fmi3_documentation_has_the_name_table(fmu3_file, fmu3):
    """fmu-interface.md: documentation/index.html has the table FMI 2.0 name <-> FMI 3.0 name."""
    with zipfile.ZipFile(fmu3_file) as z:
        html = z.read("documentation/index.html").decode()
    missing = [c for comps in PLATFORM.values() for c in comps if c not in html]
    assert not missing, f"C3P3.fmu's documentation/index.html does not name {missing}"


# ====================================================================== FMI 3.0 vs FMI 2.0 runs
# compared groups of FMI 2.0 names (all outputs)
OUTPUT_NAMES2 = list(OUT_SCALAR) + [f"{b}[{i}]" for b in OUT_VEC for i in (1, 2, 3)]
RTOL_VS_FMI2 = 1e-12


def _rel_dev(a, b):
    """max |a - b| / max(1, max |b|) per column, the worst column."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.maximum(1.0, np.max(np.abs(b), axis=0))
    return float(np.max(np.max(np.abs(a - b), axis=0) / scale))


@pytest.mark.parametrize("sc_id", ["fig9p", "torque_steps"])
def test_fmi3_step_by_step_run_equals_fmi2(fmu3, fmu, sc_id):
    """The scenario driver of test_trajectories.py (same grid, same inputs, outputs read after
    every step) through fmi3 calls on C3P3.fmu: every output as C3P.fmu gives it."""
    out2, _ = fmu_run(fmu, sc_id)
    out3, log = run_scenario(fmu3, SCENARIOS[sc_id])
    assert np.array_equal(out2["t"], out3["t"])
    devs = {k: _rel_dev(out3[k], out2[k]) for k in out2 if k != "t"}
    worst = max(devs.values())
    n_diff = sum(int(np.count_nonzero(out3[k] != out2[k])) for k in out2)
    print(f"\n{sc_id}: FMI 3.0 vs FMI 2.0 CS step by step: worst rel dev {worst:.2e}, "
          f"{n_diff} values not bit-identical")
    _record(f"CS step-by-step {sc_id} FMI 3.0 vs FMI 2.0", worst)
    assert worst <= RTOL_VS_FMI2, devs
    assert not [m for s, _, m in log if s >= 2], log
    if sc_id == "fig9p":      # the run went through the flips (spec §7)
        assert np.degrees(out3["theta_s"][-1, 1]) == pytest.approx(315.0, abs=1.0)


SIM_CASES = {
    # scenario, stop time, output interval; constant inputs as start values
    "fig9p": (SCENARIOS["fig9p"], 8.0, 0.005, {"v_ref": [0.5, 0.5, 0.0]}),
    "torque_const": (SCENARIOS["torque_const"], 3.0, 0.01, {"tau": [0.3, -0.2, 0.1]}),
}


def _outputs3(fmu3):
    return [v.name for v in fmu3.md.modelVariables if v.causality == "output"]


@pytest.mark.parametrize("fmi_type", ["CoSimulation", "ModelExchange"])
@pytest.mark.parametrize("case", list(SIM_CASES))
def test_fmpy_simulate_fmu3_equals_fmi2(fmu3, fmu, case, fmi_type):
    """fmpy's simulate_fmu on both FMUs with the same start values, tolerance and grid (CS: the
    FMU's own solver between the points; ME: fmpy's CVode, rtol 1e-10): C3P3.fmu's outputs
    (arrays recorded as arrays) equal C3P.fmu's at every point."""
    sc, t_end, dt, inputs = SIM_CASES[case]
    p = scenario_params(sc)
    p.update(inputs)
    kw = dict(fmi_type=fmi_type, stop_time=t_end, output_interval=dt, relative_tolerance=1e-10)
    if fmi_type == "ModelExchange":
        kw["solver"] = "CVode"
    r2 = simulate_fmu(fmu.path, start_values=expand(p), output=OUTPUT_NAMES2,
                      model_description=fmu.md, **kw)
    outs3 = _outputs3(fmu3)
    r3 = simulate_fmu(fmu3.path, start_values=from2(p), output=outs3,
                      model_description=fmu3.md, **kw)
    assert np.array_equal(r2["time"], r3["time"]), (len(r2), len(r3))
    assert len(r3) >= round(t_end / dt) + 1
    assert r3["theta_s"].shape == (len(r3), 3)
    worst, n_diff = 0.0, 0
    for n2 in OUTPUT_NAMES2:
        n3, i = to3(n2)
        a = r3[n3] if i is None else r3[n3][:, i]
        worst = max(worst, _rel_dev(a, r2[n2]))
        n_diff += int(np.count_nonzero(a != r2[n2]))
    print(f"\n{case} {fmi_type}: simulate_fmu C3P3.fmu vs C3P.fmu: worst rel dev {worst:.2e}, "
          f"{n_diff} values not bit-identical")
    _record(f"simulate_fmu {fmi_type} {case} FMI 3.0 vs FMI 2.0", worst)
    assert worst <= RTOL_VS_FMI2
    assert np.hypot(r3["X"][-1], r3["Y"][-1]) > 0.1      # it went somewhere


# ====================================================================== arrays, Int32
def _instantiated(fmu3, name="arr"):
    return fmu3.instance(name)


def test_fmi3_arrays_set_whole_and_read_back(fmu3):
    inst = _instantiated(fmu3)
    s = inst.s
    vr = fmu3.vr
    ts0 = [0.3, -1.2, 2.5]
    assert call_status(lambda: s.fmi3SetFloat64(s.component, raw_vrs(vr["theta_s_0"]), 1,
                                                raw_f64(*ts0), 3)) == OK
    assert call_status(lambda: s.fmi3SetInt32(s.component, raw_vrs(vr["mode"]), 1,
                                              raw_i32(1), 1)) == OK
    s.enterInitializationMode(startTime=0.0)
    assert list(s.getFloat64([vr["theta_s_0"]], 3)) == ts0
    assert s.getInt32([vr["mode"]], 1) == [1]
    s.exitInitializationMode()
    assert list(s.getFloat64([vr["theta_s"]], 3)) == ts0
    alpha = s.getFloat64([vr["alpha"]], 3)
    assert alpha == pytest.approx([np.pi / 6, 5 * np.pi / 6, 3 * np.pi / 2], rel=1e-15)
    inst.free()


def test_fmi3_arrays_and_scalars_mixed_in_one_call(fmu3):
    """Several value references of arrays and scalars in one fmi3SetFloat64 / fmi3GetFloat64
    (values flattened in the order of the references, an array contributing its elements);
    the same as setting and reading them one by one, also with a reference repeated."""
    vr = fmu3.vr
    names = ["X_0", "theta_s_0", "phi_dot_0", "theta_x_0", "d"]
    vals = [0.25, 0.4, -0.7, 1.9, 0.3, 1.0, 2.0, 3.0, 0.05]
    a = fmu3.instance("mixed")
    a.s.setFloat64([vr[n] for n in names], vals)
    b = fmu3.instance("single")
    k = 0
    for n in names:
        m = fmu3.size[n]
        b.s.setFloat64([vr[n]], vals[k:k + m])
        k += m
    for i in (a, b):
        i.s.enterInitializationMode(startTime=0.0)
        i.s.setFloat64([vr["tau"], vr["X_dot_ref"]], [0.1, -0.2, 0.3, 0.0])
        i.s.exitInitializationMode()
    ga = a.get3(names)
    assert list(ga) == vals
    reads = ["X", "theta_s", "Y", "theta_x_dot", "alpha", "phi_dot", "tau_applied", "theta_s"]
    got_a = a.get3(reads)
    got_b = np.concatenate([b.get3([n]) for n in reads])
    assert np.array_equal(got_a, got_b)
    _, off, n = fmu3.layout(reads)
    assert len(got_a) == n == 1 + 3 + 1 + 3 + 3 + 1 + 3 + 3
    assert list(got_a[off["X"]:off["X"] + 1]) == [0.25]
    assert list(got_a[1:4]) == [0.4, -0.7, 1.9] == list(got_a[-3:])
    assert list(got_a[off["tau_applied"]:off["tau_applied"] + 3]) == [0.1, -0.2, 0.3]
    for i in (a, b):
        i.step(0.1, 0.0)
    assert np.array_equal(a.get3(reads), b.get3(reads))
    a.free()
    b.free()


def test_fmi3_int32_mode_selects_the_loop(fmu3):
    """mode is an Int32 parameter: mode 1 through fmi3SetInt32 runs the velocity loop."""
    inst = fmu3.instance("mode")
    inst.s.setInt32([fmu3.vr["mode"]], [1])
    inst.s.enterInitializationMode(startTime=0.0)
    inst.s.setFloat64([fmu3.vr["Y_dot_ref"]], [0.1])
    inst.s.exitInitializationMode()
    assert inst.get3_int(["mode", "max_internal_steps"]) == [1, 100000]
    inst.step(0.2, 0.0)
    assert inst.get3(["Y_dot"])[0] > 0.0
    inst.free()


# ====================================================================== directional derivatives
RTOL_DD = 1e-9            # vs the reference Jacobian (on the scale of the row / column)
RTOL_DD_FMI2 = 1e-13      # vs C3P.fmu's fmi2GetDirectionalDerivative (same code: round-off)


def _unknowns3_me(fmu3):
    outs = [n for n in _outputs3(fmu3) if n not in DERIVATIVES3]
    return DERIVATIVES3 + outs


def _fig9p_start():
    x = np.zeros(15)
    x[3:6] = SCENARIOS["fig9p"].ts0
    u = np.array([0, 0, 0, 0.5, 0.5, 0.0, 0, 0, 0], float)
    return dict(P=DEFAULT, x=x, u=u, K_p=4.0, K_i=4.0, lambda2=1e-2)


DD_POINTS = ["random0", "random1", "random2", "zero", "radial", "equal_mod_180", "fig9p_start"]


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
    test_model_exchange_derivatives.py does); for the adjoint seedᵀ J, relative to sum_i |w_i| rowmax_i."""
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
    _record(f"ME directional mode {mode} vs reference", devs[0])
    _record(f"ME directional mode {mode} FMI 3.0 vs FMI 2.0", devs[1])
    _record(f"ME adjoint mode {mode} vs reference", devs[2])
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
    _record(f"CS directional mode {mode} vs reference", worst[0])
    _record(f"CS directional mode {mode} FMI 3.0 vs FMI 2.0", worst[1])
    _record(f"CS adjoint mode {mode} vs reference", worst[2])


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


# ====================================================================== FMU state
F7 = SCENARIOS["fig7p"]


def _start_fig7p(fmu3, name="st"):
    inst = fmu3.instance(name)
    inst.initialize(dict(mode=1, theta_s_0=list(F7.ts0), rel_tol=1e-10, abs_tol=1e-12),
                    {"v_ref": [0.0, 0.0, 0.0], "a_ref": [0.17, 0.0, 0.0]})
    return inst


def _advance(inst, t0, n, h=0.01):
    rows = []
    outs = _outputs3(inst.fmu) + ["e_int_X", "e_int_Y", "e_int_phi", "X_dot_ref_eff"]
    for k in range(n):
        inst.step(h, t0 + k * h if k else t0)
        rows.append(inst.get3(outs))
    return np.array(rows)


def test_fmi3_fmu_state_get_set_bit_for_bit(fmu3):
    inst = _start_fig7p(fmu3)
    _advance(inst, 0.0, 150)
    st = inst.s.getFMUState()
    a = _advance(inst, 1.5, 100)
    inst.set({"a_ref": [0.0, 0.0, 0.0], "v_ref": [1.0, 1.0, 1.0]})   # inputs are state too
    inst.s.setFMUState(st)
    b = _advance(inst, 1.5, 100)
    assert np.array_equal(a, b), np.max(np.abs(a - b))
    inst.s.freeFMUState(st)
    inst.free()


def test_fmi3_fmu_state_serialize_into_other_instances(fmu3):
    inst = _start_fig7p(fmu3, "src")
    _advance(inst, 0.0, 150)
    st = inst.s.getFMUState()
    blob = inst.s.serializeFMUState(st)
    assert isinstance(blob, bytes) and len(blob) > 0
    a = _advance(inst, 1.5, 100)
    st2 = inst.s.deserializeFMUState(blob)
    inst.s.setFMUState(st2)
    assert np.array_equal(_advance(inst, 1.5, 100), a)
    # another instance, initialized with other parameters, mode and inputs, moved on
    other = fmu3.instance("dst")
    other.initialize(dict(mode=0, d=0.05, K_p=1.0, theta_s_0=[1.0, 2.0, 3.0]),
                     {"tau": [1.0, 2.0, 3.0]})
    other.step(0.3, 0.0)
    st3 = other.s.deserializeFMUState(blob)
    other.s.setFMUState(st3)
    assert other.get3(["d"])[0] == 0.04 and other.get3_int(["mode"]) == [1]
    assert np.array_equal(_advance(other, 1.5, 100), a)
    # a fresh instance, only instantiated
    fresh = fmu3.instance("fresh")
    st4 = fresh.s.deserializeFMUState(blob)
    fresh.s.setFMUState(st4)
    assert np.array_equal(_advance(fresh, 1.5, 100), a)
    # serialize -> deserialize -> serialize gives the same bytes
    assert fresh.s.serializeFMUState(st4) == blob
    for i, s_ in ((inst, st), (inst, st2), (other, st3), (fresh, st4)):
        i.s.freeFMUState(s_)
    for i in (inst, other, fresh):
        i.free()


def _rk4(inst, t0, n=20, h=0.01):
    x = inst.get_x()
    t = t0
    rows = []
    for _ in range(n):
        ks = []
        for a, b in ((0, None), (0.5, 0), (0.5, 1), (1.0, 2)):
            inst.set_time(t + a * h)
            inst.set_x(x if b is None else x + a * h * ks[b])
            ks.append(inst.get_dx())
        x = x + h / 6 * (ks[0] + 2 * ks[1] + 2 * ks[2] + ks[3])
        t = t + h
        inst.set_time(t)
        inst.set_x(x)
        inst.s.completedIntegratorStep()
        rows.append(np.concatenate([inst.get_x(), inst.get_dx(),
                                    inst.get3(_unknowns3_me(inst.fmu))]))
    return np.array(rows)


def test_fmi3_me_fmu_state_bit_for_bit(fmu3):
    c = _fig9p_start()
    inst = fmu3.instance("me_state", kind="me")
    inst.initialize(me_params(DEFAULT, 1, extra=dict(theta_s_0=list(c["x"][3:6]))),
                    inputs_dict(c["u"]))
    _rk4(inst, 0.0, n=30)
    st = inst.s.getFMUState()
    run_a = _rk4(inst, 0.3)
    inst.set_time(5.0)
    inst.set_x(np.full(15, 0.1))
    inst.set(inputs_dict(np.ones(9)))
    inst.s.setFMUState(st)
    assert np.array_equal(_rk4(inst, 0.3), run_a)
    blob = inst.s.serializeFMUState(st)
    other = fmu3.instance("me_state_dst", kind="me")
    other.initialize(me_params(DEFAULT.with_(d=0.05), 0, K_p=1.0), inputs_dict(np.ones(9)))
    other.set_x(np.full(15, -0.2))
    st2 = other.s.deserializeFMUState(blob)
    other.s.setFMUState(st2)
    assert other.get3_int(["mode"]) == [1]
    assert np.array_equal(_rk4(other, 0.3), run_a)
    inst.s.freeFMUState(st)
    other.s.freeFMUState(st2)
    inst.free()
    other.free()


def test_fmi3_me_run_equals_fmi2_me_run(fmu3, fmu):
    """The same RK4 through fmi3 ME calls and fmi2 ME calls: identical states, derivatives and
    outputs (ME vs ME, bit for bit expected, 1e-12 asserted)."""
    c = _fig9p_start()
    p = me_params(DEFAULT, 1, extra=dict(theta_s_0=list(c["x"][3:6])))
    i3 = fmu3.instance("me3", kind="me")
    i3.initialize(p, inputs_dict(c["u"]))
    i2 = MeInstance(fmu, "me2")
    i2.initialize(p, inputs_dict(c["u"]))
    U3 = _unknowns3_me(fmu3)
    names2 = fmu3.flat_names(U3)

    def rk4_2(n=100, h=0.01):
        x = i2.get_x()
        t = 0.0
        rows = []
        for _ in range(n):
            ks = []
            for a, b in ((0, None), (0.5, 0), (0.5, 1), (1.0, 2)):
                i2.set_time(t + a * h)
                i2.set_x(x if b is None else x + a * h * ks[b])
                ks.append(i2.get_dx())
            x = x + h / 6 * (ks[0] + 2 * ks[1] + 2 * ks[2] + ks[3])
            t = t + h
            i2.set_time(t)
            i2.set_x(x)
            i2.s.completedIntegratorStep()
            rows.append(np.concatenate([i2.get_x(), i2.get_dx(), i2.get(names2)]))
        return np.array(rows)

    a = _rk4(i3, 0.0, n=100)
    b = rk4_2()
    d = _rel_dev(a, b)
    print(f"\nME RK4 1 s of fig9p, FMI 3.0 vs FMI 2.0: {d:.2e}, "
          f"{int(np.count_nonzero(a != b))} values not bit-identical")
    _record("ME RK4 fig9p FMI 3.0 vs FMI 2.0", d)
    assert d <= RTOL_VS_FMI2
    i3.free()
    i2.free()


# ====================================================================== bad calls
@pytest.mark.parametrize("case", list(fmi3_cases.CASES))
def test_fmi3_bad_call(fmu3_file, case):
    p = subprocess.run([sys.executable, str(TESTS_DIR / "fmi3_cases.py"), fmu3_file, case],
                       capture_output=True, text=True, timeout=120, cwd=str(TESTS_DIR))
    detail = f"\n--- stdout\n{p.stdout[-3000:]}\n--- stderr\n{p.stderr[-5000:]}"
    assert p.returncode == 0 and "CASE OK" in p.stdout, \
        f"case {case}: exit code {p.returncode} (negative = killed by signal){detail}"
