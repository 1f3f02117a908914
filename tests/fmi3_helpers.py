"""fmpy FMI 3.0 wrapper for the C3P3.fmu tests: the FMI 2.0 -> FMI 3.0 name mapping of
fmu-interface.md ("FMI 3.0 (C3P3.fmu)"), name-based access with arrays, a capturing logger, and an
instance with the same interface as fmu_helpers.Instance (so fmu_helpers.run_scenario drives
C3P3.fmu exactly as it drives C3P.fmu).  Values come from the FMU; nothing here computes model
equations.  The mapping is written from the spec, not read from the FMU, so the tests check the
FMU's names against the spec.
"""
from __future__ import annotations

import re
import shutil
from ctypes import c_double, c_int32, c_uint

import numpy as np
from fmpy.fmi3 import FMU3Model, FMU3Slave

from fmu_helpers import Fmu, call_status, outputs_of, OK, ERROR
from me_helpers import ContinuousStates
from reference.params import Params

# FMI 2.0 platform vector (x, y, phi components) -> FMI 3.0 scalars
PLATFORM = {
    "v": ("X_dot", "Y_dot", "phi_dot"),
    # v_body[3] is the yaw rate, the same in both frames: FMI 3.0 has it once, as phi_dot
    "v_body": ("v_body_x", "v_body_y", "phi_dot"),
    "a": ("X_ddot", "Y_ddot", "phi_ddot"),
    "v_ref": ("X_dot_ref", "Y_dot_ref", "phi_dot_ref"),
    "a_ref": ("X_ddot_ref", "Y_ddot_ref", "phi_ddot_ref"),
    "v_0": ("X_dot_0", "Y_dot_0", "phi_dot_0"),
    "e_int": ("e_int_X", "e_int_Y", "e_int_phi"),
    "der(e_int": ("der(e_int_X)", "der(e_int_Y)", "der(e_int_phi)"),
    "v_ref_eff": ("X_dot_ref_eff", "Y_dot_ref_eff", "phi_dot_ref_eff"),
    "e_int_max": ("e_int_max_X", "e_int_max_Y", "e_int_max_phi"),
}
# per-caster groups: Float64 arrays of dimension 3 with the FMI 2.0 names
CASTER = ("tau", "theta_s", "theta_s_dot", "theta_s_ddot", "theta_x", "theta_x_dot",
          "theta_x_ddot", "tau_applied", "theta_s_0", "theta_x_0", "alpha", "normal_load")
INTEGER = ("mode", "max_internal_steps")

_ELEM = re.compile(r"^(der\(e_int|[A-Za-z_0-9]+)\[(\d+)\]\)?$")

# the continuous states and their derivatives in FMI 3.0 (fmu-interface.md), whole variables
STATES3 = ["X", "Y", "phi", "theta_s", "theta_x", "X_dot", "Y_dot", "phi_dot",
           "e_int_X", "e_int_Y", "e_int_phi"]
DERIVATIVES3 = ["X_dot", "Y_dot", "phi_dot", "theta_s_dot", "theta_x_dot", "X_ddot", "Y_ddot",
                "phi_ddot", "der(e_int_X)", "der(e_int_Y)", "der(e_int_phi)"]
INPUTS3 = ["tau", "X_dot_ref", "Y_dot_ref", "phi_dot_ref", "X_ddot_ref", "Y_ddot_ref",
           "phi_ddot_ref"]


def to3(name2: str) -> tuple[str, int | None]:
    """FMI 2.0 scalar name -> (FMI 3.0 variable name, 0-based element index or None)."""
    m = _ELEM.match(name2)
    if not m:
        return name2, None
    base, i = m.group(1), int(m.group(2)) - 1
    if base in PLATFORM:
        return PLATFORM[base][i], None
    if base in CASTER:
        return base, i
    raise KeyError(f"no FMI 3.0 name for {name2!r}")


