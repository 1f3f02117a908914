"""Bad FMI 3.0 calls on C3P3.fmu, one per process (a crash must not take pytest down).

Usage: python fmi3_cases.py <path/to/C3P3.fmu> <case>.  Exit code 0 and the line "CASE OK" mean
the case passed; an AssertionError (traceback on stderr) means it failed.  The rules are those of
fmu-interface.md "Behaviour on bad input" with fmi3Error for fmi2Error: a refused call returns
fmi3Error (not fmi3Fatal), logs an error line naming the function (and the value where there is
one), takes nothing, and loses nothing: afterwards the instance has the same values as a twin
that never saw the call, and steps on bit for bit like the twin.  A refused instantiation returns
NULL.
"""
from __future__ import annotations

import math
import sys
from ctypes import byref, c_bool, c_char_p, c_double, c_int32, c_size_t, c_void_p, POINTER

import numpy as np
from fmpy.fmi3 import FMU3Model, FMU3ScheduledExecution, FMU3Slave, fmi3Boolean, fmi3Float64

from fmi3_helpers import Fmu3, call_status, raw_f64, raw_i32, raw_vrs, OK, ERROR
from fmu_helpers import FATAL

from fmi3_refusals import (BAD_VR, PARAMS, INPUTS, expect_error, pair, values, same_as_twin,
                            arr_f64, do_step)


# ------------------------------------------------------------------ instantiation refused
def _log_into(lst):
    def f(env, status, category, message):
        lst.append((status, (message or b"").decode()))
    return f


def case_wrong_instantiation_token(fmu):
    for cls, kw in ((FMU3Slave, {}), (FMU3Model, {})):
        log = []
        s = cls(guid="{00000000-0000-0000-0000-000000000000}", unzipDirectory=fmu.dir,
                modelIdentifier="C3P", instanceName="x")
        try:
            s.instantiate(loggingOn=True, logMessage=_log_into(log), **kw)
        except Exception:
            assert s.component is None or not s.component
            assert any(st == ERROR and "instantiationToken" in m for st, m in log), log
            continue
        raise AssertionError(f"{cls.__name__}: a wrong instantiationToken was accepted")
    # the right token still works afterwards
    i = fmu.instance("ok")
    i.initialize(PARAMS, INPUTS)
    i.step(0.01, 0.0)


def case_event_mode_used_in_cs(fmu):
    log = []
    s = FMU3Slave(guid=fmu.md.instantiationToken, unzipDirectory=fmu.dir,
                  modelIdentifier="C3P", instanceName="ev")
    try:
        s.instantiate(loggingOn=True, eventModeUsed=True, logMessage=_log_into(log))
    except Exception:
        assert any(st == ERROR and "eventModeUsed" in m for st, m in log), log
        return
    raise AssertionError("fmi3InstantiateCoSimulation accepted eventModeUsed = true "
                         "(hasEventMode = false)")


def case_scheduled_execution_refused(fmu):
    log = []
    s = FMU3ScheduledExecution(guid=fmu.md.instantiationToken, unzipDirectory=fmu.dir,
                               modelIdentifier="C3P", instanceName="se")
    try:
        s.instantiate(loggingOn=True, logMessage=_log_into(log))
    except Exception:
        assert any(st == ERROR and "fmi3InstantiateScheduledExecution" in m for st, m in log), log
        return
    raise AssertionError("fmi3InstantiateScheduledExecution returned an instance")


def case_empty_instance_name(fmu):
    s = FMU3Slave(guid=fmu.md.instantiationToken, unzipDirectory=fmu.dir,
                  modelIdentifier="C3P", instanceName="")
    try:
        s.instantiate(loggingOn=True)
    except Exception:
        return
    raise AssertionError("an empty instanceName was accepted")


# ------------------------------------------------------------------ modes the FMU does not have
def case_configuration_mode(fmu):
    inst, twin = pair(fmu, init=False)
    s = inst.s
    expect_error(inst, "fmi3EnterConfigurationMode", lambda: s.fmi3EnterConfigurationMode(s.component))
    expect_error(inst, "fmi3ExitConfigurationMode", lambda: s.fmi3ExitConfigurationMode(s.component))
    for i in (inst, twin):
        i.initialize(PARAMS, INPUTS)
    expect_error(inst, "fmi3EnterConfigurationMode", lambda: s.fmi3EnterConfigurationMode(s.component))
    same_as_twin(inst, twin)


