"""Smoke runs of everything in examples/ and fmu/examples/, so none of them can rot.

* examples/paper_scenarios.py --smoke (fig6b and fig9p, 1.5 s each) through the FMU under test,
* examples/parameter_sweep.py --smoke (2 x 2 grid, 3 s, Dask LocalCluster with 1 threaded worker),
* the Rust example native_scenario (fig9p, 1 s) through `cargo run --release`,
* examples/animate.py --smoke (1 s of fig9p, 7 small GIF frames and one PNG),
* examples/own_controller.py --smoke (mode 0 with the Python PI + DLS at 1 ms, 1.5 s, vs mode 1),
* examples/stability.py --smoke and examples/model_exchange.py --smoke: these need the FMU's
  Model Exchange interface with directional derivatives and *fail* (never skip) without it.

They need examples/requirements.txt (matplotlib, dask, distributed, tqdm) on top of
tests/requirements.txt.  The checks are on the outputs: files exist, numbers are finite and
qualitatively what spec §7 says (casters aligned / flipped), not on exact values — exact values
are the business of test_trajectories.py.
"""
from __future__ import annotations

import csv
import math
import os
import pathlib
import shutil
import subprocess
import sys

import pytest

REPO = pathlib.Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _need_modules(*mods):
    import importlib.util
    missing = [m for m in mods if importlib.util.find_spec(m) is None]
    if missing:
        pytest.fail(f"python modules {missing} missing: pip install -r examples/requirements.txt",
                    pytrace=False)


def _run(cmd, timeout=600, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, **kw)
    assert p.returncode == 0, f"{cmd} failed ({p.returncode})\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}"
    return p


def _read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows, f"{path} is empty"
    return rows


def _check_png(path):
    assert path.is_file(), f"{path} missing"
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 20_000, f"{path} is not a plausible plot"


def test_paper_scenarios_smoke(fmu_file, tmp_path):
    _need_modules("fmpy", "numpy", "matplotlib")
    p = _run([sys.executable, str(EXAMPLES / "paper_scenarios.py"), "--smoke",
              "--fmu", fmu_file, "--out", str(tmp_path)])
    assert "fig6b" in p.stdout and "fig9p" in p.stdout
    for sid in ("fig6b", "fig9p"):
        _check_png(tmp_path / f"{sid}.png")
        rows = _read_csv(tmp_path / f"{sid}.csv")
        assert len(rows) == 301                       # 1.5 s on the 5 ms grid
        last = {k: float(v) for k, v in rows[-1].items()}
        assert abs(last["time"] - 1.5) < 1e-12
        assert all(math.isfinite(v) for v in last.values())
        ts = [math.degrees(last[f"theta_s[{i}]"]) for i in (1, 2, 3)]
        if sid == "fig6b":     # open loop Ydot ramp: all casters turn to ~0 deg (spec §7)
            assert all(abs(x) < 3.0 for x in ts), ts
            assert abs(last["v[2]"] - 0.17 * 1.5) < 1e-3
        else:                  # fig9p: 2 and 3 flip in opposite directions, 1 follows
            assert abs(ts[0] + 45) < 2 and abs(ts[1] - 315) < 2 and abs(ts[2] + 45) < 2, ts
    summ = _read_csv(tmp_path / "summary.csv")
    assert [r["id"] for r in summ] == ["fig6b", "fig9p"]
    for r in summ:
        assert 0.0 < float(r["tau_peak"]) < 10.0
        assert all(0.0 < float(r[f"align_t[{i}]"]) < 1.5 for i in (1, 2, 3))


def test_parameter_sweep_smoke(fmu_file, tmp_path):
    _need_modules("fmpy", "numpy", "matplotlib", "dask", "distributed", "tqdm")
    _run([sys.executable, str(EXAMPLES / "parameter_sweep.py"), "--smoke",
          "--fmu", fmu_file, "--out", str(tmp_path)])
    _check_png(tmp_path / "sweep_K_p.png")
    rows = _read_csv(tmp_path / "sweep_K_p.csv")
    assert len(rows) == 4
    assert {(float(r["value"]), float(r["delta_deg"])) for r in rows} == {(1, 0.5), (1, 10), (8, 0.5), (8, 10)}
    for r in rows:
        assert r["error"] == ""
        assert 0.3 < float(r["align_t_max"]) < 3.0      # all flipped within the 3 s
        assert 0.0 < float(r["tau_peak"]) < 20.0
        assert abs(float(r["theta_s_final_deg[2]"]) - 315) < 2
    # larger perturbation -> earlier flip, for each gain
    by = {(float(r["value"]), float(r["delta_deg"])): float(r["align_t_max"]) for r in rows}
    assert by[(1, 10)] < by[(1, 0.5)] and by[(8, 10)] < by[(8, 0.5)]