class Fmu3(Fmu):
    """An unzipped C3P3.fmu with its model description."""

    def __init__(self, path: str):
        super().__init__(path)
        self.size = {n: int(np.prod([d.start for d in v.dimensions])) if v.dimensions else 1
                     for n, v in self.vars.items()}
        self.by_vr = {v.valueReference: v for v in self.md.modelVariables}

    def instance(self, name: str = "c3p3", logging: bool = True, kind: str = "cs",
                 **kw) -> "Instance3":
        return Instance3(self, name, logging, kind, **kw)

    def cleanup(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    # ------------------------------------------------------------------ layout
    def layout(self, names):
        """(vrs, offsets, total): the flattened position of each whole variable in one call."""
        vrs, off, n = [], {}, 0
        for name in names:
            vrs.append(self.vr[name])
            off[name] = n
            n += self.size[name]
        return vrs, off, n

    def flat_names(self, names):
        """The FMI 2.0 scalar names of the elements of whole FMI 3.0 variables, in order
        (e.g. theta_s -> theta_s[1..3]); for the reference / FMI 2.0 comparisons."""
        rev = {}
        for base, comps in PLATFORM.items():
            for i, c in enumerate(comps):
                if base != "v_body" or i < 2:
                    rev[c] = (f"{base}[{i + 1}])" if base == "der(e_int" else f"{base}[{i + 1}]")
        out = []
        for n in names:
            if n in CASTER:
                out += [f"{n}[{i + 1}]" for i in range(self.size[n])]
            else:
                out.append(rev.get(n, n))
        return out


def from2(values: dict) -> dict:
    """FMI 2.0-style values (as fmu_helpers.Instance.set takes them: vectors under their base
    name, scalars 'name[i]', Params) -> FMI 3.0 names; caster arrays given element-wise are
    returned as {name: {index: value}} to be merged with the current/start values."""
    out: dict = {}
    for k, v in values.items():
        if isinstance(v, Params):
            out.update(from2(v.as_dict()))
        elif isinstance(v, (list, tuple, np.ndarray)):
            if k in PLATFORM:
                for c, x in zip(PLATFORM[k], v):
                    out[c] = float(x)
            else:
                out[k] = [float(x) for x in v]
        else:
            n3, i = to3(k)
            if i is None:
                out[n3] = v
            else:
                out.setdefault(n3, {})[i] = float(v)
    return out


class Instance3(ContinuousStates):
    """One instance of C3P3.fmu, Co-Simulation (FMU3Slave) or Model Exchange (FMU3Model), with a
    log list [(status, category, message)] and the interface of fmu_helpers.Instance."""

    def __init__(self, fmu: Fmu3, name="c3p3", logging=True, kind="cs", event_mode_used=False):
        self.fmu = fmu
        self.kind = kind
        self.log: list[tuple[int, str, str]] = []

        def log_message(env, status, category, message):
            self.log.append((status, (category or b"").decode(errors="replace"),
                             (message or b"").decode(errors="replace")))

        self._log_message = log_message
        md = fmu.md
        if kind == "cs":
            self.s = FMU3Slave(guid=md.instantiationToken, unzipDirectory=fmu.dir,
                               modelIdentifier=md.coSimulation.modelIdentifier,
                               instanceName=name)
            self.s.instantiate(loggingOn=logging, eventModeUsed=event_mode_used,
                               logMessage=log_message)
        else:
            self.s = FMU3Model(guid=md.instantiationToken, unzipDirectory=fmu.dir,
                               modelIdentifier=md.modelExchange.modelIdentifier,
                               instanceName=name)
            self.s.instantiate(loggingOn=logging, logMessage=log_message)
        self.nx = md.numberOfContinuousStates
        self.t = 0.0
        self._start: dict = {}

    # ------------------------------------------------------------------ values (FMI 3.0 names)
    def get3(self, names) -> np.ndarray:
        """Flattened Float64 values of whole variables (arrays and scalars), in one call."""
        vrs, _, n = self.fmu.layout(names)
        return np.array(self.s.getFloat64(vrs, n))

    def get3_int(self, names) -> list[int]:
        vrs, _, n = self.fmu.layout(names)
        return list(self.s.getInt32(vrs, n))

    def set3(self, values: dict):
        """{FMI 3.0 name: scalar or sequence (whole array)}; Float64 in one call, Int32 in one."""
        f_vr, f_val, i_vr, i_val = [], [], [], []
        for k, v in values.items():
            seq = list(v) if isinstance(v, (list, tuple, np.ndarray)) else [v]
            assert len(seq) == self.fmu.size[k], (k, seq)
            if self.fmu.vars[k].type == "Int32":
                i_vr.append(self.fmu.vr[k])
                i_val += [int(x) for x in seq]
            else:
                f_vr.append(self.fmu.vr[k])
                f_val += [float(x) for x in seq]
        if f_vr:
            self.s.setFloat64(f_vr, f_val)
        if i_vr:
            self.s.setInt32(i_vr, i_val)

    # ------------------------------------------------------------------ FMI 2.0-style values
    def set(self, values: dict):
        """Values in FMI 2.0 style (see from2) or FMI 3.0 names.  Caster arrays given per
        element are completed from the values this wrapper set before (else the start values)."""
        v3 = {}
        for k, v in from2({k: v for k, v in values.items() if k not in self.fmu.vars}).items():
            if isinstance(v, dict):
                cur = list(self._start.get(k) or
                           [float(x) for x in str(self.fmu.vars[k].start).split()])
                for i, x in v.items():
                    cur[i] = x
                v = cur
            v3[k] = v
        v3.update({k: v for k, v in values.items() if k in self.fmu.vars})
        for k, v in v3.items():
            if isinstance(v, (list, tuple, np.ndarray)):
                self._start[k] = list(v)
        self.set3(v3)

    def get(self, names2) -> np.ndarray:
        """Values of FMI 2.0 scalar names (read as their FMI 3.0 variables in one call)."""
        pairs = [to3(n) for n in names2]
        whole = list(dict.fromkeys(p[0] for p in pairs))
        vals = self.get3(whole)
        _, off, _ = self.fmu.layout(whole)
        return np.array([vals[off[n3] + (i or 0)] for n3, i in pairs])

    def get1(self, name2) -> float:
        return float(self.get([name2])[0])

    def getv(self, name2) -> np.ndarray:
        return self.get([f"{name2}[{i}]" for i in (1, 2, 3)])

    def outputs(self) -> dict:
        """The outputs as fmu_helpers.Instance.outputs() gives them (FMI 2.0 keys, vectors as
        arrays), from one fmi3GetFloat64 call over arrays and scalars."""
        return outputs_of(self.get)

    # ------------------------------------------------------------------ life cycle
    def initialize(self, params: dict | None = None, inputs: dict | None = None,
                   start: float = 0.0):
        if params:
            self.set(params)
        self.s.enterInitializationMode(startTime=start)
        if inputs:
            self.set(inputs)
        self.s.exitInitializationMode()
        if self.kind == "me":
            self.enter_continuous_time_mode(self.s.updateDiscreteStates)
        self.t = start

    def step(self, h: float, t: float | None = None):
        t = self.t if t is None else t
        self.s.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        self.t = t + h

    def do_step_status(self, t, h):
        """fmi3DoStep's status and lastSuccessfulTime."""
        from ctypes import byref
        from fmpy.fmi3 import fmi3Boolean, fmi3Float64
        flags = [fmi3Boolean() for _ in range(3)]
        last = fmi3Float64()
        st = call_status(lambda: self.s.fmi3DoStep(self.s.component, t, h, fmi3Boolean(True),
                                                   *[byref(f) for f in flags], byref(last)))
        return st, last.value

    # ME: set_x, get_x, get_dx, set_time of me_helpers.ContinuousStates
    DERIVATIVES = "getContinuousStateDerivatives"

    # derivatives, by whole FMI 3.0 variables (nSeed / nSensitivity = element counts)
    def dd(self, unknowns, knowns, seed):
        _, _, n_u = self.fmu.layout(unknowns)
        return np.array(self.s.getDirectionalDerivative(
            [self.fmu.vr[n] for n in unknowns], [self.fmu.vr[n] for n in knowns],
            [float(v) for v in seed], n_u))

    def adjoint(self, unknowns, knowns, seed):
        _, _, n_k = self.fmu.layout(knowns)
        return np.array(self.s.getAdjointDerivative(
            [self.fmu.vr[n] for n in unknowns], [self.fmu.vr[n] for n in knowns],
            [float(v) for v in seed], n_k))



def raw_vrs(*vrs):
    return (c_uint * len(vrs))(*vrs)


def raw_f64(*vals, n=None):
    return (c_double * (len(vals) if n is None else n))(*vals)


def raw_i32(*vals, n=None):
    return (c_int32 * (len(vals) if n is None else n))(*vals)


__all__ = ["Fmu3", "Instance3", "to3", "from2", "PLATFORM", "CASTER", "STATES3", "DERIVATIVES3",
           "INPUTS3", "raw_vrs", "raw_f64", "raw_i32", "call_status", "OK", "ERROR"]


MAX_DEV: dict = {}   # label -> largest deviation seen by the FMI 3.0 tests (conftest prints it)


def record(label, dev):
    """The largest deviation per label, printed in the terminal summary (conftest.py)."""
    MAX_DEV[label] = max(MAX_DEV.get(label, 0.0), float(dev))


def raw_md(fmu_file):
    """The modelDescription.xml of an FMU, parsed."""
    import xml.etree.ElementTree as ET
    import zipfile
    with zipfile.ZipFile(fmu_file) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def fig9p_start():
    """The fig9p start in the reference's terms (state, inputs, gains)."""
    from reference.params import DEFAULT
    from reference.scenarios import SCENARIOS
    x = np.zeros(15)
    x[3:6] = SCENARIOS["fig9p"].ts0
    u = np.array([0, 0, 0, 0.5, 0.5, 0.0, 0, 0, 0], float)
    return dict(P=DEFAULT, x=x, u=u, K_p=4.0, K_i=4.0, lambda2=1e-2)


def outputs3(fmu3):
    """The FMI 3.0 names of the outputs, in description order."""
    return [v.name for v in fmu3.md.modelVariables if v.causality == "output"]


def unknowns3_me(fmu3):
    outs = [n for n in outputs3(fmu3) if n not in DERIVATIVES3]
    return DERIVATIVES3 + outs
