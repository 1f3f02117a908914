"""A small, copyable fmpy driver for C3P.fmu (FMI 2.0 Co-Simulation) and the scenarios of
spec §7 (the paper's Fig. 6, 7 and 9).

Nothing here computes model equations: every number comes out of the FMU.  The driver sets the
parameters, steps the FMU on a fixed communication grid, and re-sets the velocity-loop inputs
(`v_ref`, `a_ref`) only where the reference changes its slope.  In mode 1 the FMU extrapolates
`v_ref + a_ref·(t − t_set)` inside and across steps, so a ramp commanded once with its slope is
followed exactly (fmu-interface.md, "Reference extrapolation").
"""
from __future__ import annotations

import math
import shutil
from dataclasses import dataclass, field

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

DEG = math.pi / 180.0

# Ramp of spec §7 (a DEFAULT reading of [P]'s "0.17"): 0.17 m/s² for 3.2 s -> 0.544 m/s.
RAMP_A = 0.17
RAMP_T = 3.2


@dataclass
class Segment:
    """From t_start on: set v_ref and a_ref once (the FMU extrapolates the ramp)."""
    t_start: float
    v_ref: tuple
    a_ref: tuple


@dataclass
class Scenario:
    id: str
    title: str
    theta_s0_deg: tuple
    segments: list
    t_end: float
    k_p: float = 4.0
    k_i: float = 4.0
    params: dict = field(default_factory=dict)   # extra FMU parameters (e.g. e_l, m_w)

    def with_(self, **kw) -> "Scenario":
        d = dict(self.__dict__)
        d.update(kw)
        return Scenario(**d)


def _ramp(axis: int) -> list:
    a = [0.0, 0.0, 0.0]
    a[axis] = RAMP_A
    v = [0.0, 0.0, 0.0]
    v[axis] = RAMP_A * RAMP_T
    return [Segment(0.0, (0.0, 0.0, 0.0), tuple(a)), Segment(RAMP_T, tuple(v), (0.0, 0.0, 0.0))]


STEP_09 = [Segment(0.0, (0.5, 0.5, 0.0), (0.0, 0.0, 0.0))]

SCENARIOS = {
    "fig6a": Scenario("fig6a", "Fig. 6, example 1: theta_s0 = (0, 0, 0), Ydot ramp, V.C. off",
                      (0.0, 0.0, 0.0), _ramp(1), 6.0, k_p=0.0, k_i=0.0),
    "fig6b": Scenario("fig6b", "Fig. 6, example 2: theta_s0 = (45, -45, 90) deg, Ydot ramp, V.C. off",
                      (45.0, -45.0, 90.0), _ramp(1), 6.0, k_p=0.0, k_i=0.0),
    "fig7": Scenario("fig7", "Fig. 7: theta_s0 = (45, -45, 90) deg, Xdot ramp, PI 4/4",
                     (45.0, -45.0, 90.0), _ramp(0), 10.0),
    "fig7p": Scenario("fig7p", "Fig. 7 perturbed: theta_s0 = (45, -45, 89) deg, Xdot ramp, PI 4/4",
                      (45.0, -45.0, 89.0), _ramp(0), 10.0),
    "fig9": Scenario("fig9", "Fig. 9: theta_s0 = 135 deg (all), v_ref = (0.5, 0.5, 0) step, PI 4/4",
                     (135.0, 135.0, 135.0), STEP_09, 8.0),
    "fig9p": Scenario("fig9p", "Fig. 9 perturbed: theta_s0 = (135, 135.5, 134.5) deg, step, PI 4/4",
                      (135.0, 135.5, 134.5), STEP_09, 8.0),
}

VEC = ("v", "v_body", "a", "theta_s", "theta_s_dot", "theta_s_ddot", "theta_x", "theta_x_dot",
       "theta_x_ddot", "tau_applied", "v_ref_eff")
SCALAR = ("X", "Y", "phi", "det_J_inx", "kinetic_energy", "power")