def case_event_and_step_mode_in_cs(fmu):
    inst, twin = pair(fmu)
    for i in (inst, twin):
        i.step(0.05, 0.0)
    s, c = inst.s, inst.s.component
    expect_error(inst, "fmi3EnterStepMode", lambda: s.fmi3EnterStepMode(c))
    expect_error(inst, "fmi3EnterEventMode", lambda: s.fmi3EnterEventMode(c))
    flags = [fmi3Boolean() for _ in range(5)]
    nxt = fmi3Float64()
    expect_error(inst, "fmi3UpdateDiscreteStates",
                 lambda: s.fmi3UpdateDiscreteStates(c, *[byref(f) for f in flags], byref(nxt)))
    expect_error(inst, "fmi3EvaluateDiscreteStates", lambda: s.fmi3EvaluateDiscreteStates(c))
    # ME functions on a CS instance
    x = arr_f64(15)
    expect_error(inst, "fmi3SetTime", lambda: s.fmi3SetTime(c, 0.5))
    expect_error(inst, "fmi3GetContinuousStates", lambda: s.fmi3GetContinuousStates(c, x, 15))
    expect_error(inst, "fmi3EnterContinuousTimeMode", lambda: s.fmi3EnterContinuousTimeMode(c))
    same_as_twin(inst, twin)


def case_clocks_intervals_dependencies(fmu):
    inst, twin = pair(fmu)
    s, c = inst.s, inst.s.component
    vr = raw_vrs(fmu.vr["X"])
    d = arr_f64(1)
    q = (c_int32 * 1)()
    expect_error(inst, "fmi3GetIntervalDecimal", lambda: s.fmi3GetIntervalDecimal(c, vr, 1, d, q))
    expect_error(inst, "fmi3SetIntervalDecimal", lambda: s.fmi3SetIntervalDecimal(c, vr, 1, d))
    expect_error(inst, "fmi3GetShiftDecimal", lambda: s.fmi3GetShiftDecimal(c, vr, 1, d))
    n = c_size_t()
    expect_error(inst, "fmi3GetNumberOfVariableDependencies",
                 lambda: s.fmi3GetNumberOfVariableDependencies(c, fmu.vr["X_ddot"], byref(n)))
    order = raw_i32(1)
    expect_error(inst, "fmi3GetOutputDerivatives",
                 lambda: s.fmi3GetOutputDerivatives(c, vr, 1, order, d, 1))
    same_as_twin(inst, twin)


# ------------------------------------------------------------------ types the FMU has none of
def case_types_it_has_none_of(fmu):
    inst, twin = pair(fmu)
    s, c = inst.s, inst.s.component
    x = fmu.vr["X"]
    vr = raw_vrs(x)
    from fmpy.fmi3 import (fmi3Float32, fmi3Int8, fmi3UInt8, fmi3Int16, fmi3UInt16, fmi3UInt32,
                           fmi3Int64, fmi3UInt64, fmi3Binary, fmi3Clock)
    simple = [("Float32", fmi3Float32), ("Int8", fmi3Int8), ("UInt8", fmi3UInt8),
              ("Int16", fmi3Int16), ("UInt16", fmi3UInt16), ("UInt32", fmi3UInt32),
              ("Int64", fmi3Int64), ("UInt64", fmi3UInt64), ("Boolean", c_bool)]
    for name, ty in simple:
        buf = (ty * 1)()
        for op in ("Get", "Set"):
            fn = f"fmi3{op}{name}"
            expect_error(inst, fn, lambda: getattr(s, fn)(c, vr, 1, buf, 1), x)
    strs = (c_char_p * 1)(b"x")
    expect_error(inst, "fmi3GetString", lambda: s.fmi3GetString(c, vr, 1, strs, 1), x)
    expect_error(inst, "fmi3SetString", lambda: s.fmi3SetString(c, vr, 1, strs, 1), x)
    sizes = (c_size_t * 1)(1)
    bins = (fmi3Binary * 1)()
    expect_error(inst, "fmi3GetBinary", lambda: s.fmi3GetBinary(c, vr, 1, sizes, bins, 1), x)
    expect_error(inst, "fmi3SetBinary", lambda: s.fmi3SetBinary(c, vr, 1, sizes, bins, 1), x)
    clk = (fmi3Clock * 1)()
    expect_error(inst, "fmi3GetClock", lambda: s.fmi3GetClock(c, vr, 1, clk), x)
    expect_error(inst, "fmi3SetClock", lambda: s.fmi3SetClock(c, vr, 1, clk), x)
    same_as_twin(inst, twin)