def test_native_scenario_smoke():
    cargo = os.environ.get("CARGO") or shutil.which("cargo")
    if not cargo:
        pytest.skip("cargo not found: the Rust example is still compiled by `cargo test --workspace`")
    p = _run([cargo, "run", "--quiet", "--release", "-p", "c3p-model", "--example", "native_scenario",
              "--", "fig9p", "--smoke"], cwd=REPO, timeout=900)
    out = p.stdout
    assert "fig9p" in out and "real-time factor" in out, out
    line = next(l for l in out.splitlines() if "final steering angles" in l)
    ts = [float(x) for x in line.split("(")[1].split(")")[0].split(",")]
    assert abs(ts[0] + 45) < 2 and abs(ts[1] - 315) < 2 and abs(ts[2] + 45) < 2, line


def test_animate_smoke(fmu_file, tmp_path):
    _need_modules("fmpy", "numpy", "matplotlib", "tqdm")
    p = _run([sys.executable, str(EXAMPLES / "animate.py"), "--smoke",
              "--fmu", fmu_file, "--out", str(tmp_path)])
    gif = tmp_path / "fig9p_smoke.gif"
    assert gif.is_file() and gif.read_bytes()[:6] in (b"GIF87a", b"GIF89a"), p.stdout
    assert "7 frames" in p.stdout, p.stdout                  # 1 s at 6 fps, first and last sample
    _check_png(tmp_path / "fig9p_smoke_frame_0.550s.png")
    line = next(l for l in p.stdout.splitlines() if l.startswith("final theta_s"))
    ts = [float(x) for x in line.split("(")[1].split(")")[0].split(",")]
    assert abs(ts[1] - 315) < 2 and abs(ts[2] + 45) < 2, line   # 2 and 3 flipped by 1 s


def test_own_controller_smoke(fmu_file, tmp_path):
    _need_modules("fmpy", "numpy", "matplotlib", "tqdm")
    p = _run([sys.executable, str(EXAMPLES / "own_controller.py"), "--smoke",
              "--fmu", fmu_file, "--out", str(tmp_path)])
    out = p.stdout
    _check_png(tmp_path / "own_controller_fig9p.png")
    rows = _read_csv(tmp_path / "own_controller_fig9p.csv")
    assert len(rows) == 1501                                  # 1.5 s at 1 ms
    # the Python controller computes the FMU's own first torque (same state, same formula)
    first = next(l for l in out.splitlines() if "first torque" in l)
    assert float(first.split("max |dtau| = ")[1].split()[0]) < 1e-9, first
    dv = next(l for l in out.splitlines() if "max |v_own - v_mode1|" in l)
    assert float(dv.split("= ")[1].split()[0]) < 5e-3, dv     # sampled vs continuous loop
    fin = next(l for l in out.splitlines() if "final theta_s" in l)
    own = [float(x) for x in fin.split("own (")[1].split(")")[0].split(",")]
    assert abs(own[0] + 45) < 2 and abs(own[1] - 315) < 2 and abs(own[2] + 45) < 2, fin


def _require_me(fmu_file):
    """The ME examples need <ModelExchange> and directional derivatives: fail (never skip)."""
    import zipfile
    with zipfile.ZipFile(fmu_file) as z:
        xml = z.read("modelDescription.xml").decode()
    me = xml.split("<ModelExchange", 1)
    if len(me) < 2:
        pytest.fail(f"{fmu_file} has no <ModelExchange> interface (fmu-interface.md, 'Model Exchange')",
                    pytrace=False)
    if 'providesDirectionalDerivative="true"' not in me[1].split(">", 1)[0]:
        pytest.fail(f"{fmu_file}: ModelExchange without providesDirectionalDerivative=\"true\"", pytrace=False)


def _section(out, title):
    """The lines of stability.py's block that starts with `title`, up to the next blank line."""
    lines = out.splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith(title))
    block = []
    for l in lines[k + 1:]:
        if not l.strip():
            break
        block.append(l)
    return block