class C3PFmu:
    """An unzipped C3P.fmu; `run` simulates one scenario in a fresh instance."""

    def __init__(self, path: str):
        self.path = path
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.n = sum(1 for n in self.vr if n.startswith("tau[")) or 3   # number of casters
        self.out_names = list(SCALAR) + [
            f"{b}[{i}]" for b in VEC for i in range(1, (3 if b in ("v", "v_body", "a", "v_ref_eff") else self.n) + 1)]

    def close(self):
        shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _set(self, s: FMU2Slave, values: dict):
        reals = {k: v for k, v in values.items() if self.types[k] == "Real"}
        ints = {k: v for k, v in values.items() if self.types[k] == "Integer"}
        if reals:
            s.setReal([self.vr[k] for k in reals], [float(v) for v in reals.values()])
        if ints:
            s.setInteger([self.vr[k] for k in ints], [int(v) for v in ints.values()])

    def run(self, sc: Scenario, dt: float = 0.005, t_end: float | None = None,
            rel_tol: float = 1e-10, abs_tol: float = 1e-12) -> dict:
        """Simulate `sc` (mode 1) and return {name: array over the time grid} plus 'time'."""
        t_end = sc.t_end if t_end is None else t_end
        s = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                      modelIdentifier=self.md.coSimulation.modelIdentifier,
                      instanceName=f"c3p_{sc.id}")
        s.instantiate()
        params = {"mode": 1, "K_p": sc.k_p, "K_i": sc.k_i, "rel_tol": rel_tol, "abs_tol": abs_tol}
        ts0 = list(sc.theta_s0_deg) + [sc.theta_s0_deg[-1]] * (self.n - len(sc.theta_s0_deg))
        for i in range(self.n):
            params[f"theta_s_0[{i + 1}]"] = ts0[i] * DEG
        params.update(sc.params)
        s.setupExperiment(startTime=0.0, stopTime=t_end)
        self._set(s, params)
        s.enterInitializationMode()

        def set_inputs(seg: Segment):
            vals = {}
            for k in range(3):
                vals[f"v_ref[{k + 1}]"] = seg.v_ref[k]
                vals[f"a_ref[{k + 1}]"] = seg.a_ref[k]
            self._set(s, vals)

        segs = sorted(sc.segments, key=lambda g: g.t_start)
        set_inputs(segs[0])
        s.exitInitializationMode()
        # Time grid on integers (k*dt), with every segment start on it.
        n_steps = int(round(t_end / dt))
        starts = {int(round(g.t_start / dt)): g for g in segs[1:]}
        vrs = [self.vr[n] for n in self.out_names]
        rows = np.empty((n_steps + 1, len(vrs)))
        rows[0] = s.getReal(vrs)
        for k in range(1, n_steps + 1):
            s.doStep(currentCommunicationPoint=(k - 1) * dt, communicationStepSize=dt)
            if k in starts:
                set_inputs(starts[k])
            rows[k] = s.getReal(vrs)
        s.terminate()
        s.freeInstance()
        out = {"time": np.arange(n_steps + 1) * dt}
        for j, name in enumerate(self.out_names):
            out[name] = rows[:, j]
        return out


def vec(res: dict, base: str) -> np.ndarray:
    """(n_samples, n) array of res[base[1]], res[base[2]], ..."""
    cols = []
    i = 1
    while f"{base}[{i}]" in res:
        cols.append(res[f"{base}[{i}]"])
        i += 1
    return np.stack(cols, axis=1)


def alignment_times(t: np.ndarray, theta_s: np.ndarray, tol_deg: float = 5.0) -> list:
    """Per caster: the first time after which theta_s stays within tol of its final value
    for good (0 if it never leaves the band)."""
    out = []
    for i in range(theta_s.shape[1]):
        dev = np.abs(theta_s[:, i] - theta_s[-1, i]) / DEG
        outside = np.nonzero(dev >= tol_deg)[0]
        out.append(0.0 if outside.size == 0 else float(t[min(outside[-1] + 1, len(t) - 1)]))
    return out


def summary(sc: Scenario, res: dict) -> dict:
    t = res["time"]
    ts = vec(res, "theta_s")
    tau = vec(res, "tau_applied")
    v = vec(res, "v")
    vr = vec(res, "v_ref_eff")
    al = alignment_times(t, ts)
    k_peak = int(np.argmax(np.max(np.abs(tau), axis=1)))
    return {
        "id": sc.id,
        "t_end": float(t[-1]),
        "align_t": al,
        "theta_s_final_deg": list(ts[-1] / DEG),
        "tau_peak": float(np.max(np.abs(tau))),
        "t_tau_peak": float(t[k_peak]),
        "v_err_final": float(np.linalg.norm(vr[-1] - v[-1])),
        "v_final": list(v[-1]),
        "det_final": float(res["det_J_inx"][-1]),
        "pose_final": [float(res["X"][-1]), float(res["Y"][-1]), float(res["phi"][-1])],
    }


# ---------------------------------------------------------------------------------------------
# What the example scripts share: their --fmu/--out arguments, the check that the FMU is there,
# and printing a vector.

def add_io_arguments(ap, repo, here, fmu_help="path of C3P.fmu"):
    """The --fmu (default target/fmu/C3P.fmu) and --out (default examples/out) options."""
    ap.add_argument("--fmu", default=str(repo / "target" / "fmu" / "C3P.fmu"), help=fmu_help)
    ap.add_argument("--out", default=str(here / "out"), help="output directory")


def fmu_and_out(args):
    """(path of the FMU, output directory, created) or (None, None) with a message on stderr."""
    import pathlib
    import sys
    fmu_path = pathlib.Path(args.fmu)
    if not fmu_path.is_file():
        print(f"error: {fmu_path} not found; build it with `cargo xtask fmu` or pass --fmu", file=sys.stderr)
        return None, None
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    return fmu_path, out


def fmt(xs, f="{:.3f}"):
    """A vector as (x, y, z) for the summaries."""
    return "(" + ", ".join(f.format(x) for x in xs) + ")"
