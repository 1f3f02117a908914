"""Thin fmpy wrapper used by the FMU tests: name-based access, a capturing logger, and a
step-by-step scenario driver.  Values come from the FMU; nothing here computes model equations."""
from __future__ import annotations

import shutil
from ctypes import byref

import numpy as np
from fmpy import read_model_description, extract
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2LastSuccessfulTime,
)
from fmpy import calloc, free
from fmpy.logging import addLoggerProxy

from reference.params import Params, DEFAULT, PHYSICAL

OUT_VEC = ("v", "v_body", "a", "theta_s", "theta_s_dot", "theta_s_ddot", "theta_x",
           "theta_x_dot", "theta_x_ddot", "tau_applied")
OUT_SCALAR = ("X", "Y", "phi", "det_J_inx", "kinetic_energy", "power")
PHYS = PHYSICAL   # the description's physical parameters

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4


def expand(params: dict) -> dict:
    """{'theta_s_0': [a, b, c]} -> {'theta_s_0[1]': a, ...}; Params instances are unpacked."""
    out = {}
    for k, v in params.items():
        if isinstance(v, Params):
            out.update(v.as_dict())
        elif isinstance(v, (list, tuple, np.ndarray)):
            for i, x in enumerate(v):
                out[f"{k}[{i + 1}]"] = float(x)
        else:
            out[k] = v
    return out


class Fmu:
    """An unzipped C3P.fmu with its model description."""

    def __init__(self, path: str):
        self.path = path
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.vr = {n: v.valueReference for n, v in self.vars.items()}

    def instance(self, name: str = "c3p", logging: bool = True) -> "Instance":
        return Instance(self, name, logging)

    def cleanup(self):
        shutil.rmtree(self.dir, ignore_errors=True)


# fmpy's native logger proxy (which formats the variadic message) keeps ONE global target
# logger, so every instance uses the same C callback and we dispatch on componentEnvironment.
_LOG_TARGETS: dict = {}
_NEXT_KEY = [1]


def _dispatch(env, instance_name, status, category, message):
    target = _LOG_TARGETS.get(env or 0)
    entry = (status, (category or b"").decode(errors="replace"),
             (message or b"").decode(errors="replace"))
    if target is not None:
        target.append(entry)


_LOGGER_C = fmi2CallbackLoggerTYPE(_dispatch)


def logging_callbacks(inst):
    """fmi2CallbackFunctions whose logger appends (status, category, message) to `inst.log`
    (kept on `inst`, so that they outlive the instance's calls)."""
    inst.log = []
    inst._key = _NEXT_KEY[0]
    _NEXT_KEY[0] += 1
    _LOG_TARGETS[inst._key] = inst.log
    cb = fmi2CallbackFunctions()
    cb.logger = _LOGGER_C
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    cb.componentEnvironment = inst._key
    addLoggerProxy(byref(cb))
    inst._cb = cb
    return cb


def outputs_of(get) -> dict:
    """The outputs by FMI 2.0 name (vectors as arrays), read in one call of `get(names)`."""
    names = list(OUT_SCALAR) + [f"{n}[{i}]" for n in OUT_VEC for i in (1, 2, 3)]
    vals = get(names)
    out = {n: vals[k] for k, n in enumerate(OUT_SCALAR)}
    j = len(OUT_SCALAR)
    for n in OUT_VEC:
        out[n] = vals[j:j + 3]
        j += 3
    return out


class Lifecycle:
    """What every helper instance (`self.s`: an fmpy slave or model of either version) ends with."""

    def free(self):
        """fmiTerminate (refused in some states after a bad call: ignored), then fmiFreeInstance."""
        try:
            self.s.terminate()
        except FMICallException:
            pass
        self.s.freeInstance()


