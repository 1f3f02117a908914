"""Bad Model Exchange calls, one per process (a crash must not take pytest down).

Usage: python me_cases.py <path/to/C3P.fmu> <case>.  Exit code 0 and "CASE OK" mean the case
passed.  Each bad call must return fmi2Error (not fmi2Fatal), log an error line naming the
function, and lose nothing: the continuous states, the derivatives and the outputs are the same
afterwards, and the instance goes on working (fmu-interface.md "Model Exchange": same bad-input
rules as CS).  Which calls are allowed in which ME state: FMI 2.0 §3.2.3 (state machine of the
ME interface); only calls that no reading of that table allows are used here.
"""
from __future__ import annotations

import sys
from ctypes import byref, c_double, c_int, c_uint, c_void_p, POINTER

import numpy as np
from fmpy.fmi2 import fmi2EventInfo, fmi2Boolean

from fmi_cases import expect_error, mentions  # noqa: F401 (expect_error: the same check)
from fmu_helpers import Fmu, call_status, OK
from me_helpers import MeInstance, me_params, inputs_dict
from reference import jacobian as RJ

NX = 15
X0 = np.array([0.1, -0.2, 0.3, 0.4, -1.1, 2.0, 1.0, 2.0, 3.0, 0.1, 0.05, -0.2, 0.01, 0.02, 0.0])



def running(fmu, mode=1):
    """An ME instance in Continuous-Time Mode at state X0 with some inputs."""
    inst = MeInstance(fmu, "me_case")
    inst.initialize(me_params(mode=mode), inputs_dict([0.2, -0.1, 0.1, 0.3, 0.2, 0.1, 0.0, 0.1, 0.0]))
    inst.set_time(0.5)
    inst.set_x(X0)
    return inst


def snapshot(inst):
    return np.concatenate([inst.get_x(), inst.get_dx(), inst.get(RJ.UNKNOWNS)])


def unchanged(inst, snap):
    now = snapshot(inst)
    assert np.array_equal(now, snap), f"state changed: max diff {np.max(np.abs(now - snap))}"
    # and still usable: new states are taken
    x = X0 + 0.01
    inst.set_x(x)
    assert np.array_equal(inst.get_x(), x)
    assert np.all(np.isfinite(inst.get_dx()))
    inst.set_x(X0)


def arr(n, fill=0.0):
    return (c_double * n)(*([fill] * n))


# ------------------------------------------------------------------ cases
def case_wrong_state_instantiated(fmu):
    inst = MeInstance(fmu, "me_case")
    s, c = inst.s, inst.s.component
    expect_error(inst, "fmi2SetContinuousStates", lambda: s.fmi2SetContinuousStates(c, arr(NX, 0.1), NX))
    expect_error(inst, "fmi2GetDerivatives", lambda: s.fmi2GetDerivatives(c, arr(NX), NX))
    expect_error(inst, "fmi2EnterContinuousTimeMode", lambda: s.fmi2EnterContinuousTimeMode(c))
    expect_error(inst, "fmi2EnterEventMode", lambda: s.fmi2EnterEventMode(c))
    ev = fmi2EventInfo()
    expect_error(inst, "fmi2NewDiscreteStates", lambda: s.fmi2NewDiscreteStates(c, byref(ev)))
    b1, b2 = fmi2Boolean(), fmi2Boolean()
    expect_error(inst, "fmi2CompletedIntegratorStep",
                 lambda: s.fmi2CompletedIntegratorStep(c, 1, byref(b1), byref(b2)))
    # the refused calls did not move it: a normal initialization still works and starts at the
    # start values
    inst.initialize(me_params(mode=0, extra=dict(theta_s_0=[0.3, 0.2, 0.1])))
    x = inst.get_x()
    assert np.array_equal(x[3:6], [0.3, 0.2, 0.1]) and np.array_equal(x[9:], np.zeros(6)), x


def case_wrong_state_initialization(fmu):
    inst = MeInstance(fmu, "me_case")
    s, c = inst.s, inst.s.component
    s.setupExperiment(startTime=0.0)
    inst.set(me_params(mode=1, extra=dict(v_0=[0.1, 0.0, 0.0])))
    s.enterInitializationMode()
    expect_error(inst, "fmi2SetContinuousStates", lambda: s.fmi2SetContinuousStates(c, arr(NX, 0.1), NX))
    expect_error(inst, "fmi2EnterContinuousTimeMode", lambda: s.fmi2EnterContinuousTimeMode(c))
    b1, b2 = fmi2Boolean(), fmi2Boolean()
    expect_error(inst, "fmi2CompletedIntegratorStep",
                 lambda: s.fmi2CompletedIntegratorStep(c, 1, byref(b1), byref(b2)))
    s.exitInitializationMode()                        # -> Event Mode
    expect_error(inst, "fmi2CompletedIntegratorStep",
                 lambda: s.fmi2CompletedIntegratorStep(c, 1, byref(b1), byref(b2)))
    s.newDiscreteStates()
    s.enterContinuousTimeMode()
    x = inst.get_x()
    assert x[9] == 0.1 and np.array_equal(x[[0, 1, 2, 10, 11, 12, 13, 14]], np.zeros(8)), x
    # Continuous-Time Mode: no event iteration, no second entry
    snap = snapshot(inst)
    ev = fmi2EventInfo()
    expect_error(inst, "fmi2NewDiscreteStates", lambda: s.fmi2NewDiscreteStates(c, byref(ev)))
    expect_error(inst, "fmi2EnterContinuousTimeMode", lambda: s.fmi2EnterContinuousTimeMode(c))
    unchanged(inst, snap)
    # after fmi2Terminate: no more states or time
    assert call_status(lambda: s.fmi2Terminate(c)) == OK
    expect_error(inst, "fmi2SetContinuousStates", lambda: s.fmi2SetContinuousStates(c, arr(NX, 0.1), NX))
    expect_error(inst, "fmi2SetTime", lambda: s.fmi2SetTime(c, 1.0))


