"""Shared, cached FMU runs of the §7 scenarios (one FMU run per scenario per session)."""
from __future__ import annotations

import functools

import numpy as np

from fmu_helpers import run_scenario
from reference.scenarios import SCENARIOS
from reference.simulate import simulate

_RUNS: dict = {}


def fmu_run(fmu, sc_id, set_every_step=None):
    sc = SCENARIOS[sc_id]
    if set_every_step is None:
        # fig6: the ramp is commanded once (v_ref = 0, a_ref = slope) and the FMU's reference
        # extrapolation carries it to 3.2 s; the others re-set v_ref(t_k) at every point
        set_every_step = not sc_id.startswith("fig6")
    key = (fmu.path, sc_id, set_every_step)
    if key not in _RUNS:
        _RUNS[key] = run_scenario(fmu, sc, set_every_step=set_every_step)
    return _RUNS[key]


@functools.lru_cache(maxsize=None)
def ref_run(sc_id):
    return simulate(SCENARIOS[sc_id])


def deviations(out, ref):
    """Worst absolute deviations FMU - reference over the whole grid."""
    y = ref["y"]
    pose = np.column_stack([out["X"], out["Y"], out["phi"]])
    return dict(
        pose=float(np.max(np.abs(pose - y[:, 0:3]))),
        velocity=float(np.max(np.abs(out["v"] - y[:, 9:12]))),
        steering=float(np.max(np.abs(out["theta_s"] - y[:, 3:6]))),
        wheel=float(np.max(np.abs(out["theta_x"] - y[:, 6:9]))),
        tau=float(np.max(np.abs(out["tau_applied"] - ref["tau"]))),
    )