class Values(Lifecycle):
    """Values by FMI 2.0 name of an fmpy FMU2Slave or FMU2Model `self.s` (`self.fmu`: Fmu)."""

    def vr(self, names):
        return [self.fmu.vr[n] for n in names]

    def set(self, values: dict):
        values = expand(values)
        reals, ints = {}, {}
        for k, v in values.items():
            (ints if self.fmu.vars[k].type == "Integer" else reals)[k] = v
        if reals:
            self.s.setReal(self.vr(reals), [float(x) for x in reals.values()])
        if ints:
            self.s.setInteger(self.vr(ints), [int(x) for x in ints.values()])

    def get(self, names):
        return np.array(self.s.getReal(self.vr(names)))

    def getv(self, name):
        return self.get([f"{name}[{i}]" for i in (1, 2, 3)])

    def get1(self, name):
        return float(self.get([name])[0])

    def outputs(self) -> dict:
        return outputs_of(self.get)

    # ------------------------------------------------------------------ life cycle
    def initialize(self, params: dict | None = None, inputs: dict | None = None,
                   start: float = 0.0):
        """fmi2SetupExperiment, the parameters, initialization with the inputs."""
        self.s.setupExperiment(startTime=start)
        if params:
            self.set(params)
        self.s.enterInitializationMode()
        if inputs:
            self.set(inputs)
        self.s.exitInitializationMode()
        self.t = start


class Instance(Values):
    def __init__(self, fmu: Fmu, name: str = "c3p", logging: bool = True):
        self.fmu = fmu
        cb = logging_callbacks(self)   # self.log: (status, category, message)
        md = fmu.md
        self.s = FMU2Slave(
            guid=md.guid,
            unzipDirectory=fmu.dir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.s.instantiate(loggingOn=logging, callbacks=cb)
        self.t = 0.0


    def step(self, h: float, t: float | None = None):
        t = self.t if t is None else t
        self.s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        self.t = t + h

    def last_successful_time(self) -> float:
        return self.s.getRealStatus(fmi2LastSuccessfulTime)


def call_status(fn, *args, **kw) -> int:
    """Run an fmpy call, return its fmi2Status (fmpy raises for > Warning)."""
    try:
        r = fn(*args, **kw)
    except FMICallException as e:
        return e.status
    return r if isinstance(r, int) else OK


def scenario_params(sc, P: Params = DEFAULT, rel_tol=1e-10, abs_tol=1e-12, extra=None):
    p = dict(mode=sc.mode, K_p=sc.K_p, K_i=sc.K_i, lambda2=sc.lambda2,
             X_0=sc.pose0[0], Y_0=sc.pose0[1], phi_0=sc.pose0[2],
             theta_s_0=list(sc.ts0), theta_x_0=[0.0, 0.0, 0.0], v_0=list(sc.v0),
             rel_tol=rel_tol, abs_tol=abs_tol)
    p.update(P.as_dict())
    if extra:
        p.update(extra)
    return p


def run_scenario(fmu: Fmu, sc, P: Params = DEFAULT, set_every_step: bool = True,
                 rel_tol=1e-10, abs_tol=1e-12, extra=None, n_steps=None):
    """Drive the FMU through a §7 scenario on the grid t_k = k/200 (5 ms).

    Inputs of a segment are set at its start (mode 1: v_ref at the start, a_ref; the FMU
    extrapolates); with set_every_step the current v_ref(t_k) is re-set at every point.
    Outputs are read at each t_k after the inputs of t_k are set (right-continuous)."""
    inst = fmu.instance(f"run_{sc.id}")
    per = int(round(1.0 / sc.dt))
    n = sc.n_steps if n_steps is None else n_steps
    grid = [k / per for k in range(n + 1)]
    bps = sc.breakpoints()

    def seg(t):
        return max(i for i, b in enumerate(bps) if b <= t + 1e-12)

    def inputs(t, k_seg):
        if sc.mode == 1:
            v, a = sc.inputs_at(t, k_seg)
            return {"v_ref": v, "a_ref": a}
        return {"tau": sc.inputs_at(t, k_seg)}

    inst.initialize(scenario_params(sc, P, rel_tol, abs_tol, extra), inputs(0.0, 0))
    rows = []
    cur = 0
    for k, t in enumerate(grid):
        if k > 0:
            inst.step(t - grid[k - 1], grid[k - 1])
            ks = seg(t)
            if ks != cur or (set_every_step and sc.mode == 1):
                inst.set(inputs(t, ks))
                cur = ks
        rows.append(inst.outputs())
    inst.free()
    out = {key: np.array([r[key] for r in rows]) for key in rows[0]}
    out["t"] = np.array(grid)
    return out, inst.log