def case_me_functions_on_cs_instance(fmu):
    """fmi2SetTime, fmi2SetContinuousStates, fmi2GetDerivatives on a Co-Simulation instance."""
    a = fmu.instance("cs")
    ref = fmu.instance("cs_ref")
    for i in (a, ref):
        i.initialize(dict(mode=0, theta_s_0=[0.3, -0.4, 1.2], v_0=[0.1, 0.05, 0.2]),
                     {"tau": [0.1, -0.1, 0.05]})
        i.step(0.1, 0.0)
    lib = a.s.dll
    c = a.s.component
    for name, argtypes, args in [
        ("fmi2SetTime", [c_void_p, c_double], (c, 7.0)),
        ("fmi2SetContinuousStates", [c_void_p, POINTER(c_double), c_uint], (c, arr(NX, 0.5), NX)),
        ("fmi2GetDerivatives", [c_void_p, POINTER(c_double), c_uint], (c, arr(NX), NX)),
        ("fmi2GetContinuousStates", [c_void_p, POINTER(c_double), c_uint], (c, arr(NX), NX)),
        ("fmi2EnterContinuousTimeMode", [c_void_p], (c,)),
    ]:
        fn = getattr(lib, name)
        fn.argtypes = argtypes
        fn.restype = c_int
        expect_error(a, name, lambda: fn(*args))
    names = ["X", "Y", "phi", "v[1]", "v[2]", "v[3]", "theta_s[1]", "theta_x[2]", "e_int[1]"]
    assert np.array_equal(a.get(names), ref.get(names))
    a.step(0.1, 0.1)
    ref.step(0.1, 0.1)
    assert np.array_equal(a.get(names), ref.get(names))


def case_wrong_nx(fmu):
    inst = running(fmu)
    s, c = inst.s, inst.s.component
    snap = snapshot(inst)
    for nx in (14, 16, 0, 1):
        buf = arr(max(nx, 1) + 16, 9.0)
        expect_error(inst, "fmi2SetContinuousStates", lambda: s.fmi2SetContinuousStates(c, buf, nx), nx)
        expect_error(inst, "fmi2GetDerivatives", lambda: s.fmi2GetDerivatives(c, buf, nx), nx)
        expect_error(inst, "fmi2GetContinuousStates", lambda: s.fmi2GetContinuousStates(c, buf, nx), nx)
        expect_error(inst, "fmi2GetNominalsOfContinuousStates",
                     lambda: s.fmi2GetNominalsOfContinuousStates(c, buf, nx), nx)
    unchanged(inst, snap)
    # no event indicators: ni = 0 is the valid call, ni = 1 is not
    assert call_status(lambda: s.fmi2GetEventIndicators(c, None, 0)) == OK
    expect_error(inst, "fmi2GetEventIndicators", lambda: s.fmi2GetEventIndicators(c, arr(1), 1))
    unchanged(inst, snap)


def case_null_pointers(fmu):
    inst = running(fmu)
    s, c = inst.s, inst.s.component
    snap = snapshot(inst)
    for name, call in [
        ("fmi2SetContinuousStates", lambda: s.fmi2SetContinuousStates(c, None, NX)),
        ("fmi2GetDerivatives", lambda: s.fmi2GetDerivatives(c, None, NX)),
        ("fmi2GetContinuousStates", lambda: s.fmi2GetContinuousStates(c, None, NX)),
        ("fmi2GetNominalsOfContinuousStates", lambda: s.fmi2GetNominalsOfContinuousStates(c, None, NX)),
        ("fmi2CompletedIntegratorStep", lambda: s.fmi2CompletedIntegratorStep(c, 1, None, None)),
    ]:
        expect_error(inst, name, call)
    vu = (c_uint * 1)(fmu.vr["a[1]"])
    vk = (c_uint * 1)(fmu.vr["v[1]"])
    dk = (c_double * 1)(1.0)
    du = (c_double * 1)(0.0)
    for call in (lambda: s.fmi2GetDirectionalDerivative(c, None, 1, vk, 1, dk, du),
                 lambda: s.fmi2GetDirectionalDerivative(c, vu, 1, None, 1, dk, du),
                 lambda: s.fmi2GetDirectionalDerivative(c, vu, 1, vk, 1, None, du),
                 lambda: s.fmi2GetDirectionalDerivative(c, vu, 1, vk, 1, dk, None)):
        expect_error(inst, "fmi2GetDirectionalDerivative", call)
    unchanged(inst, snap)
    s.enterEventMode()
    expect_error(inst, "fmi2NewDiscreteStates", lambda: s.fmi2NewDiscreteStates(c, None))
    s.newDiscreteStates()
    s.enterContinuousTimeMode()
    unchanged(inst, snap)


