"""A second FMI client that we did not write: the crates.io `fmi` crate (rust-fmi's FMI 2.0
importer) loads and simulates C3P.fmu, and its trajectories agree with fmpy's.

clients/rust-fmi/ is a standalone crate (not a workspace member) whose binary unzips the FMU,
parses modelDescription.xml and loads C3P.so with `fmi` 0.8, then steps it with a fixed
communication step and prints CSV.  Here it is built (cached under target/clients/rust-fmi),
run on two scenarios, and compared with the same scenarios driven step by step through fmpy's
FMU2Slave.  Both masters make the same FMI calls with the same doubles, and the FMU is
deterministic, so the results must agree to 1e-12 relative (in practice they are identical).

The client also runs C3P.fmu as Model Exchange (`--interface me`): it is then the solver
itself (classical RK4, 1 ms steps) and must agree with fmpy's Co-Simulation run to the
accuracy of the two integrators.

The same binary runs C3P3.fmu (FMI 3.0, the crate's `fmi3` importer; the FMI version is read from
the FMU) with FMI 3.0 names (arrays as `NAME` or `NAME[i]`): its CS run agrees with fmpy's runs of
C3P3.fmu and of C3P.fmu, its ME run with its own ME run of C3P.fmu.  The crate's FMI 3.0 API has
no FMU state and no directional/adjoint derivatives (fmi 0.8.0), so those are not driven here.

Building needs cargo and, for fmi-sys's bindgen, libclang (Debian: libclang-dev).
"""
from __future__ import annotations

import csv
import io
import math
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

from conftest import REPO_ROOT

CLIENT_DIR = REPO_ROOT / "clients" / "rust-fmi"
TARGET_DIR = REPO_ROOT / "target" / "clients" / "rust-fmi"
BINARY = TARGET_DIR / "release" / "c3p-rust-fmi-client"

OUTPUTS = ["X", "Y", "phi", "v[1]", "v[2]", "v[3]", "theta_s[1]", "theta_s[2]", "theta_s[3]",
           "tau_applied[1]", "tau_applied[2]", "tau_applied[3]"]
RTOL = 1e-12

# name -> (parameters, inputs held from initialization on, t_end, step); angles in rad.
SCENARIOS = {
    "torque": (
        {"mode": 0, "theta_s_0[1]": math.radians(45.0), "theta_s_0[2]": math.radians(-45.0),
         "theta_s_0[3]": math.radians(90.0)},
        {"tau[1]": 0.5, "tau[2]": -0.3, "tau[3]": 0.2},
        2.0, 0.01,
    ),
    "fig9p": (
        {"mode": 1, "theta_s_0[1]": math.radians(135.0), "theta_s_0[2]": math.radians(135.5),
         "theta_s_0[3]": math.radians(134.5)},
        {"v_ref[1]": 0.5, "v_ref[2]": 0.5, "v_ref[3]": 0.0},
        2.0, 0.01,
    ),
}


@pytest.fixture(scope="session")
def rust_client() -> pathlib.Path:
    """Build clients/rust-fmi (release, --locked) and return the binary. Fails, never skips."""
    cargo = os.environ.get("CARGO") or shutil.which("cargo")
    if not cargo:
        pytest.fail("cargo not found: the second-client test builds clients/rust-fmi", pytrace=False)
    env = dict(os.environ, CARGO_TARGET_DIR=str(TARGET_DIR))
    cmd = [cargo, "build", "--release", "--locked", "--manifest-path",
           str(CLIENT_DIR / "Cargo.toml")]
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=3600)
    if r.returncode != 0:
        pytest.fail(
            f"building the rust-fmi client failed ({' '.join(cmd)}), exit {r.returncode}.\n"
            "fmi-sys runs bindgen, which needs libclang (Debian: apt-get install libclang-dev).\n"
            f"{r.stderr[-6000:]}",
            pytrace=False,
        )
    assert BINARY.is_file(), BINARY
    return BINARY


