"""Writes the reference trajectories tests/reference/trajectories/<scenario>_ref.csv.

    cd tests && ../tests/.venv/bin/python -m reference.write_trajectories [--fresh] [ids...]

Each file is the independent scipy reference (reference/simulate.py: DOP853 on the closed-form
equations of c3p-model.md §5-§7, rtol 1e-10) of one compared scenario of reference/scenarios.py,
downsampled to about 150 rows of the scenario's grid; never the FMU. Checked in, so that a
change of behaviour shows in a diff; tests/test_trajectory_files.py compares the FMU against
them and checks that they still are what the reference computes. --fresh: recompute instead of
reading tests/.cache.
"""
from __future__ import annotations

import pathlib
import sys

import numpy as np

from .scenarios import SCENARIOS
from .simulate import simulate

DIR = pathlib.Path(__file__).resolve().parent / "trajectories"
COLUMNS = (["t", "X", "Y", "phi"] + [f"theta_s[{i}]" for i in (1, 2, 3)] + [f"theta_x[{i}]" for i in (1, 2, 3)]
           + [f"v[{i}]" for i in (1, 2, 3)] + [f"tau_applied[{i}]" for i in (1, 2, 3)])
ROWS = 150


def compared():
    """The scenarios with a trajectory tolerance (the others start on an unstable equilibrium)."""
    return [k for k, s in SCENARIOS.items() if s.tol is not None]


def path_of(sc_id: str) -> pathlib.Path:
    return DIR / f"{sc_id}_ref.csv"


def stride(sc_id: str) -> int:
    return max(1, round(SCENARIOS[sc_id].n_steps / ROWS))


def table(ref) -> np.ndarray:
    """Grid rows of a reference run in the order of COLUMNS."""
    y = ref["y"]
    return np.column_stack([ref["t"], y[:, 0:3], y[:, 3:6], y[:, 6:9], y[:, 9:12], ref["tau"]])


def write(sc_id: str, fresh: bool = False) -> pathlib.Path:
    sc = SCENARIOS[sc_id]
    rows = table(simulate(sc, use_cache=not fresh))[:: stride(sc_id)]
    header = (f"{sc_id}_ref.csv: scipy reference of scenario {sc_id} (tests/reference/scenarios.py), "
              f"DOP853 rtol 1e-10 atol 1e-12, every {stride(sc_id)}th point of the {sc.dt} s grid.\n"
              "Written by tests/reference/write_trajectories.py from the reference equations, never "
              "from the FMU; regenerate with: cd tests && python -m reference.write_trajectories\n"
              + ",".join(COLUMNS))
    p = path_of(sc_id)
    DIR.mkdir(exist_ok=True)
    np.savetxt(p, rows, delimiter=",", fmt="%.12e", header=header, comments="# ")
    return p


def read(sc_id: str) -> dict:
    """The checked-in file as {column: array}."""
    p = path_of(sc_id)
    names = [ln[2:].strip() for ln in p.read_text().splitlines() if ln.startswith("# ")][-1].split(",")
    data = np.loadtxt(p, delimiter=",", comments="#")
    return {n: data[:, k] for k, n in enumerate(names)}


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    for sc_id in args or compared():
        print(write(sc_id, fresh="--fresh" in sys.argv))