def case_wrong_variable_type(fmu):
    """Float64 access to the Int32 mode and Int32 access to a Float64: refused, not taken."""
    inst, twin = pair(fmu, init=False)
    s, c = inst.s, inst.s.component
    m, d = fmu.vr["mode"], fmu.vr["d"]
    expect_error(inst, "fmi3SetFloat64", lambda: s.fmi3SetFloat64(c, raw_vrs(m), 1, raw_f64(1.0), 1), m)
    expect_error(inst, "fmi3SetInt32", lambda: s.fmi3SetInt32(c, raw_vrs(d), 1, raw_i32(1), 1), d)
    for i in (inst, twin):
        i.initialize(PARAMS, INPUTS)
    expect_error(inst, "fmi3GetFloat64", lambda: s.fmi3GetFloat64(c, raw_vrs(m), 1, arr_f64(1), 1), m)
    expect_error(inst, "fmi3GetInt32", lambda: s.fmi3GetInt32(c, raw_vrs(d), 1, raw_i32(0), 1), d)
    same_as_twin(inst, twin)


# ------------------------------------------------------------------ values
def case_unknown_value_reference(fmu):
    inst, twin = pair(fmu)
    s, c = inst.s, inst.s.component
    assert BAD_VR not in fmu.vr.values()
    vr = raw_vrs(BAD_VR)
    expect_error(inst, "fmi3GetFloat64", lambda: s.fmi3GetFloat64(c, vr, 1, arr_f64(1), 1), BAD_VR)
    expect_error(inst, "fmi3SetFloat64", lambda: s.fmi3SetFloat64(c, vr, 1, arr_f64(1), 1), BAD_VR)
    expect_error(inst, "fmi3GetInt32", lambda: s.fmi3GetInt32(c, vr, 1, raw_i32(0), 1), BAD_VR)
    expect_error(inst, "fmi3SetInt32", lambda: s.fmi3SetInt32(c, vr, 1, raw_i32(0), 1), BAD_VR)
    # valid array + scalar next to an unknown one: refused, and the valid ones not taken
    vr3 = raw_vrs(fmu.vr["tau"], fmu.vr["X_dot_ref"], BAD_VR)
    expect_error(inst, "fmi3SetFloat64",
                 lambda: s.fmi3SetFloat64(c, vr3, 3, raw_f64(0.7, 0.8, 0.9, 0.5, 0.0), 5), BAD_VR)
    same_as_twin(inst, twin)


