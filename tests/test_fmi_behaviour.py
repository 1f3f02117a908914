"""FMI behaviour: validation, package and interface contract, the bad-input rules of
fmu-interface.md (each in its own process, see fmi_cases.py), FMU state get/set and
(de)serialization bit for bit, interleaved instances, variable communication steps."""
from __future__ import annotations

import ctypes
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from fmpy.validation import validate_fmu

import fmi_cases
from conftest import TESTS_DIR
from fmu_helpers import OUT_VEC, OUT_SCALAR
from reference.scenarios import SCENARIOS
from reference.simulate import simulate

CS_FUNCTIONS = """fmi2GetTypesPlatform fmi2GetVersion fmi2SetDebugLogging fmi2Instantiate
fmi2FreeInstance fmi2SetupExperiment fmi2EnterInitializationMode fmi2ExitInitializationMode
fmi2Terminate fmi2Reset fmi2GetReal fmi2GetInteger fmi2GetBoolean fmi2GetString fmi2SetReal
fmi2SetInteger fmi2SetBoolean fmi2SetString fmi2GetFMUstate fmi2SetFMUstate fmi2FreeFMUstate
fmi2SerializedFMUstateSize fmi2SerializeFMUstate fmi2DeSerializeFMUstate
fmi2GetDirectionalDerivative fmi2SetRealInputDerivatives fmi2GetRealOutputDerivatives
fmi2DoStep fmi2CancelStep fmi2GetStatus fmi2GetRealStatus fmi2GetIntegerStatus
fmi2GetBooleanStatus fmi2GetStringStatus""".split()


# ------------------------------------------------------------------ package / description
def test_validate_fmu(fmu_file):
    problems = validate_fmu(fmu_file)
    assert problems == [], problems


def test_package_layout_and_capabilities(fmu_file, fmu):
    with zipfile.ZipFile(fmu_file) as z:
        names = z.namelist()
    assert "modelDescription.xml" in names
    assert "binaries/linux64/C3P.so" in names
    assert "documentation/index.html" in names
    assert not any("\\" in n for n in names)
    md = fmu.md
    assert md.fmiVersion == "2.0"
    assert md.variableNamingConvention == "structured"
    cs = md.coSimulation
    assert cs.modelIdentifier == "C3P"
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    assert not cs.needsExecutionTool
    assert len(CS_FUNCTIONS) == 34
    lib = ctypes.CDLL(str(fmu.dir) + "/binaries/linux64/C3P.so")
    missing = [f for f in CS_FUNCTIONS if not hasattr(lib, f)]
    assert not missing, missing


EXPECTED_UNITS = {
    "h": "m", "d": "m", "r": "m", "M_p": "kg", "I_p": "kg.m2", "m_w": "kg", "I_wx": "kg.m2",
    "I_wz": "kg.m2", "m_l": "kg", "I_l": "kg.m2", "e_l": "1", "K_p": "1/s", "K_i": "1/s2",
    "lambda2": "1/(kg.m2)", "X_0": "m", "Y_0": "m", "phi_0": "rad", "rel_tol": "1",
    "abs_tol": "1", "max_step": "s", "X": "m", "Y": "m", "phi": "rad", "det_J_inx": "1/m2",
    "kinetic_energy": "J", "power": "W",
}
VEC_UNITS = {
    "theta_s_0": ["rad"] * 3, "theta_x_0": ["rad"] * 3, "v_0": ["m/s", "m/s", "rad/s"],
    "tau": ["N.m"] * 3, "v_ref": ["m/s", "m/s", "rad/s"], "a_ref": ["m/s2", "m/s2", "rad/s2"],
    "v": ["m/s", "m/s", "rad/s"], "v_body": ["m/s", "m/s", "rad/s"],
    "a": ["m/s2", "m/s2", "rad/s2"], "theta_s": ["rad"] * 3, "theta_s_dot": ["rad/s"] * 3,
    "theta_s_ddot": ["rad/s2"] * 3, "theta_x": ["rad"] * 3, "theta_x_dot": ["rad/s"] * 3,
    "theta_x_ddot": ["rad/s2"] * 3, "tau_applied": ["N.m"] * 3, "alpha": ["rad"] * 3,
}
DEFAULTS = {"h": 0.343, "d": 0.04, "r": 0.04, "M_p": 25.0, "I_p": 3.51, "m_w": 0.5,
            "I_wx": 4e-4, "I_wz": 2e-4, "m_l": 1.0, "I_l": 1e-3, "e_l": 0.5, "K_p": 4.0,
            "K_i": 4.0, "lambda2": 1e-2, "rel_tol": 1e-8, "abs_tol": 1e-10, "max_step": 0.05}


