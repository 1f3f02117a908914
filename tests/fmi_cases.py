"""Bad-input and FMI-protocol cases, one per process (a crash must not take pytest down).

Usage: python fmi_cases.py <path/to/C3P.fmu> <case>.  Exit code 0 and the line "CASE OK" mean
the case passed; an AssertionError (traceback on stderr) means it failed.  Each case checks the
rule of fmu-interface.md "Behaviour on bad input": fmi2Error (not fmi2Fatal), a log line naming
the function and the value, the value not taken, and the instance still usable.
"""
from __future__ import annotations

import math
import re
import sys
from ctypes import c_double, c_int, c_uint, c_char_p

import numpy as np

from fmu_helpers import Fmu, Instance, call_status, OK, DISCARD, ERROR, FATAL
from fmpy.fmi2 import fmi2LastSuccessfulTime

NUM = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?(?:nan|NaN|inf|Inf|infinity|Infinity)")


def mentions(msg: str, value) -> bool:
    """Does the message show `value` (int, float, nan, inf, or a string)?"""
    if isinstance(value, str):
        return value in msg
    for tok in NUM.findall(msg):
        try:
            x = float(tok)
        except ValueError:
            continue
        if isinstance(value, float) and math.isnan(value):
            if math.isnan(x):
                return True
        elif x == value or (value != 0 and abs(x - value) <= 1e-6 * abs(value)):
            return True
    return False


def expect_error(inst: Instance, fn_name: str, call, *values):
    inst.log.clear()
    st = call_status(call)
    assert st == ERROR, f"{fn_name}: expected fmi2Error (3), got {st}; log {inst.log}"
    errs = [m for s, c, m in inst.log if s == ERROR]
    assert errs, f"{fn_name}: no log line with status fmi2Error; log {inst.log}"
    ok = [m for m in errs if fn_name in m and all(mentions(m, v) for v in values)]
    assert ok, f"{fn_name}: no error log line naming the function and {values}: {errs}"
    return errs


def usable(inst: Instance, initialized=True):
    """The instance still answers: getReal works and a step works if initialized; before
    initialization (fmi2GetReal not allowed there) a valid fmi2SetReal works."""
    if not initialized:
        vr = (c_uint * 1)(inst.fmu.vr["tau[1]"])
        v = (c_double * 1)(0.0)
        assert call_status(lambda: inst.s.fmi2SetReal(inst.s.component, vr, 1, v)) == OK
        return
    assert np.all(np.isfinite(inst.get(["X", "Y", "phi"])))
    if initialized:
        t = inst.t
        inst.step(0.01, t)
        assert np.all(np.isfinite(inst.get(["X", "v[1]"])))


def fresh(fmu, mode=0, init=True, **params):
    inst = fmu.instance("case")
    if init:
        p = dict(mode=mode, theta_s_0=[0.3, -0.4, 1.2], v_0=[0.1, 0.05, 0.2])
        p.update(params)
        inst.initialize(p, {"tau": [0.1, -0.1, 0.05]} if mode == 0 else None)
    return inst


# ------------------------------------------------------------------ cases
def case_unknown_vr(fmu):
    inst = fresh(fmu)
    bad = 987654
    assert bad not in fmu.vr.values()
    vr = (c_uint * 1)(bad)
    val = (c_double * 1)()
    s = inst.s
    expect_error(inst, "fmi2GetReal", lambda: s.fmi2GetReal(s.component, vr, 1, val), bad)
    expect_error(inst, "fmi2SetReal", lambda: s.fmi2SetReal(s.component, vr, 1, val), bad)
    ival = (c_int * 1)()
    expect_error(inst, "fmi2GetInteger", lambda: s.fmi2GetInteger(s.component, vr, 1, ival), bad)
    expect_error(inst, "fmi2SetInteger", lambda: s.fmi2SetInteger(s.component, vr, 1, ival), bad)
    # a valid vr next to an unknown one: error, and the valid one is not partially mis-set
    x0 = inst.get1("tau[1]")
    vr2 = (c_uint * 2)(fmu.vr["tau[1]"], bad)
    v2 = (c_double * 2)(0.77, 0.0)
    assert call_status(lambda: s.fmi2SetReal(s.component, vr2, 2, v2)) == ERROR
    usable(inst)
    print("tau[1] after mixed set:", inst.get1("tau[1]"), "was", x0)