def case_nonfinite_states(fmu):
    inst = running(fmu)
    s, c = inst.s, inst.s.component
    snap = snapshot(inst)
    for k in (0, 2, 4, 8, 10, 14):
        for bad in (float("nan"), float("inf"), float("-inf")):
            x = X0.copy()
            x[k] = bad
            buf = (c_double * NX)(*x)
            expect_error(inst, "fmi2SetContinuousStates", lambda: s.fmi2SetContinuousStates(c, buf, NX), bad)
            now = snapshot(inst)
            assert np.array_equal(now, snap), (k, bad)
    unchanged(inst, snap)
    # non-finite time
    for bad in (float("nan"), float("inf")):
        expect_error(inst, "fmi2SetTime", lambda: s.fmi2SetTime(c, bad), bad)
    unchanged(inst, snap)


def case_directional_derivative_invalid_refs(fmu):
    inst = running(fmu)
    s, c = inst.s, inst.s.component
    snap = snapshot(inst)
    bad = 987654
    assert bad not in fmu.vr.values()
    vr = fmu.vr

    def dd(unknowns, knowns):
        vu = (c_uint * len(unknowns))(*unknowns)
        vk = (c_uint * len(knowns))(*knowns)
        dk = (c_double * len(knowns))(*([1.0] * len(knowns)))
        du = (c_double * len(unknowns))(*([-7.0] * len(unknowns)))
        return lambda: s.fmi2GetDirectionalDerivative(c, vu, len(unknowns), vk, len(knowns), dk, du)

    expect_error(inst, "fmi2GetDirectionalDerivative", dd([bad], [vr["v[1]"]]), bad)
    expect_error(inst, "fmi2GetDirectionalDerivative", dd([vr["a[1]"]], [bad]), bad)
    expect_error(inst, "fmi2GetDirectionalDerivative", dd([vr["a[1]"], bad], [vr["X"]]), bad)
    # knowns that are neither states nor inputs: a parameter, an output, a derivative-only local
    for name in ("d", "K_p", "a[1]", "det_J_inx", "der(e_int[1])", "theta_s_dot[2]"):
        expect_error(inst, "fmi2GetDirectionalDerivative",
                     dd([vr["a[1]"]], [vr["tau[1]"], vr[name]]), vr[name])
    unchanged(inst, snap)
    # valid again afterwards
    got = inst.dd(["a[1]", "theta_s_dot[1]"], ["v[1]", "tau[2]"], [1.0, 0.5])
    assert np.all(np.isfinite(got))
    # CS: a state is not a known there, nor an invalid reference
    cs = fmu.instance("cs")
    cs.initialize(dict(mode=0, theta_s_0=[0.3, -0.4, 1.2]), {"tau": [0.1, -0.1, 0.05]})
    s2, c2 = cs.s, cs.s.component
    names = ["X", "Y", "phi", "v[1]", "a[1]", "theta_s[2]"]
    before = cs.get(names)
    for known in ("X", "theta_s[1]", "v[2]", "e_int[1]", "d"):
        vu = (c_uint * 1)(vr["a[1]"])
        vk = (c_uint * 1)(vr[known])
        dk = (c_double * 1)(1.0)
        du = (c_double * 1)(0.0)
        expect_error(cs, "fmi2GetDirectionalDerivative",
                     lambda: s2.fmi2GetDirectionalDerivative(c2, vu, 1, vk, 1, dk, du), vr[known])
    vu = (c_uint * 1)(bad)
    vk = (c_uint * 1)(vr["tau[1]"])
    dk = (c_double * 1)(1.0)
    du = (c_double * 1)(0.0)
    expect_error(cs, "fmi2GetDirectionalDerivative",
                 lambda: s2.fmi2GetDirectionalDerivative(c2, vu, 1, vk, 1, dk, du), bad)
    assert np.array_equal(cs.get(names), before)
    cs.step(0.05, 0.0)


CASES = {k[5:]: v for k, v in dict(globals()).items() if k.startswith("case_")}

if __name__ == "__main__":
    path, case = sys.argv[1], sys.argv[2]
    fmu = Fmu(path)
    try:
        CASES[case](fmu)
    finally:
        fmu.cleanup()
    print("CASE OK")