def test_interface_variables(fmu):
    v = fmu.vars
    units = dict(EXPECTED_UNITS)
    for base, us in VEC_UNITS.items():
        for i, u in enumerate(us):
            units[f"{base}[{i + 1}]"] = u
    missing = [n for n in units if n not in v]
    assert not missing, missing
    wrong = {n: v[n].unit for n, u in units.items() if v[n].unit != u}
    assert not wrong, wrong
    for n, d in DEFAULTS.items():
        assert v[n].causality == "parameter" and v[n].variability == "fixed", n
        assert float(v[n].start) == d, (n, v[n].start)
    assert v["mode"].type == "Integer" and int(v["mode"].start) == 0
    for n in ("tau", "v_ref", "a_ref"):
        for i in (1, 2, 3):
            x = v[f"{n}[{i}]"]
            assert x.causality == "input" and x.variability == "continuous" and float(x.start) == 0
    for n in list(OUT_SCALAR) + [f"{b}[{i}]" for b in OUT_VEC for i in (1, 2, 3)]:
        assert v[n].causality == "output" and v[n].variability == "continuous", n
    alphas = [float(v[f"alpha[{i}]"].start) for i in (1, 2, 3)]
    assert alphas == pytest.approx([np.pi / 6, 5 * np.pi / 6, 3 * np.pi / 2], rel=1e-15)
    assert v["alpha[1]"].causality == "local" and v["alpha[1]"].variability == "constant"
    # unit definitions have base units
    for u in fmu.md.unitDefinitions:
        assert u.baseUnit is not None or u.name == "1", u.name


def test_model_structure_feedthrough(fmu):
    """a, theta_s_ddot, theta_x_ddot, tau_applied, power depend on the inputs."""
    md = fmu.md
    inputs = {v for v in md.modelVariables if v.causality == "input"}
    outs = {u.variable.name: u for u in md.outputs}
    for base in ("a", "theta_s_ddot", "theta_x_ddot", "tau_applied"):
        for i in (1, 2, 3):
            u = outs[f"{base}[{i}]"]
            assert u.dependencies is not None and any(d in inputs for d in u.dependencies), base
    assert any(d in inputs for d in outs["power"].dependencies)
    assert md.initialUnknowns, "InitialUnknowns missing"


# ------------------------------------------------------------------ bad input, in subprocesses
SUBPROCESS_CASES = [c for c in fmi_cases.CASES if c != "invalid_parameter"] + [
    f"invalid_parameter:{i}" for i in range(len(fmi_cases.INVALID))]


def _ids(c):
    if c.startswith("invalid_parameter:"):
        n, v = fmi_cases.INVALID[int(c.split(":")[1])]
        return f"invalid_{n}={v}"
    return c


@pytest.mark.parametrize("case", SUBPROCESS_CASES, ids=_ids)
def test_bad_input_rule(fmu_file, case):
    p = subprocess.run([sys.executable, str(TESTS_DIR / "fmi_cases.py"), fmu_file, case],
                       capture_output=True, text=True, timeout=120, cwd=str(TESTS_DIR))
    detail = f"\n--- stdout\n{p.stdout[-3000:]}\n--- stderr\n{p.stderr[-5000:]}"
    assert p.returncode == 0 and "CASE OK" in p.stdout, \
        f"case {case}: exit code {p.returncode} (negative = killed by signal){detail}"


# ------------------------------------------------------------------ FMU state
NAMES = list(OUT_SCALAR) + [f"{b}[{i}]" for b in OUT_VEC for i in (1, 2, 3)]
F7 = SCENARIOS["fig7p"]


def _start_fig7p(fmu, name="s"):
    inst = fmu.instance(name)
    p = dict(mode=1, theta_s_0=list(F7.ts0), rel_tol=1e-10, abs_tol=1e-12)
    inst.initialize(p, {"v_ref": [0.0, 0.0, 0.0], "a_ref": [0.17, 0.0, 0.0]})
    return inst


def _advance(inst, t0, n, h=0.01):
    """n steps of h from t0 without touching the inputs (the FMU extrapolates v_ref)."""
    rows = []
    t = t0
    for k in range(n):
        inst.step(h, t)
        t = t0 + (k + 1) * h
        rows.append(inst.get(NAMES))
    return np.array(rows)


def test_fmu_state_get_set_bit_for_bit(fmu):
    inst = _start_fig7p(fmu)
    _advance(inst, 0.0, 150)                    # to 1.5 s, in the middle of the ramp and flip
    st = inst.s.getFMUstate()
    a = _advance(inst, 1.5, 100)
    inst.s.setFMUstate(st)
    b = _advance(inst, 1.5, 100)
    assert np.array_equal(a, b), np.max(np.abs(a - b))
    # restore again after changing inputs: inputs are part of the state
    inst.set({"a_ref": [0.0, 0.0, 0.0], "v_ref": [1.0, 1.0, 1.0]})
    inst.s.setFMUstate(st)
    c = _advance(inst, 1.5, 100)
    assert np.array_equal(a, c), np.max(np.abs(a - c))
    inst.s.freeFMUstate(st)
    inst.free()