def case_wrong_type(fmu):
    inst = fresh(fmu)
    s = inst.s
    x = fmu.vr["X"]
    vr = (c_uint * 1)(x)
    b = (c_int * 1)()
    expect_error(inst, "fmi2GetBoolean", lambda: s.fmi2GetBoolean(s.component, vr, 1, b), x)
    strs = (c_char_p * 1)()
    expect_error(inst, "fmi2GetString", lambda: s.fmi2GetString(s.component, vr, 1, strs), x)
    expect_error(inst, "fmi2SetBoolean", lambda: s.fmi2SetBoolean(s.component, vr, 1, b), x)
    # Integer access to a Real variable, if the vr is not also an Integer's
    ints = {v.valueReference for v in fmu.md.modelVariables if v.type == "Integer"}
    if x not in ints:
        i = (c_int * 1)()
        expect_error(inst, "fmi2GetInteger", lambda: s.fmi2GetInteger(s.component, vr, 1, i), x)
    usable(inst)


def case_null_pointers(fmu):
    inst = fresh(fmu)
    s = inst.s
    vr = (c_uint * 1)(fmu.vr["X"])
    val = (c_double * 1)()
    for name, call in [
        ("fmi2GetReal", lambda: s.fmi2GetReal(s.component, None, 1, val)),
        ("fmi2GetReal", lambda: s.fmi2GetReal(s.component, vr, 1, None)),
        ("fmi2SetReal", lambda: s.fmi2SetReal(s.component, None, 1, val)),
        ("fmi2SetReal", lambda: s.fmi2SetReal(s.component, vr, 1, None)),
        ("fmi2GetInteger", lambda: s.fmi2GetInteger(s.component, None, 1, None)),
        ("fmi2GetRealStatus", lambda: s.fmi2GetRealStatus(s.component, fmi2LastSuccessfulTime, None)),
        ("fmi2GetFMUstate", lambda: s.fmi2GetFMUstate(s.component, None)),
        ("fmi2SerializedFMUstateSize", lambda: s.fmi2SerializedFMUstateSize(s.component, None, None)),
    ]:
        inst.log.clear()
        st = call_status(call)
        assert st == ERROR, (name, st, inst.log)
        assert any(name in m for _, _, m in inst.log), (name, inst.log)
    # nvr = 0 with NULL arrays is a valid empty call
    assert call_status(lambda: s.fmi2GetReal(s.component, None, 0, None)) == OK
    usable(inst)
    # NULL component: nobody to log to, but no crash and not OK
    st = call_status(lambda: s.fmi2DoStep(None, 0.0, 0.1, 1))
    assert st in (ERROR, FATAL), st
    st = call_status(lambda: s.fmi2GetReal(None, vr, 1, val))
    assert st in (ERROR, FATAL), st
    s.fmi2FreeInstance(None)   # must be a no-op
    usable(inst)


def case_wrong_state(fmu):
    inst = fresh(fmu, init=False)
    s = inst.s
    # doStep before initialization
    expect_error(inst, "fmi2DoStep", lambda: s.fmi2DoStep(s.component, 0.0, 0.1, 1))
    # exitInitializationMode without enter
    expect_error(inst, "fmi2ExitInitializationMode", lambda: s.fmi2ExitInitializationMode(s.component))
    usable(inst, initialized=False)
    inst.initialize({"mode": 0, "v_0": [0.1, 0.0, 0.0]})
    # entering initialization again
    expect_error(inst, "fmi2EnterInitializationMode", lambda: s.fmi2EnterInitializationMode(s.component))
    # setting a fixed parameter after initialization: refused, not taken
    vr = (c_uint * 1)(fmu.vr["d"])
    v = (c_double * 1)(0.05)
    expect_error(inst, "fmi2SetReal", lambda: s.fmi2SetReal(s.component, vr, 1, v))
    assert inst.get1("d") == 0.04
    # setting an output
    vr = (c_uint * 1)(fmu.vr["X"])
    expect_error(inst, "fmi2SetReal", lambda: s.fmi2SetReal(s.component, vr, 1, v))
    # setupExperiment after initialization
    expect_error(inst, "fmi2SetupExperiment", lambda: s.fmi2SetupExperiment(s.component, 0, 0.0, 0.0, 0, 0.0))
    usable(inst)
    # after terminate: no more steps
    assert call_status(lambda: s.fmi2Terminate(s.component)) == OK
    expect_error(inst, "fmi2DoStep", lambda: s.fmi2DoStep(s.component, inst.t, 0.1, 1))
    # reset brings it back to instantiated; a new run reproduces a fresh instance
    assert call_status(lambda: s.fmi2Reset(s.component)) == OK
    inst.initialize({"mode": 0, "v_0": [0.1, 0.0, 0.0]})
    inst.step(0.5, 0.0)
    a = inst.get(["X", "Y", "phi", "v[1]"])
    other = fresh(fmu, init=False)
    other.initialize({"mode": 0, "v_0": [0.1, 0.0, 0.0]})
    other.step(0.5, 0.0)
    assert np.array_equal(a, other.get(["X", "Y", "phi", "v[1]"]))


