"""fmpy Model Exchange wrapper for the C3P tests (name-based access, capturing logger), the
random / singular / mode-1 test points and the deviation record shared by the ME tests
(test_model_exchange*.py).  Values come from the FMU or from reference/; nothing here computes
model equations."""
from __future__ import annotations

import math
from ctypes import c_double

import numpy as np
from fmpy.fmi2 import FMU2Model

import fmu_helpers as FH
from fmu_helpers import Fmu
from reference.params import DEFAULT, random_params
from reference.scenarios import SCENARIOS


MAX_DEV: dict = {}   # label -> largest deviation seen by test_model_exchange*.py (conftest prints it)


def record(label, dev):
    """Keeps the largest deviation per label for the terminal summary."""
    MAX_DEV[label] = max(MAX_DEV.get(label, 0.0), float(dev))


def state_names(fmu: Fmu):
    """Continuous states in the order of ModelStructure/Derivatives."""
    return [u.variable.derivative.name for u in fmu.md.derivatives]


def derivative_names(fmu: Fmu):
    return [u.variable.name for u in fmu.md.derivatives]


class ContinuousStates(FH.Lifecycle):
    """The continuous states of a Model Exchange instance `self.s` (fmpy FMU2Model or FMU3Model,
    `self.nx` states); `DERIVATIVES` names the version's derivative function."""
    DERIVATIVES = "getDerivatives"

    def set_x(self, x):
        arr = (c_double * self.nx)(*[float(v) for v in x])
        self.s.setContinuousStates(arr, self.nx)

    def get_x(self):
        arr = (c_double * self.nx)()
        self.s.getContinuousStates(arr, self.nx)
        return np.array(arr[:])

    def get_dx(self):
        arr = (c_double * self.nx)()
        getattr(self.s, self.DERIVATIVES)(arr, self.nx)
        return np.array(arr[:])

    def set_time(self, t):
        self.s.setTime(t)
        self.t = t

    def enter_continuous_time_mode(self, update_discrete_states):
        """Out of the Event Mode after initialization (C3P has no events: the first update says
        no more are needed) into Continuous-Time Mode; `update_discrete_states` is the version's
        fmi2NewDiscreteStates / fmi3UpdateDiscreteStates."""
        for _ in range(10):
            need, terminate, *_ = update_discrete_states()
            assert not terminate
            if not need:
                break
        self.s.enterContinuousTimeMode()


class MeInstance(FH.Values, ContinuousStates):
    """One ME instance of the FMU (FMU2Model) with a log list like fmu_helpers.Instance."""

    def __init__(self, fmu: Fmu, name: str = "c3p_me", logging: bool = True):
        self.fmu = fmu
        cb = FH.logging_callbacks(self)
        md = fmu.md
        assert md.modelExchange is not None, "the FMU declares no <ModelExchange>"
        self.s = FMU2Model(guid=md.guid, unzipDirectory=fmu.dir,
                           modelIdentifier=md.modelExchange.modelIdentifier, instanceName=name)
        self.s.instantiate(loggingOn=logging, callbacks=cb)
        self.nx = md.numberOfContinuousStates
        self.t = 0.0

    # ------------------------------------------------------------------ life cycle
    def initialize(self, params: dict | None = None, inputs: dict | None = None, start=0.0):
        """As in Co-Simulation, then out of Event Mode (no events) into Continuous-Time Mode."""
        FH.Values.initialize(self, params, inputs, start)
        self.enter_continuous_time_mode(self.s.newDiscreteStates)
        self.t = start

    def nominals(self):
        arr = (c_double * self.nx)()
        self.s.getNominalsOfContinuousStates(arr, self.nx)
        return np.array(arr[:])

    def dd(self, unknowns, knowns, seed):
        return np.array(self.s.getDirectionalDerivative(self.vr(unknowns), self.vr(knowns),
                                                        [float(v) for v in seed]))



def me_params(P=DEFAULT, mode=0, K_p=4.0, K_i=4.0, lambda2=1e-2, extra=None):
    p = dict(mode=mode, K_p=K_p, K_i=K_i, lambda2=lambda2)
    p.update(P.as_dict())
    if extra:
        p.update(extra)
    return p


def inputs_dict(u):
    u = list(map(float, u))
    return {"tau": u[0:3], "v_ref": u[3:6], "a_ref": u[6:9]}


# ---------------------------------------------------------------------- test points
SINGULAR = {
    "zero": (0.0, 0.0, 0.0),                               # all parallel (spec §2.2)
    "equal_mod_180": (0.7, 0.7 + math.pi, 0.7 - math.pi),   # parallel, mod 180 deg
    "radial": tuple(math.radians(a) for a in (-60.0, 60.0, 180.0)),   # concurrent
    "m90_m90_p90": tuple(math.radians(a) for a in (-90.0, -90.0, 90.0)),
    "trailing_m45": tuple(math.radians(a) for a in (-45.0, -45.0, -45.0)),
}


def random_point(k: int, ts=None, params=True):
    """A random state x (15), inputs u (9), parameter set and controller gains (seeded by k)."""
    rng = np.random.default_rng(7000 + k)
    P = random_params(rng) if (params and k % 3) else DEFAULT
    x = np.concatenate([rng.uniform(-2, 2, 3), rng.uniform(-math.pi, math.pi, 3),
                        rng.uniform(-5, 5, 3), rng.normal(0, 0.4, 3), rng.normal(0, 0.3, 3)])
    if ts is not None:
        x[3:6] = ts
    u = rng.normal(0, 0.6, 9)
    ctrl = dict(K_p=float(rng.uniform(0, 10)), K_i=float(rng.uniform(0, 10)),
                lambda2=float(10 ** rng.uniform(-3, 0)))
    return dict(P=P, x=x, u=u, **ctrl)


F9 = SCENARIOS["fig9p"]
F9_U = np.array([0, 0, 0, 0.5, 0.5, 0.0, 0, 0, 0], float)


def fig9p_start():
    """At rest at the fig9p start (c3p-model.md §7), v_ref = (0.5, 0.5, 0)."""
    x = np.zeros(15)
    x[3:6] = F9.ts0
    return dict(P=DEFAULT, x=x, u=F9_U.copy(), K_p=4.0, K_i=4.0, lambda2=1e-2)


def trailing():
    """Moving along (1, 1)/sqrt 2 with every caster trailing (theta_s = -45 deg, singular), a
    small lateral error and a wound-up integrator: the fig9p end state."""
    x = np.zeros(15)
    x[0:3] = (3.0, 3.1, 0.0)
    x[3:6] = np.radians([-45.0, -45.02, -44.97])
    x[6:9] = (70.0, 71.0, 69.0)
    x[9:12] = (0.5002, 0.4996, 1e-4)
    x[12:15] = (0.02, 0.03, -0.001)
    return dict(P=DEFAULT, x=x, u=F9_U.copy(), K_p=4.0, K_i=4.0, lambda2=1e-2)


MODE1_POINTS = {"fig9p_start": fig9p_start, "trailing": trailing}


def rel_dev(actual, expected, scale):
    """Max |actual - expected| / scale (elementwise scale)."""
    return float(np.max(np.abs(np.asarray(actual) - np.asarray(expected))
                        / np.maximum(scale, 1e-300)))


def rk4(inst, t0, n=20, h=0.01, snapshot=None):
    """A fixed-step RK4 run through an ME instance's interface (states, derivatives, time; a
    ContinuousStates of either FMI version); one row `snapshot(inst)` after every step."""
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
        rows.append(snapshot(inst) if snapshot else inst.get_x())
    return np.array(rows)