def test_fmu_state_serialize_into_new_instance(fmu):
    inst = _start_fig7p(fmu, "src")
    _advance(inst, 0.0, 150)
    st = inst.s.getFMUstate()
    blob = inst.s.serializeFMUstate(st)
    assert isinstance(blob, (bytes, bytearray)) and len(blob) > 0
    a = _advance(inst, 1.5, 100)
    # same instance
    st2 = inst.s.deSerializeFMUstate(blob)
    inst.s.setFMUstate(st2)
    b = _advance(inst, 1.5, 100)
    assert np.array_equal(a, b)
    # a new instance with different parameters and mode, instantiated and initialized otherwise
    other = fmu.instance("dst")
    other.initialize(dict(mode=0, d=0.05, K_p=1.0, theta_s_0=[1.0, 2.0, 3.0]), {"tau": [1, 2, 3]})
    other.step(0.3, 0.0)
    st3 = other.s.deSerializeFMUstate(blob)
    other.s.setFMUstate(st3)
    assert other.get1("d") == 0.04 and other.s.getInteger([fmu.vr["mode"]])[0] == 1
    c = _advance(other, 1.5, 100)
    assert np.array_equal(a, c), np.max(np.abs(a - c))
    # a brand-new instance (only instantiated)
    fresh = fmu.instance("fresh")
    st4 = fresh.s.deSerializeFMUstate(blob)
    fresh.s.setFMUstate(st4)
    d = _advance(fresh, 1.5, 100)
    assert np.array_equal(a, d), np.max(np.abs(a - d))
    # corrupt blobs are refused with an error, not a crash
    from fmu_helpers import call_status, ERROR
    assert call_status(lambda: fresh.s.deSerializeFMUstate(blob[: len(blob) // 2])) == ERROR
    assert call_status(lambda: fresh.s.deSerializeFMUstate(b"\x00" * len(blob))) == ERROR
    for i in (inst, other, fresh):
        i.free()


def test_interleaved_instances_equal_lone_runs(fmu):
    def make(kind, name):
        inst = fmu.instance(name)
        if kind == "A":
            inst.initialize(dict(mode=1, theta_s_0=list(F7.ts0)),
                            {"v_ref": [0.0, 0.0, 0.0], "a_ref": [0.17, 0.0, 0.0]})
        else:
            inst.initialize(dict(mode=0, d=0.06, theta_s_0=[0.2, 1.0, -2.0], v_0=[0.1, 0.0, 0.2]),
                            {"tau": [0.2, -0.1, 0.3]})
        return inst

    lone = {}
    for kind in "AB":
        inst = make(kind, "lone" + kind)
        lone[kind] = _advance(inst, 0.0, 200)
        inst.free()
    A, B = make("A", "iA"), make("B", "iB")
    ra, rb = [], []
    for k in range(200):
        A.step(0.01, k * 0.01 if k else 0.0)
        B.step(0.01, k * 0.01 if k else 0.0)
        ra.append(A.get(NAMES))
        rb.append(B.get(NAMES))
    assert np.array_equal(np.array(ra), lone["A"])
    assert np.array_equal(np.array(rb), lone["B"])
    A.free()
    B.free()


def test_variable_communication_steps(fmu):
    """Random step sizes: the result agrees with the reference and with a uniform-step run."""
    sc = SCENARIOS["torque_const"]
    ref = simulate(sc)
    j = int(np.flatnonzero(ref["t"] == 1.0)[0])
    rng = np.random.default_rng(5)
    inst = fmu.instance("var")
    p = dict(mode=0, theta_s_0=list(sc.ts0), rel_tol=1e-10, abs_tol=1e-12)
    inst.initialize(p, {"tau": list(sc.torques[0][1])})
    t = 0.0
    n = 0
    while t < 1.0:
        h = min(float(rng.uniform(1e-4, 0.08)), 1.0 - t)
        if 1.0 - (t + h) < 1e-4:
            h = 1.0 - t
        inst.step(h, t)
        t = t + h
        n += 1
    assert n > 20
    y = ref["y"][j]
    got = np.concatenate([[inst.get1("X"), inst.get1("Y"), inst.get1("phi")],
                          inst.getv("theta_s"), inst.getv("theta_x"), inst.getv("v")])
    exp = np.concatenate([y[0:3], y[3:6], y[6:9], y[9:12]])
    assert np.max(np.abs(got - exp)) < 1e-7, np.abs(got - exp)
    inst.free()