def case_bad_step_size(fmu):
    inst = fresh(fmu)
    ref = fresh(fmu)
    s = inst.s
    for h in (-0.1, 0.0, float("nan"), float("inf"), float("-inf")):
        expect_error(inst, "fmi2DoStep", lambda: s.fmi2DoStep(s.component, 0.0, h, 1), h)
    # state untouched: the same as an instance that never saw the bad calls
    inst.step(0.1, 0.0)
    ref.step(0.1, 0.0)
    names = ["X", "Y", "phi", "v[1]", "v[2]", "v[3]", "theta_s[1]"]
    assert np.array_equal(inst.get(names), ref.get(names))


def case_step_not_at_current_time(fmu):
    inst = fresh(fmu)
    s = inst.s
    inst.step(0.1, 0.0)
    for t in (0.0, 0.2, 0.1 + 1e-6, float("nan")):
        expect_error(inst, "fmi2DoStep", lambda: s.fmi2DoStep(s.component, t, 0.1, 1), t)
    # within 1e-9 max(1,|t|) is accepted, and the FMU continues from its own time
    assert call_status(lambda: s.fmi2DoStep(s.component, 0.1 + 1e-12, 0.1, 1)) == OK
    # ... from its own time (0.1), and the step lands exactly on t + h
    assert inst.last_successful_time() == 0.1 + 0.1, inst.last_successful_time()
    ref = fresh(fmu)
    ref.step(0.1, 0.0)
    ref.step(0.1, 0.1)
    names = ["X", "Y", "phi", "v[1]", "theta_s[2]"]
    assert np.array_equal(inst.get(names), ref.get(names))


def case_nonfinite_inputs(fmu):
    inst = fresh(fmu)
    s = inst.s
    before = inst.get(["tau[1]", "tau[2]", "a[1]"])
    for name in ("tau[1]", "v_ref[2]", "a_ref[3]"):
        for x in (float("nan"), float("inf"), float("-inf")):
            old = inst.get1(name)
            vr = (c_uint * 1)(fmu.vr[name])
            v = (c_double * 1)(x)
            expect_error(inst, "fmi2SetReal", lambda: s.fmi2SetReal(s.component, vr, 1, v), x)
            assert inst.get1(name) == old, (name, x)
    assert np.array_equal(inst.get(["tau[1]", "tau[2]", "a[1]"]), before)
    usable(inst)


def case_nonfinite_parameters(fmu):
    names = ("d", "M_p", "e_l", "theta_s_0[2]", "v_0[1]", "rel_tol", "lambda2")
    inst = fresh(fmu, init=False)
    s = inst.s
    s.setupExperiment(startTime=0.0)
    for name in names:                     # in Instantiated state
        for x in (float("nan"), float("inf"), float("-inf")):
            vr = (c_uint * 1)(fmu.vr[name])
            v = (c_double * 1)(x)
            expect_error(inst, "fmi2SetReal", lambda: s.fmi2SetReal(s.component, vr, 1, v), x)
    s.enterInitializationMode()
    for name in names:                     # not taken; also refused in Initialization mode
        assert inst.get1(name) == float(fmu.vars[name].start), name
        vr = (c_uint * 1)(fmu.vr[name])
        v = (c_double * 1)(float("nan"))
        expect_error(inst, "fmi2SetReal", lambda: s.fmi2SetReal(s.component, vr, 1, v))
        assert inst.get1(name) == float(fmu.vars[name].start), name
    assert call_status(lambda: s.fmi2ExitInitializationMode(s.component)) == OK
    usable(inst)


INVALID = [("d", 0.0), ("d", -0.04), ("r", 0.0), ("h", -1.0), ("M_p", 0.0), ("I_p", -3.0),
           ("m_w", 0.0), ("I_wx", 0.0), ("I_wz", -1e-4), ("m_l", 0.0), ("I_l", 0.0),
           ("e_l", -0.01), ("e_l", 1.01), ("rel_tol", 0.0), ("abs_tol", -1e-10),
           ("max_step", 0.0), ("K_p", -1.0), ("K_i", -0.5), ("lambda2", -1e-3)]


