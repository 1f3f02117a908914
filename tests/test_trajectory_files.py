"""The FMU against the checked-in reference trajectories reference/trajectories/<id>_ref.csv
(the scipy reference, downsampled; written by reference/write_trajectories.py), and the files
against what the reference computes today (so a stale file fails instead of passing silently)."""
from __future__ import annotations

import numpy as np
import pytest

from reference import write_trajectories as W
from reference.scenarios import SCENARIOS
from traj_common import fmu_run, ref_run


@pytest.mark.parametrize("sc_id", W.compared())
def test_fmu_matches_the_checked_in_reference(fmu, sc_id):
    sc = SCENARIOS[sc_id]
    ref = W.read(sc_id)
    out, _ = fmu_run(fmu, sc_id)
    k = np.rint(ref["t"] / sc.dt).astype(int)
    assert np.allclose(out["t"][k], ref["t"], rtol=0, atol=1e-12)

    def worst(name, cols):
        got = np.column_stack([out[name][k]] if out[name].ndim == 1 else [out[name][k, i] for i in range(3)])
        want = np.column_stack([ref[c] for c in cols])
        return float(np.max(np.abs(got - want)))

    dev = dict(
        pose=max(worst("X", ["X"]), worst("Y", ["Y"]), worst("phi", ["phi"])),
        steering=worst("theta_s", [f"theta_s[{i}]" for i in (1, 2, 3)]),
        velocity=worst("v", [f"v[{i}]" for i in (1, 2, 3)]),
        wheel=worst("theta_x", [f"theta_x[{i}]" for i in (1, 2, 3)]),
        tau=worst("tau_applied", [f"tau_applied[{i}]" for i in (1, 2, 3)]),
    )
    print(f"\n{sc_id} vs {W.path_of(sc_id).name}: " + ", ".join(f"{n} {v:.2e}" for n, v in dev.items()))
    for n in ("pose", "velocity", "steering"):
        assert dev[n] <= sc.tol, (sc_id, n, dev)
    wheel_range = max(1.0, max(float(np.max(np.abs(ref[f"theta_x[{i}]"]))) for i in (1, 2, 3)))
    assert dev["wheel"] <= sc.tol * wheel_range, dev
    assert dev["tau"] <= (100 if sc.tol >= 1e-5 else 1000) * sc.tol, dev


@pytest.mark.parametrize("sc_id", W.compared())
def test_checked_in_reference_is_what_the_reference_computes(sc_id):
    ref = W.read(sc_id)
    now = W.table(ref_run(sc_id))[:: W.stride(sc_id)]
    got = np.column_stack([ref[c] for c in W.COLUMNS])
    assert got.shape == now.shape, "regenerate: cd tests && python -m reference.write_trajectories"
    scale = np.maximum(1.0, np.max(np.abs(now), axis=0))
    err = float(np.max(np.abs(got - now) / scale))
    assert err <= 1e-11, f"{W.path_of(sc_id).name} is stale ({err:.1e}): cd tests && python -m reference.write_trajectories"