def case_nvalues_mismatch(fmu):
    """nValues must be the number of elements the references address (arrays count theirs)."""
    inst, twin = pair(fmu, init=False)
    s, c = inst.s, inst.s.component
    ts0 = raw_vrs(fmu.vr["theta_s_0"])
    for n in (1, 2, 4, 0):
        expect_error(inst, "fmi3SetFloat64",
                     lambda: s.fmi3SetFloat64(c, ts0, 1, raw_f64(9.0, 9.0, 9.0, 9.0), n), n)
    mixed = raw_vrs(fmu.vr["X_0"], fmu.vr["theta_x_0"], fmu.vr["d"])
    for n in (3, 4, 6):
        expect_error(inst, "fmi3SetFloat64",
                     lambda: s.fmi3SetFloat64(c, mixed, 3, raw_f64(*[0.5] * 6), n), n)
    mode = raw_vrs(fmu.vr["mode"], fmu.vr["max_internal_steps"])
    expect_error(inst, "fmi3SetInt32", lambda: s.fmi3SetInt32(c, mode, 2, raw_i32(1, 5, 7), 3), 3)
    for i in (inst, twin):
        i.initialize(PARAMS, INPUTS)
    tau = raw_vrs(fmu.vr["tau"])
    expect_error(inst, "fmi3SetFloat64", lambda: s.fmi3SetFloat64(c, tau, 1, raw_f64(5.0, 5.0), 2), 2)
    buf = arr_f64(8, 123.0)
    expect_error(inst, "fmi3GetFloat64",
                 lambda: s.fmi3GetFloat64(c, raw_vrs(fmu.vr["theta_s"], fmu.vr["X"]), 2, buf, 3), 3)
    # directional / adjoint derivatives: nSeed and nSensitivity count elements
    u = raw_vrs(fmu.vr["tau_applied"], fmu.vr["X_ddot"])
    k = raw_vrs(fmu.vr["tau"])
    seed, sens = arr_f64(3, 1.0), arr_f64(4)
    for ns, nz in ((1, 4), (3, 2), (3, 5), (4, 4)):
        expect_error(inst, "fmi3GetDirectionalDerivative",
                     lambda: s.fmi3GetDirectionalDerivative(c, u, 2, k, 1, seed, ns, sens, nz))
    seed4, sens3 = arr_f64(4, 1.0), arr_f64(3)
    for ns, nz in ((2, 3), (4, 1), (3, 4)):
        expect_error(inst, "fmi3GetAdjointDerivative",
                     lambda: s.fmi3GetAdjointDerivative(c, u, 2, k, 1, seed4, ns, sens3, nz))
    # the right counts work
    assert call_status(lambda: s.fmi3GetDirectionalDerivative(c, u, 2, k, 1, seed, 3, sens, 4)) == OK
    assert call_status(lambda: s.fmi3GetAdjointDerivative(c, u, 2, k, 1, seed4, 4, sens3, 3)) == OK
    same_as_twin(inst, twin)


def case_nonfinite_inputs(fmu):
    inst, twin = pair(fmu)
    s, c = inst.s, inst.s.component
    for x in (math.nan, math.inf, -math.inf):
        expect_error(inst, "fmi3SetFloat64",
                     lambda: s.fmi3SetFloat64(c, raw_vrs(fmu.vr["tau"]), 1, raw_f64(0.5, x, 0.5), 3), x)
        expect_error(inst, "fmi3SetFloat64",
                     lambda: s.fmi3SetFloat64(c, raw_vrs(fmu.vr["Y_dot_ref"]), 1, raw_f64(x), 1), x)
        # a non-finite value in a mixed call: nothing of the call taken
        vr = raw_vrs(fmu.vr["X_ddot_ref"], fmu.vr["tau"], fmu.vr["phi_dot_ref"])
        expect_error(inst, "fmi3SetFloat64",
                     lambda: s.fmi3SetFloat64(c, vr, 3, raw_f64(0.3, 0.2, 0.2, 0.2, x), 5), x)
    same_as_twin(inst, twin)


def case_nonfinite_parameters(fmu):
    inst, twin = pair(fmu, init=False)
    s, c = inst.s, inst.s.component
    for name in ("d", "theta_s_0", "X_dot_0", "lambda2"):
        n = fmu.size[name]
        for x in (math.nan, math.inf):
            vals = raw_f64(*([0.1] * (n - 1) + [x]))
            expect_error(inst, "fmi3SetFloat64",
                         lambda: s.fmi3SetFloat64(c, raw_vrs(fmu.vr[name]), 1, vals, n), x)
    for i in (inst, twin):
        i.initialize(PARAMS, INPUTS)
    same_as_twin(inst, twin)


def case_parameter_set_after_initialization(fmu):
    inst, twin = pair(fmu)
    s, c = inst.s, inst.s.component
    expect_error(inst, "fmi3SetFloat64",
                 lambda: s.fmi3SetFloat64(c, raw_vrs(fmu.vr["d"]), 1, raw_f64(0.05), 1))
    expect_error(inst, "fmi3SetFloat64",
                 lambda: s.fmi3SetFloat64(c, raw_vrs(fmu.vr["theta_s_0"]), 1, raw_f64(1, 2, 3), 3))
    expect_error(inst, "fmi3SetInt32",
                 lambda: s.fmi3SetInt32(c, raw_vrs(fmu.vr["mode"]), 1, raw_i32(1), 1))
    # an output, and the independent variable
    expect_error(inst, "fmi3SetFloat64",
                 lambda: s.fmi3SetFloat64(c, raw_vrs(fmu.vr["theta_s"]), 1, raw_f64(1, 2, 3), 3))
    expect_error(inst, "fmi3SetFloat64",
                 lambda: s.fmi3SetFloat64(c, raw_vrs(fmu.vr["time"]), 1, raw_f64(5.0), 1))
    assert inst.get3(["d"])[0] == 0.04
    same_as_twin(inst, twin)