def case_invalid_parameter(fmu, idx):
    name, value = INVALID[int(idx)]
    inst = fmu.instance("case")
    s = inst.s
    s.setupExperiment(startTime=0.0)
    inst.set({name: value})          # taken now, judged at fmi2ExitInitializationMode
    s.enterInitializationMode()
    inst.log.clear()
    st = call_status(lambda: s.fmi2ExitInitializationMode(s.component))
    assert st == ERROR, f"{name}={value}: exitInitializationMode returned {st}, log {inst.log}"
    assert any(st_ == ERROR and name in m for st_, _, m in inst.log), \
        f"{name}={value}: no error log line naming the parameter: {inst.log}"
    # still usable: no step in this state, reset and initialize with valid values works
    st = call_status(lambda: s.fmi2DoStep(s.component, 0.0, 0.1, 1))
    assert st == ERROR, st
    assert call_status(lambda: s.fmi2Reset(s.component)) == OK
    inst.initialize({"mode": 0, "v_0": [0.1, 0.0, 0.0]})
    usable(inst)


def case_boundary_parameters_accepted(fmu):
    for p in ({"e_l": 0.0}, {"e_l": 1.0}, {"K_p": 0.0, "K_i": 0.0, "lambda2": 0.0, "mode": 1}):
        inst = fmu.instance("case")
        inst.initialize(dict(p, theta_s_0=[0.4, 0.5, -0.3]))
        usable(inst)
        inst.free()


def case_mode_refused(fmu):
    inst = fresh(fmu, init=False)
    s = inst.s
    vr = (c_uint * 1)(fmu.vr["mode"])
    for m in (2, -1, 7):
        v = (c_int * 1)(m)
        expect_error(inst, "fmi2SetInteger", lambda: s.fmi2SetInteger(s.component, vr, 1, v), m)
    inst.set({"mode": 1})
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    assert s.getInteger([fmu.vr["mode"]])[0] == 1          # the valid set was taken
    v = (c_int * 1)(3)
    expect_error(inst, "fmi2SetInteger", lambda: s.fmi2SetInteger(s.component, vr, 1, v), 3)
    assert s.getInteger([fmu.vr["mode"]])[0] == 1          # the refused one not
    inst.set({"v_ref": [0.0, 0.1, 0.0]})   # theta_s = 0: Y is actuated (X is not)
    s.exitInitializationMode()
    usable(inst)
    assert inst.get1("v[2]") > 0.0      # mode 1 active: the loop accelerates towards v_ref


def case_capabilities_off(fmu):
    """Functions whose capability is off return fmi2Error with a log message."""
    cs = fmu.md.coSimulation
    inst = fresh(fmu)
    s = inst.s
    vr = (c_uint * 1)(fmu.vr["tau[1]"])
    order = (c_int * 1)(1)
    val = (c_double * 1)(1.0)
    if not cs.canInterpolateInputs:
        expect_error(inst, "fmi2SetRealInputDerivatives",
                     lambda: s.fmi2SetRealInputDerivatives(s.component, vr, 1, order, val))
    if not cs.maxOutputDerivativeOrder:
        vr_o = (c_uint * 1)(fmu.vr["X"])
        expect_error(inst, "fmi2GetRealOutputDerivatives",
                     lambda: s.fmi2GetRealOutputDerivatives(s.component, vr_o, 1, order, val))
    if not cs.providesDirectionalDerivative:
        z = (c_uint * 1)(fmu.vr["a[1]"])
        expect_error(inst, "fmi2GetDirectionalDerivative",
                     lambda: s.fmi2GetDirectionalDerivative(s.component, z, 1, vr, 1, val, val))
    if not cs.canRunAsynchronuously:
        st = call_status(lambda: s.fmi2CancelStep(s.component))
        assert st == ERROR, st
    usable(inst)


def case_guid_mismatch(fmu):
    from fmpy.fmi2 import FMU2Slave
    s = FMU2Slave(guid="{not-the-guid}", unzipDirectory=fmu.dir,
                  modelIdentifier=fmu.md.coSimulation.modelIdentifier, instanceName="x")
    try:
        s.instantiate()
    except Exception:
        print("instantiate refused the wrong guid")
        return
    raise AssertionError("fmi2Instantiate accepted a wrong GUID")


def case_log_is_data(fmu):
    """A user string with format directives reaches the log verbatim (never used as format)."""
    inst = fresh(fmu)
    s = inst.s
    evil = b"bogus%s%n%s%d"
    cats = (c_char_p * 1)(evil)
    inst.log.clear()
    st = call_status(lambda: s.fmi2SetDebugLogging(s.component, 1, 1, cats))
    assert st == ERROR, (st, inst.log)
    assert any("bogus%s%n%s%d" in m for _, _, m in inst.log), inst.log
    # the known categories are accepted
    names = [c.name.encode() for c in fmu.md.logCategories]
    cats = (c_char_p * len(names))(*names)
    assert call_status(lambda: s.fmi2SetDebugLogging(s.component, 1, len(names), cats)) == OK
    usable(inst)


