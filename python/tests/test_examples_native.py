"""The examples that use the c3p package.

examples/parameter_sweep.py --engine native --grid land (the runs through c3p in Dask tasks)
gives the same table as the default engine (C3P.fmu through fmpy): the same runs, to 1e-9.
With the default --grid dense (outputs from the continuous extension) the table agrees within
the tolerance's scale, a threshold time (align_t) within one grid interval. Not to the
1e-12 of test_c3p_package.py: the sweep's fmpy driver (examples/c3p_fmu.py) steps from (k-1) dt
by dt, so the FMU's own time is a running sum that leaves the grid k dt of c3p.simulate in the
last bits, and after 600 steps det J_inx differs by ~2e-12.

examples/sensitivity_map.py: the exact Jacobians along fig9p, an unstable start (a growing
mode while the casters lead) and none left once they trail."""
from __future__ import annotations

import csv
import importlib.util
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = pathlib.Path(__file__).resolve().parents[2] / "examples"
SWEEP = EXAMPLES / "parameter_sweep.py"


def need(*mods):
    missing = [m for m in mods if importlib.util.find_spec(m) is None]
    if missing:
        pytest.fail(f"python modules {missing} missing: pip install -r examples/requirements.txt", pytrace=False)


def sweep(engine, fmu_path, out, *extra):
    cmd = [sys.executable, str(SWEEP), "--smoke", "--engine", engine, "--fmu", fmu_path, "--out", str(out), *extra]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, f"{' '.join(cmd)} failed:\n{p.stdout}\n{p.stderr}"
    with open(out / "sweep_K_p.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def test_the_native_engine_of_the_sweep_gives_the_fmus_table(fmu, tmp_path):
    need("dask", "distributed", "tqdm", "matplotlib")
    native = sweep("native", fmu.path, tmp_path / "native", "--grid", "land")
    dense = sweep("native", fmu.path, tmp_path / "dense")
    via_fmu = sweep("fmu", fmu.path, tmp_path / "fmu")
    assert len(native) == len(dense) == len(via_fmu) == 4
    for a, d, b in zip(native, dense, via_fmu):
        assert a["error"] == "" and d["error"] == "" and b["error"] == ""
        for k in a:
            if k in ("param", "error"):
                assert a[k] == b[k] == d[k], k
            elif k != "wall_s":
                x, y, z = float(a[k]), float(b[k]), float(d[k])
                assert abs(x - y) <= 1e-9 * max(1.0, abs(y)), f"{k}: native {x} != fmu {y}"
                if k.startswith(("align_t", "t_tau_peak")):   # grid times: a threshold may move one sample
                    assert abs(z - y) <= 0.005 + 1e-12, f"{k}: dense {z} against fmu {y}"
                elif k == "det_J_inx_final":
                    # the wheel angles (about 60 rad at 3 s) agree to 2e-8 (rel_tol 1e-10 of their
                    # size), and det J_inx moves by ~35 per rad of them there: 1e-5
                    assert abs(z - y) <= 1e-5, f"{k}: dense {z} against fmu {y}"
                else:   # rel_tol 1e-10: 1e3 tolerances of the value's size
                    assert abs(z - y) <= 1e-7 * max(1.0, abs(y)), f"{k}: dense {z} against fmu {y}"


def test_the_native_sweep_runs_in_chunks_on_a_scheduler_address(fmu, tmp_path):
    """--scheduler: the address of a scheduler (the test's LocalCluster, two 1-thread worker
    processes) the sweep connects to as to a `dask scheduler`, chunks of 3 runs per task
    through c3p.simulate_many: the same table as the sweep's own LocalCluster run, and the
    summary line. (The 10^5-run sweep of examples/README.md ran on `dask scheduler` and two
    `dask worker` processes started by hand.)"""
    need("dask", "distributed", "tqdm", "matplotlib")
    from dask.distributed import LocalCluster

    local = sweep("native", fmu.path, tmp_path / "local")
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        out = tmp_path / "sched"
        cmd = [sys.executable, str(SWEEP), "--smoke", "--engine", "native", "--scheduler", cluster.scheduler_address,
               "--chunk", "3", "--out", str(out)]
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, f"{' '.join(cmd)} failed:\n{p.stdout}\n{p.stderr}"
    assert "4 runs (0 failed)" in p.stdout and "2 workers / 2 threads (native)" in p.stdout, p.stdout
    assert "runs/s" in p.stdout and "10^6 runs at this rate" in p.stdout
    with open(out / "sweep_K_p.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == len(local) == 4
    for a, b in zip(rows, local):
        assert {k: v for k, v in a.items() if k != "wall_s"} == {k: v for k, v in b.items() if k != "wall_s"}


def test_the_sensitivity_map_shows_the_unstable_start_and_the_stable_end(tmp_path):
    need("matplotlib")
    cmd = [sys.executable, str(EXAMPLES / "sensitivity_map.py"), "--smoke", "--out", str(tmp_path)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, f"{' '.join(cmd)} failed:\n{p.stdout}\n{p.stderr}"
    assert (tmp_path / "sensitivity_map.png").stat().st_size > 10_000
    with open(tmp_path / "sensitivity_map.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 401
    growth = [float(r["max_re_eig"]) for r in rows]
    assert max(growth[:100]) > 1.0          # leading casters: a growing mode (1/s)
    assert max(growth[-100:]) <= 1e-9       # trailing: none left
    # a does not depend on X, Y or the wheel angles (cyclic states), exactly
    assert all(float(r["max|d a/d X|"]) == 0.0 and float(r["max|d a/d theta_x[2]|"]) == 0.0 for r in rows)


def test_slip_detection_shows_the_slippery_floor_sliding_and_the_dry_one_not(tmp_path):
    """examples/slip_detection.py --smoke: on the slippery floor the wheels slide (the friction
    saturates, the eq. (5) residual rises far above its rolling level, the odometry drifts); on
    the dry one they creep at most."""
    need("matplotlib")
    cmd = [sys.executable, str(EXAMPLES / "slip_detection.py"), "--smoke", "--out", str(tmp_path)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, f"{' '.join(cmd)} failed:\n{p.stdout}\n{p.stderr}"
    assert (tmp_path / "slip_detection.png").stat().st_size > 10_000
    with open(tmp_path / "slip_detection.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    by = {f: [r for r in rows if r["floor"] == f] for f in ("dry", "slippery")}
    peak = {f: max(float(r["fastest_slip"]) for r in rs) for f, rs in by.items()}
    use = {f: max(float(r["max_friction_use"]) for r in rs) for f, rs in by.items()}
    residual = {f: max(float(r["slip_indicator"]) for r in rs) for f, rs in by.items()}
    drift = {f: float(rs[-1]["odometry_drift"]) for f, rs in by.items()}
    assert peak["slippery"] > 0.1 and peak["dry"] < 0.01, peak
    assert use["slippery"] > 0.999 and use["dry"] < 0.95, use
    assert residual["slippery"] > 30 * residual["dry"], residual
    assert drift["slippery"] > 50 * drift["dry"], drift
    assert "slippery floor, mu = 0.2" in p.stdout
