"""How the bad-call cases of fmi3_cases.py check a refusal: fmi3Error with an FMI 3.0 log line
naming the function and the value, and an instance that still has its twin's values and steps on
bit for bit like the twin (fmu-interface.md "Behaviour on bad input")."""
from __future__ import annotations

from ctypes import byref, c_double

import numpy as np
from fmpy.fmi3 import fmi3Boolean, fmi3Float64

from fmi3_helpers import Instance3, call_status, OK, ERROR
from fmi_cases import mentions

BAD_VR = 987654
PARAMS = dict(mode=0, theta_s_0=[0.3, -0.4, 1.2], X_dot_0=0.1, Y_dot_0=0.05, phi_dot_0=0.2)
INPUTS = {"tau": [0.1, -0.1, 0.05]}


def expect_error(inst: Instance3, fn_name: str, call, *values):
    inst.log.clear()
    st = call_status(call)
    assert st == ERROR, f"{fn_name}: expected fmi3Error (3), got {st}; log {inst.log}"
    errs = [m for s, c, m in inst.log if s == ERROR]
    assert errs, f"{fn_name}: no log line with status fmi3Error; log {inst.log}"
    ok = [m for m in errs if fn_name in m and all(mentions(m, v) for v in values)]
    assert ok, f"{fn_name}: no error log line naming the function and {values}: {errs}"
    fmi2 = [m for m in errs if "fmi2" in m]
    assert not fmi2, f"{fn_name}: an FMI 3.0 refusal explained with FMI 2.0 names: {fmi2}"


def pair(fmu, init=True, params=None, kind="cs"):
    """The instance under test and its twin, set up alike."""
    out = []
    for name in ("case", "twin"):
        i = fmu.instance(name, kind=kind)
        if init:
            i.initialize(dict(PARAMS, **(params or {})), INPUTS)
        out.append(i)
    return out


def values(inst):
    names = [v.name for v in inst.fmu.md.modelVariables
             if v.type == "Float64" and v.name != "time"]
    return inst.get3(names), inst.get3_int(["mode", "max_internal_steps"])


def same_as_twin(inst, twin, steps=5, h=0.01):
    """Same values now, and stepping on gives the twin's trajectory bit for bit."""
    a, b = values(inst), values(twin)
    assert np.array_equal(a[0], b[0]) and a[1] == b[1], \
        f"values differ from the twin: {np.flatnonzero(a[0] != b[0])} {a[1]} {b[1]}"
    for _ in range(steps):
        t = inst.t
        assert call_status(lambda: inst.s.doStep(t, h)) == OK, inst.log[-3:]
        twin.step(h, twin.t)
        inst.t = t + h
    a, b = values(inst), values(twin)
    assert np.array_equal(a[0], b[0]), "trajectory differs from the twin after the refusal"


def arr_f64(n, fill=0.0):
    return (c_double * n)(*([fill] * n))


def do_step(inst, t, h):
    flags = [fmi3Boolean() for _ in range(3)]
    last = fmi3Float64()
    s = inst.s
    return lambda: s.fmi3DoStep(s.component, t, h, fmi3Boolean(True),
                                *[byref(f) for f in flags], byref(last))