def case_mode_refused(fmu):
    inst, twin = pair(fmu, init=False)
    s, c = inst.s, inst.s.component
    for m in (2, -1, 7):
        expect_error(inst, "fmi3SetInt32",
                     lambda: s.fmi3SetInt32(c, raw_vrs(fmu.vr["mode"]), 1, raw_i32(m), 1), m)
    for i in (inst, twin):
        i.initialize(PARAMS, INPUTS)
    assert inst.get3_int(["mode"]) == [0]
    same_as_twin(inst, twin)


def case_invalid_parameter_at_exit(fmu):
    inst = fmu.instance("case")
    inst.set({"d": -0.04, "mode": 0})
    inst.s.enterInitializationMode(startTime=0.0)
    s, c = inst.s, inst.s.component
    expect_error(inst, "fmi3ExitInitializationMode", lambda: s.fmi3ExitInitializationMode(c), "d")
    assert call_status(do_step(inst, 0.0, 0.1)) == ERROR
    assert call_status(lambda: s.fmi3Reset(c)) == OK
    twin = fmu.instance("twin")
    for i in (inst, twin):
        i.initialize(PARAMS, INPUTS)
    same_as_twin(inst, twin)


# ------------------------------------------------------------------ phases, steps
def case_wrong_phase(fmu):
    inst, twin = pair(fmu, init=False)
    s, c = inst.s, inst.s.component
    expect_error(inst, "fmi3DoStep", do_step(inst, 0.0, 0.1))
    expect_error(inst, "fmi3ExitInitializationMode", lambda: s.fmi3ExitInitializationMode(c))
    for i in (inst, twin):
        i.initialize(PARAMS, INPUTS)
    expect_error(inst, "fmi3EnterInitializationMode",
                 lambda: s.fmi3EnterInitializationMode(c, False, 0.0, 0.0, False, 0.0))
    same_as_twin(inst, twin)
    assert call_status(lambda: s.fmi3Terminate(c)) == OK
    expect_error(inst, "fmi3DoStep", do_step(inst, inst.t, 0.1))
    assert call_status(lambda: s.fmi3Reset(c)) == OK
    fresh = fmu.instance("fresh")
    for i in (inst, fresh):
        i.initialize(PARAMS, INPUTS)
    same_as_twin(inst, fresh)


def case_bad_steps(fmu):
    inst, twin = pair(fmu)
    for i in (inst, twin):
        i.step(0.1, 0.0)
    for h in (-0.1, 0.0, math.nan, math.inf):
        expect_error(inst, "fmi3DoStep", do_step(inst, 0.1, h), h)
    for t in (0.0, 0.2, 0.1 + 1e-6, math.nan):
        expect_error(inst, "fmi3DoStep", do_step(inst, t, 0.1), t)
    st, last = inst.do_step_status(0.0, 0.1)
    assert st == ERROR and last == 0.1, (st, last)
    same_as_twin(inst, twin)


def case_step_past_stop_time(fmu):
    """fmi3EnterInitializationMode(stopTimeDefined): a step past stopTime is refused, state kept."""
    inst, twin = pair(fmu, init=False)
    for i in (inst, twin):
        i.set(dict(PARAMS))
        i.s.enterInitializationMode(startTime=0.0, stopTime=0.5)
        i.set(INPUTS)
        i.s.exitInitializationMode()
        i.step(0.3, 0.0)
    expect_error(inst, "fmi3DoStep", do_step(inst, 0.3, 0.3), 0.5)
    st, last = inst.do_step_status(0.3, 0.2)          # onto stopTime exactly is fine
    assert st == OK and last == 0.5, (st, last)
    twin.step(0.2, 0.3)
    inst.t = 0.5
    a, b = values(inst), values(twin)
    assert np.array_equal(a[0], b[0])


