"""examples/parameter_sweep.py --engine native (the runs through c3p in Dask tasks) gives the
same table as the default engine (C3P.fmu through fmpy): the same runs, to 1e-9. Not to the
1e-12 of test_c3p_package.py: the sweep's fmpy driver (examples/c3p_fmu.py) steps from (k-1) dt
by dt, so the FMU's own time is a running sum that leaves the grid k dt of c3p.simulate in the
last bits, and after 600 steps det J_inx differs by ~2e-12."""
from __future__ import annotations

import csv
import importlib.util
import pathlib
import subprocess
import sys

import pytest

SWEEP = pathlib.Path(__file__).resolve().parents[2] / "examples" / "parameter_sweep.py"


def sweep(engine, fmu_path, out):
    cmd = [sys.executable, str(SWEEP), "--smoke", "--engine", engine, "--fmu", fmu_path, "--out", str(out)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, f"{' '.join(cmd)} failed:\n{p.stdout}\n{p.stderr}"
    with open(out / "sweep_K_p.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_the_native_engine_of_the_sweep_gives_the_fmus_table(fmu, tmp_path):
    missing = [m for m in ("dask", "distributed", "tqdm", "matplotlib") if importlib.util.find_spec(m) is None]
    if missing:
        pytest.fail(f"python modules {missing} missing: pip install -r examples/requirements.txt", pytrace=False)
    native = sweep("native", fmu.path, tmp_path / "native")
    via_fmu = sweep("fmu", fmu.path, tmp_path / "fmu")
    assert len(native) == len(via_fmu) == 4
    for a, b in zip(native, via_fmu):
        assert a["error"] == "" and b["error"] == ""
        for k in a:
            if k in ("param", "error"):
                assert a[k] == b[k], k
            elif k != "wall_s":
                x, y = float(a[k]), float(b[k])
                assert abs(x - y) <= 1e-9 * max(1.0, abs(y)), f"{k}: native {x} != fmu {y}"