def test_stability_smoke(fmu_file, tmp_path):
    _need_modules("fmpy", "numpy", "matplotlib", "tqdm")
    _require_me(fmu_file)
    p = _run([sys.executable, str(EXAMPLES / "stability.py"), "--smoke",
              "--fmu", fmu_file, "--out", str(tmp_path)])
    out = p.stdout
    for name in ("stability_map.png", "stability_locus.png"):
        _check_png(tmp_path / name)
    assert _read_csv(tmp_path / "stability.csv")
    assert "agree to 1e-6" in out, out
    lead = _section(out, "fig9 start")
    trail = _section(out, "aligned")
    for block in (lead, trail):
        assert "X', 'Y', 'theta_x[1]', 'theta_x[2]', 'theta_x[3]']" in block[0], block[0]   # cyclic
        assert "(an equilibrium)" in block[1], block[1]
    unstable = [float(l.split()[0]) for l in lead if "UNSTABLE" in l]
    assert len(unstable) == 3 and all(abs(u - 17.68) < 1.5 for u in unstable), lead   # ~ |v|/d
    assert not any("UNSTABLE" in l for l in trail), trail
    assert any("LLL: unstable eigenvalues 3..3" in l for l in out.splitlines()), out
    assert any("TTT: unstable eigenvalues 0..0" in l for l in out.splitlines()), out


def test_model_exchange_smoke(fmu_file, tmp_path):
    _need_modules("fmpy", "numpy", "matplotlib", "tqdm")
    _require_me(fmu_file)
    p = _run([sys.executable, str(EXAMPLES / "model_exchange.py"), "--smoke",
              "--fmu", fmu_file, "--out", str(tmp_path)])
    out = p.stdout
    _check_png(tmp_path / "model_exchange_fig9p.png")
    assert len(_read_csv(tmp_path / "model_exchange_fig9p.csv")) == 301      # 1.5 s every 5 ms
    line = next(l for l in out.splitlines() if "max |ME - CS|" in l)
    assert float(line.split("theta_s ")[1].split()[0]) < 1e-2, line          # same model, two solvers
    fin = next(l for l in out.splitlines() if "final theta_s" in l)
    for part in (fin.split("ME (")[1], fin.split("CS (")[1]):
        ts = [float(x) for x in part.split(")")[0].split(",")]
        assert abs(ts[0] + 45) < 2 and abs(ts[1] - 315) < 2 and abs(ts[2] + 45) < 2, fin


def test_lab_fig9_smoke(fmu_file, tmp_path):
    """examples/lab_fig9.py --quick: 2 iterations per fit stage, 3-point scans, the plots."""
    _need_modules("fmpy", "numpy", "scipy", "matplotlib")
    p = _run([sys.executable, str(EXAMPLES / "lab_fig9.py"), "--quick",
              "--fmu", fmu_file, "--out", str(tmp_path)])
    out = p.stdout
    for name in ("lab_fig9.png", "lab_fig9_uniqueness.png"):
        _check_png(tmp_path / name)
    runs = _read_csv(tmp_path / "lab_fig9_runs.csv")
    assert 5 <= len(runs) < 100, len(runs)
    assert "stage 2 iter  2:" in out and "stage 2 iter  3:" not in out, out   # --quick stops at 2

    def triple(line, key):
        return [float(x) for x in line.split(key + " (")[1].split(")")[0].split(",")]

    ideal = next(l for l in out.splitlines() if l.startswith("ideal fig9p"))
    t_ideal = triple(ideal, "flips")
    assert 0.3 < t_ideal[1] < 0.7 and 0.3 < t_ideal[2] < 0.7 and 0.5 < t_ideal[0] < 1.2, ideal   # spec §7 fig9p
    flips = next(l for l in out.splitlines() if l.startswith("flip times [s]"))
    t_fit = triple(flips, "fitted")
    assert all(math.isfinite(x) and 0.0 < x < 16.0 for x in t_fit), flips
    assert t_fit[1] > t_ideal[1] and t_fit[2] > t_ideal[2], flips                 # moved towards [P]'s 2 s
    err = float(flips.split("rms err ")[1].split()[0])
    err_ideal = float(ideal.split("rms err ")[1].split()[0])
    assert err < err_ideal, (err, err_ideal)
    for k in ("K_p", "K_i", "f_s"):
        line = next(l for l in out.splitlines() if l.strip().startswith(f"{k} ") and "=" in l)
        assert float(line.split("=")[1].split()[0]) > 0.0, line
    peak = next(l for l in out.splitlines() if l.startswith("peak wheel torque"))
    assert 0.0 < float(peak.split("ideal ")[1].split(",")[0]) < 10.0, peak