def case_null_pointers(fmu):
    inst, twin = pair(fmu)
    s, c = inst.s, inst.s.component
    vr = raw_vrs(fmu.vr["X"])
    b = [fmi3Boolean() for _ in range(3)]
    last = fmi3Float64()
    for name, call in [
        ("fmi3GetFloat64", lambda: s.fmi3GetFloat64(c, None, 1, arr_f64(1), 1)),
        ("fmi3GetFloat64", lambda: s.fmi3GetFloat64(c, vr, 1, None, 1)),
        ("fmi3SetFloat64", lambda: s.fmi3SetFloat64(c, vr, 1, None, 1)),
        ("fmi3GetInt32", lambda: s.fmi3GetInt32(c, None, 1, None, 1)),
        ("fmi3DoStep", lambda: s.fmi3DoStep(c, 0.0, 0.1, True, None, byref(b[1]), byref(b[2]),
                                            byref(last))),
        ("fmi3DoStep", lambda: s.fmi3DoStep(c, 0.0, 0.1, True, byref(b[0]), byref(b[1]),
                                            byref(b[2]), None)),
        ("fmi3GetFMUState", lambda: s.fmi3GetFMUState(c, None)),
        ("fmi3SerializedFMUStateSize", lambda: s.fmi3SerializedFMUStateSize(c, None, None)),
        ("fmi3GetDirectionalDerivative",
         lambda: s.fmi3GetDirectionalDerivative(c, vr, 1, None, 1, arr_f64(1), 1, arr_f64(1), 1)),
    ]:
        expect_error(inst, name, call)
    # an empty call with NULL arrays is valid
    assert call_status(lambda: s.fmi3GetFloat64(c, None, 0, None, 0)) == OK
    # NULL instance: nobody to log to, no crash, not OK
    st = call_status(lambda: s.fmi3DoStep(None, 0.0, 0.1, True, byref(b[0]), byref(b[1]),
                                          byref(b[2]), byref(last)))
    assert st in (ERROR, FATAL), st
    s.fmi3FreeInstance(None)
    same_as_twin(inst, twin)


def case_freed_instance_and_state(fmu):
    """Handles given out and taken back are refused, not dereferenced."""
    gone = fmu.instance("gone")
    gone.initialize(PARAMS, INPUTS)
    ptr = gone.s.component
    gone.s.fmi3FreeInstance(ptr)        # the instance only: the library stays loaded
    inst, twin = pair(fmu)
    s = inst.s                          # call through a live instance's function table
    b = [fmi3Boolean() for _ in range(3)]
    last = fmi3Float64()
    st = call_status(lambda: s.fmi3DoStep(ptr, 0.0, 0.1, True, *[byref(x) for x in b], byref(last)))
    assert st in (ERROR, FATAL), st
    st = call_status(lambda: s.fmi3GetFloat64(ptr, raw_vrs(fmu.vr["X"]), 1, arr_f64(1), 1))
    assert st in (ERROR, FATAL), st
    s.fmi3FreeInstance(ptr)             # a second free is a no-op
    # a freed FMU state
    st_ = inst.s.getFMUState()
    raw = st_.value
    inst.s.freeFMUState(st_)
    expect_error(inst, "fmi3SetFMUState", lambda: s.fmi3SetFMUState(inst.s.component, c_void_p(raw)))
    size = c_size_t()
    expect_error(inst, "fmi3SerializedFMUStateSize",
                 lambda: s.fmi3SerializedFMUStateSize(inst.s.component, c_void_p(raw), byref(size)))
    same_as_twin(inst, twin)


