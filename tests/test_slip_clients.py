"""C3Pslip.fmu and C3Pslip3.fmu through the importers we did not write, as test_second_client.py
and test_libcosim.py run C3P.fmu: the crates.io `fmi` crate's FMI 2.0 and FMI 3.0 importers
(clients/rust-fmi) and libcosim (FMI Library reads the description) run the same scenarios and
agree with fmpy making the same calls (1e-12 relative for the Rust client, whose calls carry the
same doubles; 1e-8 for libcosim, whose step sizes are converted from integer nanoseconds: fig9p
starts at the casters' unstable 135° equilibrium, where that round-off grows through the flips,
measured 1.2e-9 for the slip model against 1e-9 for C3P.fmu in test_libcosim.py); FMIL
reads the description without a warning and finds both interfaces; two slip instances in one
libcosim execution are independent.

Not run here: Model Exchange through the Rust client. Its solver is classical RK4 at fixed steps,
and the slip model's contact is stiff (a wheel's spin relaxes in about 3 µs), so an explicit
method at 0.1 ms steps diverges by design; the slip FMU's Model Exchange is checked with fmpy's
CVode in test_slip_fmu.py.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from test_libcosim import (OUTPUTS as COSIM_OUTPUTS, SCENARIOS as COSIM_SCENARIOS,
                           assert_fmil_content, load_log, max_diff, n_steps, run_fmpy as run_fmpy_cosim,
                           run_libcosim)
from test_second_client import (OUTPUTS, RTOL, SCENARIOS, client_args, client_args3, col3, compare,
                                run_client, run_fmpy, rust_client)  # noqa: F401 (a fixture)


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_rust_fmi_runs_the_slip_fmu_as_fmpy_does(rust_client, slip_fmu_file, slip_fmu, name):
    data, header, stderr = run_client(rust_client, slip_fmu_file, client_args(name))
    assert header == ["time", *OUTPUTS]
    assert "loaded C3Pslip (FMI 2.0" in stderr, stderr
    ref = run_fmpy(slip_fmu, name)
    _, _, t_end, h = SCENARIOS[name]
    assert data.shape == (round(t_end / h) + 1, len(OUTPUTS) + 1)
    assert np.all(np.isfinite(data))
    rel, n_diff = compare(data, ref)
    print(f"{name}: {data.size} values, {n_diff} not bit-identical, max rel diff {rel:.3g}")
    assert rel <= RTOL, f"{name}: rust-fmi vs fmpy on C3Pslip.fmu differ by {rel:.3g} > {RTOL}"
    assert math.hypot(data[-1, 1], data[-1, 2]) > 0.1, "the platform moved"


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_rust_fmi3_runs_the_slip_fmu3_as_fmpy_does(rust_client, slip_fmu3_file, slip_fmu3, slip_fmu, name):
    """FMI 3.0 through the crate's fmi3 importer against fmpy's runs of C3Pslip3.fmu and of
    C3Pslip.fmu (one model behind both: the same bits)."""
    data, header, stderr = run_client(rust_client, slip_fmu3_file, client_args3(name))
    assert header == ["time", *[col3(n) for n in OUTPUTS]], header
    assert "loaded C3Pslip (FMI 3.0, instantiationToken " + slip_fmu3.md.instantiationToken in stderr, stderr
    assert np.all(np.isfinite(data))
    for label, ref in (("fmpy C3Pslip3.fmu", run_fmpy(slip_fmu3, name)), ("fmpy C3Pslip.fmu", run_fmpy(slip_fmu, name))):
        rel, n_diff = compare(data, ref)
        print(f"{name} vs {label}: {n_diff} not bit-identical, max rel diff {rel:.3g}")
        assert rel <= RTOL, f"{name}: rust-fmi FMI 3.0 vs {label} differ by {rel:.3g}"


COSIM_TOL = 1e-8


@pytest.fixture(scope="module")
def slip_solo(slip_fmu_file):
    return {n: run_libcosim(slip_fmu_file, [n])[n] for n in COSIM_SCENARIOS}


@pytest.mark.parametrize("name", sorted(COSIM_SCENARIOS))
def test_libcosim_runs_the_slip_fmu_as_fmpy_does(slip_solo, slip_fmu, name):
    data = slip_solo[name]
    assert data.shape == (n_steps(name), len(COSIM_OUTPUTS))
    assert np.all(np.isfinite(data))
    d = max_diff(data, run_fmpy_cosim(slip_fmu, name))
    print(f"{name}: {data.size} values, max diff {d:.3g}")
    assert d <= COSIM_TOL, f"{name}: libcosim vs fmpy on C3Pslip.fmu differ by {d:.3g} > {COSIM_TOL}"
    assert math.hypot(data[-1, 0], data[-1, 1]) > 0.1


def test_two_slip_instances_in_one_libcosim_execution_are_independent(slip_solo, slip_fmu_file):
    both = run_libcosim(slip_fmu_file, ["fig9p", "torque"])
    for name in COSIM_SCENARIOS:
        n_diff = int(np.count_nonzero(both[name] != slip_solo[name]))
        assert n_diff == 0, f"{name}: {n_diff} values differ with a second slip instance beside it"


def test_fmil_reads_the_slip_description_without_complaint(slip_fmu_file):
    i, log = load_log(slip_fmu_file)
    assert i >= 0
    assert_fmil_content(log, "C3Pslip.fmu")