def run_client(binary, fmu_file, args) -> tuple[np.ndarray, list[str], str]:
    r = subprocess.run([str(binary), fmu_file, *args], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, f"rust-fmi client failed ({r.returncode}):\n{r.stderr}"
    rows = list(csv.reader(io.StringIO(r.stdout)))
    header, body = rows[0], rows[1:]
    return np.array([[float(x) for x in row] for row in body]), header, r.stderr


def client_args(name, outputs=None, rename=lambda k: k) -> list[str]:
    """The client's arguments for scenario `name` (variables named by `rename`: FMI 3.0 names)."""
    params, inputs, t_end, h = SCENARIOS[name]
    args = ["--t-end", repr(t_end), "--step", repr(h), "--outputs", ",".join(outputs or OUTPUTS)]
    for k, v in params.items():
        args += ["--param", f"{rename(k)}={v!r}"]
    for k, v in inputs.items():
        args += ["--input", f"{rename(k)}={v!r}"]
    return args


def run_fmpy(fmu, name) -> np.ndarray:
    """The same calls as the Rust client, through fmpy (C3P.fmu's FMU2Slave or C3P3.fmu's
    FMU3Slave; the helpers map FMI 2.0 names): setup, parameters, init mode, inputs, exit init,
    then doStep(k*h, h) and a row of OUTPUTS after init and after every step."""
    params, inputs, t_end, h = SCENARIOS[name]
    inst = fmu.instance("c3p-fmpy")
    try:
        inst.initialize(params, inputs)
        n = round(t_end / h)
        rows = [[0.0, *inst.get(OUTPUTS)]]
        for k in range(n):
            inst.s.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
            rows.append([(k + 1) * h, *inst.get(OUTPUTS)])
    finally:
        inst.free()
    return np.array(rows)


def compare(a: np.ndarray, b: np.ndarray) -> tuple[float, int]:
    """(largest relative difference, number of values that are not bit-identical)."""
    assert a.shape == b.shape, (a.shape, b.shape)
    diff = np.abs(a - b)
    scale = np.maximum(np.abs(a), np.abs(b))
    rel = np.where(diff == 0.0, 0.0, diff / np.where(scale == 0.0, 1.0, scale))
    return float(rel.max()), int(np.count_nonzero(a != b))


def assert_refused(rust_client, fmu_file, args, where, what):
    """The client exits with 1 and its log has an [ERROR line from `where` naming `what`."""
    r = subprocess.run([str(rust_client), fmu_file, "--scenario", "torque", *args],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1, (args, r.returncode, r.stderr)
    log = [line for line in r.stderr.splitlines() if line.startswith("[ERROR")]
    assert any(where in line and what in line for line in log), (args, r.stderr)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_rust_fmi_agrees_with_fmpy(rust_client, fmu_file, fmu, name):
    data, header, stderr = run_client(rust_client, fmu_file, client_args(name))
    assert header == ["time", *OUTPUTS]
    assert "loaded C3P (FMI 2.0" in stderr, stderr
    ref = run_fmpy(fmu, name)
    _, _, t_end, h = SCENARIOS[name]
    assert data.shape == (round(t_end / h) + 1, len(OUTPUTS) + 1)
    assert np.all(np.isfinite(data))
    rel, n_diff = compare(data, ref)
    print(f"{name}: {data.size} values, {n_diff} not bit-identical, max rel diff {rel:.3g}")
    assert rel <= RTOL, f"{name}: rust-fmi vs fmpy max relative difference {rel:.3g} > {RTOL}"
    # The run went somewhere: the platform moved.
    assert math.hypot(data[-1, 1], data[-1, 2]) > 0.1


# RK4 with h = 1 ms (error ~h^4) against DOPRI5 at rel_tol 1e-8: positions to 1e-8 m, the
# steering through the caster flips of fig9p (rates up to 10 rad/s) to 1e-6 rad, torques to
# 2e-5 N m.
ME_ATOL = {"X": 1e-8, "Y": 1e-8, "phi": 1e-8, "v": 1e-8, "theta_s": 1e-6, "tau_applied": 2e-5}


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_rust_fmi_model_exchange_agrees_with_fmpy_co_simulation(rust_client, fmu_file, fmu, name):
    data, header, stderr = run_client(rust_client, fmu_file,
                                      [*client_args(name), "--interface", "me", "--substeps", "10"])
    assert "as Model Exchange, 15 states" in stderr, stderr
    ref = run_fmpy(fmu, name)
    assert data.shape == ref.shape
    assert np.all(np.isfinite(data))
    for j, out in enumerate(OUTPUTS, start=1):
        tol = ME_ATOL[out.split("[")[0]]
        err = float(np.max(np.abs(data[:, j] - ref[:, j])))
        print(f"{name} ME vs CS {out}: {err:.2e} (tol {tol:.0e})")
        assert err <= tol, f"{name}: {out} differs by {err:.3g} between rust-fmi ME (RK4) and fmpy CS"


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_rust_fmi_presets_are_the_scenarios(rust_client, fmu_file, fmu, name):
    """The binary's built-in `--scenario` presets are the scenarios above (same trajectory)."""
    preset, _, _ = run_client(rust_client, fmu_file, ["--scenario", name])
    explicit, _, _ = run_client(rust_client, fmu_file, client_args(name))
    rel, _ = compare(preset, explicit)
    assert rel <= RTOL, f"{name}: preset differs from the explicit scenario by {rel:.3g}"


def test_rust_fmi_sees_the_fmus_refusals(rust_client, fmu_file):
    """Through the other importer too, a bad value is an fmi2Error with the FMU's log line
    naming it, not a crash: `mode` = 7 is refused when set, d = -1 at exit of initialization."""
    for args, where, what in (
        (["--param", "mode=7"], "fmi2SetInteger", "mode"),
        (["--param", "d=-1"], "fmi2ExitInitializationMode", "d"),
    ):
        assert_refused(rust_client, fmu_file, args, where, what)


# ====================================================================== FMI 3.0 (C3P3.fmu)
def col3(name2: str) -> str:
    """The client's FMI 3.0 column for an FMI 2.0 scalar name (fmu-interface.md mapping)."""
    from fmi3_helpers import to3
    n3, i = to3(name2)
    return n3 if i is None else f"{n3}[{i + 1}]"


# whole arrays and single elements, as the client takes them
OUTPUTS3_ARG = ["X", "Y", "phi", "X_dot", "Y_dot", "phi_dot", "theta_s",
                "tau_applied[1]", "tau_applied[2]", "tau_applied[3]"]


def client_args3(name) -> list[str]:
    return client_args(name, OUTPUTS3_ARG, col3)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_rust_fmi3_agrees_with_fmpy_fmi3_and_fmi2(rust_client, fmu3_file, fmu3, fmu, name):
    data, header, stderr = run_client(rust_client, fmu3_file, client_args3(name))
    assert header == ["time", *[col3(n) for n in OUTPUTS]], header
    assert "loaded C3P (FMI 3.0, instantiationToken " + fmu3.md.instantiationToken in stderr, stderr
    _, _, t_end, h = SCENARIOS[name]
    assert data.shape == (round(t_end / h) + 1, len(OUTPUTS) + 1)
    assert np.all(np.isfinite(data))
    for label, ref in (("fmpy C3P3.fmu", run_fmpy(fmu3, name)), ("fmpy C3P.fmu", run_fmpy(fmu, name))):
        rel, n_diff = compare(data, ref)
        print(f"{name}: rust-fmi fmi3 vs {label}: {data.size} values, {n_diff} not bit-identical, "
              f"max rel diff {rel:.3g}")
        assert rel <= RTOL, f"{name}: rust-fmi (FMI 3.0) vs {label}: max relative difference {rel:.3g}"
    assert math.hypot(data[-1, 1], data[-1, 2]) > 0.1


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_rust_fmi3_model_exchange_agrees_with_fmi2_model_exchange(rust_client, fmu3_file, fmu_file,
                                                                  fmu, name):
    """ME through the crate's fmi3 importer (the client's RK4, 1 ms): the same numbers as its ME
    run of C3P.fmu (same solver, same derivatives), and fmpy's CS run to the integrators' accuracy."""
    d3, _, stderr = run_client(rust_client, fmu3_file,
                               [*client_args3(name), "--interface", "me", "--substeps", "10"])
    assert "(FMI 3.0) as Model Exchange, 15 states" in stderr, stderr
    d2, _, _ = run_client(rust_client, fmu_file,
                          [*client_args(name), "--interface", "me", "--substeps", "10"])
    rel, n_diff = compare(d3, d2)
    print(f"{name}: rust-fmi ME FMI 3.0 vs FMI 2.0: {n_diff} not bit-identical, max rel {rel:.3g}")
    assert rel <= RTOL, f"{name}: ME FMI 3.0 vs FMI 2.0 through rust-fmi: {rel:.3g}"
    ref = run_fmpy(fmu, name)
    for j, out in enumerate(OUTPUTS, start=1):
        err = float(np.max(np.abs(d3[:, j] - ref[:, j])))
        assert err <= ME_ATOL[out.split("[")[0]], (name, out, err)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_rust_fmi3_presets_are_the_scenarios(rust_client, fmu3_file, name):
    preset, h1, _ = run_client(rust_client, fmu3_file,
                               ["--scenario", name, "--outputs", ",".join(OUTPUTS3_ARG)])
    explicit, h2, _ = run_client(rust_client, fmu3_file, client_args3(name))
    assert h1 == h2
    rel, _ = compare(preset, explicit)
    assert rel <= RTOL, f"{name}: FMI 3.0 preset differs from the explicit scenario by {rel:.3g}"


def test_rust_fmi3_sees_the_fmus_refusals(rust_client, fmu3_file):
    """Through the crate's fmi3 importer: mode = 7 refused by fmi3SetInt32, d = -1 at
    fmi3ExitInitializationMode, and a theta_s_0 set element-wise goes in as the whole array."""
    for args, where, what in (
        (["--param", "mode=7"], "fmi3SetInt32", "mode"),
        (["--param", "d=-1"], "fmi3ExitInitializationMode", "d"),
    ):
        assert_refused(rust_client, fmu3_file, args, where, what)
    data, header, _ = run_client(rust_client, fmu3_file,
                                 ["--param", "theta_s_0[2]=0.5", "--t-end", "0", "--outputs",
                                  "theta_s,theta_s_0"])
    assert header == ["time", *[f"theta_s[{i}]" for i in (1, 2, 3)],
                      *[f"theta_s_0[{i}]" for i in (1, 2, 3)]]
    assert data[0, 1:].tolist() == [0.0, 0.5, 0.0, 0.0, 0.5, 0.0]