def case_fmi2_handle_passed_to_fmi3(fmu):
    """The binary also exports the fmi2* functions: an FMI 2.0 instance of this library handed to
    fmi3 functions is refused (and an FMI 3.0 instance to fmi2 functions)."""
    import ctypes
    from fmpy.fmi2 import fmi2CallbackFunctions
    inst, twin = pair(fmu)
    lib = ctypes.CDLL(f"{fmu.dir}/binaries/x86_64-linux/C3P.so")
    lib.fmi2Instantiate.restype = c_void_p
    lib.fmi2Instantiate.argtypes = [c_char_p, ctypes.c_int, c_char_p, c_char_p,
                                    POINTER(fmi2CallbackFunctions), ctypes.c_int, ctypes.c_int]
    cb = fmi2CallbackFunctions()      # no logger: the FMU must cope
    from conftest import fmu_path
    from fmpy import read_model_description
    guid = read_model_description(str(fmu_path())).guid   # C3P.fmu's, the same model
    h2 = lib.fmi2Instantiate(b"two", 1, guid.encode(), b"", byref(cb), 0, 0)
    if h2:
        print("an FMI 2.0 instance of C3P3.fmu's binary, handed to fmi3DoStep")
        s = inst.s
        b = [fmi3Boolean() for _ in range(3)]
        last = fmi3Float64()
        st = call_status(lambda: s.fmi3DoStep(h2, 0.0, 0.1, True, *[byref(x) for x in b],
                                              byref(last)))
        assert st in (ERROR, FATAL), st
        lib.fmi2FreeInstance.argtypes = [c_void_p]
        lib.fmi2FreeInstance(h2)
    else:
        print("fmi2Instantiate refused the FMI 3.0 token (the FMI 2.0 guid differs); "
              "only the reverse direction is checked")
    lib.fmi2DoStep.argtypes = [c_void_p, c_double, c_double, ctypes.c_int]
    st = lib.fmi2DoStep(inst.s.component, 0.0, 0.1, 1)
    assert st in (ERROR, FATAL), st
    same_as_twin(inst, twin)


# ------------------------------------------------------------------ Model Exchange
def case_me_bad_calls(fmu):
    inst, twin = pair(fmu, kind="me", params=dict(mode=1))
    x0 = np.array([0.1, -0.2, 0.3, 0.4, -1.1, 2.0, 1.0, 2.0, 3.0, 0.1, 0.05, -0.2, 0.01, 0.02, 0.0])
    for i in (inst, twin):
        i.set_time(0.5)
        i.set_x(x0)
    s, c = inst.s, inst.s.component
    bad = x0.copy()
    bad[4] = math.nan
    expect_error(inst, "fmi3SetContinuousStates",
                 lambda: s.fmi3SetContinuousStates(c, raw_f64(*bad), 15))
    for n in (14, 16):
        expect_error(inst, "fmi3SetContinuousStates",
                     lambda: s.fmi3SetContinuousStates(c, raw_f64(*x0, n=16), n), n)
        expect_error(inst, "fmi3GetContinuousStateDerivatives",
                     lambda: s.fmi3GetContinuousStateDerivatives(c, arr_f64(16), n), n)
    expect_error(inst, "fmi3SetTime", lambda: s.fmi3SetTime(c, math.nan))
    expect_error(inst, "fmi3DoStep", do_step(inst, 0.5, 0.1))
    expect_error(inst, "fmi3EnterStepMode", lambda: s.fmi3EnterStepMode(c))
    # a known that is not a state or input, an unknown that is no variable
    k = raw_vrs(fmu.vr["d"])
    u = raw_vrs(fmu.vr["X_ddot"])
    expect_error(inst, "fmi3GetDirectionalDerivative",
                 lambda: s.fmi3GetDirectionalDerivative(c, u, 1, k, 1, arr_f64(1, 1.0), 1,
                                                        arr_f64(1), 1))
    expect_error(inst, "fmi3GetAdjointDerivative",
                 lambda: s.fmi3GetAdjointDerivative(c, raw_vrs(BAD_VR), 1, raw_vrs(fmu.vr["tau"]),
                                                    1, arr_f64(1, 1.0), 1, arr_f64(3), 3))
    for i in (inst, twin):
        assert np.array_equal(i.get_x(), x0)
    assert np.array_equal(inst.get_dx(), twin.get_dx())
    a, b = values(inst), values(twin)
    assert np.array_equal(a[0], b[0])


CASES = {k[5:]: v for k, v in dict(globals()).items() if k.startswith("case_")}

if __name__ == "__main__":
    path, case = sys.argv[1], sys.argv[2]
    fmu = Fmu3(path)
    try:
        CASES[case](fmu)
    finally:
        fmu.cleanup()
    print("CASE OK")