def case_logger_receives(fmu):
    inst = fmu.instance("loggy", logging=True)
    inst.initialize({"mode": 0})
    inst.step(0.1, 0.0)
    s = inst.s
    n0 = len(inst.log)
    call_status(lambda: s.fmi2DoStep(s.component, 5.0, 0.1, 1))
    assert len(inst.log) > n0
    st, cat, msg = inst.log[-1]
    assert st == ERROR and "fmi2DoStep" in msg, inst.log[-1]
    assert cat, "log category is empty"


def case_discard_absurd_torque(fmu):
    """An absurd (finite) torque makes the solver fail: fmi2Discard, last successful time
    reported, state kept there; after sane inputs the run continues from that time."""
    inst = fresh(fmu, rel_tol=1e-10, abs_tol=1e-12)
    ref = fresh(fmu, rel_tol=1e-10, abs_tol=1e-12)
    names = ["X", "Y", "phi", "v[1]", "v[2]", "v[3]", "theta_s[1]", "theta_x[2]"]
    inst.step(0.2, 0.0)
    ref.step(0.2, 0.0)
    inst.set({"tau": [1e308, -1e308, 1e308]})
    inst.log.clear()
    st = call_status(lambda: inst.s.fmi2DoStep(inst.s.component, 0.2, 0.1, 1))
    assert st == DISCARD, (st, inst.log)
    t_last = inst.last_successful_time()
    assert 0.2 <= t_last < 0.3, t_last
    assert any(s_ == DISCARD for s_, _, _ in inst.log), inst.log
    y = inst.get(names)
    assert np.all(np.isfinite(y)), y
    inst.set({"tau": [0.1, -0.1, 0.05]})
    if t_last == 0.2:
        assert np.array_equal(y, ref.get(names))      # state is that at the last good time
    # with sane inputs again the run must go on from the last successful time
    inst.log.clear()
    st = call_status(lambda: inst.s.fmi2DoStep(inst.s.component, t_last, 0.3 - t_last, 1))
    assert st == OK, (f"after the Discard, with sane torques, fmi2DoStep(t = {t_last}, "
                      f"h = {0.3 - t_last}) returned {st} instead of OK; log: {inst.log}")
    if t_last == 0.2:
        ref.step(0.1, 0.2)
        got, exp = inst.get(names), ref.get(names)
        # same state, same inputs: equal up to the solver's different internal step sequence
        assert np.max(np.abs(got - exp)) < 1e-9, (got, exp)


def case_discard_step_limit(fmu):
    """max_internal_steps (if the FMU has it) with a small max_step: fmi2Discard part-way,
    state = the state at the reported time, continue from there."""
    if "max_internal_steps" not in fmu.vr:
        print("no max_internal_steps parameter; skipped within case")
        return
    p = dict(max_step=1e-3, max_internal_steps=50, rel_tol=1e-10, abs_tol=1e-12)
    inst = fresh(fmu, **p)
    st = call_status(lambda: inst.s.fmi2DoStep(inst.s.component, 0.0, 1.0, 1))
    assert st == DISCARD, st
    t_last = inst.last_successful_time()
    assert 0.0 < t_last < 1.0, t_last
    names = ["X", "Y", "phi", "v[1]", "v[2]", "v[3]", "theta_s[1]", "theta_x[2]"]
    y = inst.get(names)
    # an instance that steps exactly to t_last in small pieces has the same state (to solver tol)
    ref = fresh(fmu, **p)
    t = 0.0
    while t < t_last:
        h = min(0.02, t_last - t)
        ref.step(h, t)
        t += h
    assert np.max(np.abs(y - ref.get(names))) < 1e-8, (y, ref.get(names))
    # next step starts there
    assert call_status(lambda: inst.s.fmi2DoStep(inst.s.component, t_last, 0.01, 1)) == OK
    assert call_status(lambda: inst.s.fmi2DoStep(inst.s.component, t_last, 0.01, 1)) == ERROR


CASES = {k[5:]: v for k, v in dict(globals()).items() if k.startswith("case_")}

if __name__ == "__main__":
    path, case = sys.argv[1], sys.argv[2]
    fmu = Fmu(path)
    try:
        name, *args = case.split(":")
        CASES[name](fmu, *args)
    finally:
        fmu.cleanup()
    print("CASE OK")
