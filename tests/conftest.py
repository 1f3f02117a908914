"""Shared fixtures of the C3P test suite.

The FMU is taken from $C3P_FMU, else <repo>/target/fmu/C3P.fmu (repo = parent of tests/); the
FMI 3.0 FMU from $C3P3_FMU, else <repo>/target/fmu/C3P3.fmu.
The slip-model FMUs (test_slip_fmu.py) likewise from $C3PSLIP_FMU / $C3PSLIP3_FMU, else
target/fmu/C3Pslip.fmu / C3Pslip3.fmu.
If one is missing, every test using it *fails* (never skips) with a message to build it.

test_n_casters.py takes the 4- and 6-caster FMUs that `cargo xtask test` builds (its N-caster
stage, xtask/src/casters.rs) from $C3P_FMU_N4, $C3P_FMU_N6 (FMI 2.0) and $C3P3_FMU_N4,
$C3P3_FMU_N6 (FMI 3.0). `cargo xtask test` sets them and $C3P_REQUIRE_N_CASTERS=1, under which
a missing one *fails*; run standalone without them (`pytest tests`), those tests *skip* with a
message saying how to get the FMUs (`cargo xtask casters`, which prints the variables to set).
"""
from __future__ import annotations

import os
import pathlib
import sys

import pytest

TESTS_DIR = pathlib.Path(__file__).resolve().parent
REPO_ROOT = TESTS_DIR.parent
if str(TESTS_DIR) not in sys.path:
    sys.path.insert(0, str(TESTS_DIR))


def fmu_path() -> pathlib.Path:
    env = os.environ.get("C3P_FMU")
    return pathlib.Path(env).resolve() if env else REPO_ROOT / "target" / "fmu" / "C3P.fmu"


@pytest.fixture(scope="session")
def fmu_file() -> str:
    p = fmu_path()
    if not p.is_file():
        pytest.fail(
            f"C3P.fmu not found at {p}. Build it first with `cargo xtask fmu` "
            "(or point $C3P_FMU at an FMU).",
            pytrace=False,
        )
    return str(p)


def fmu3_path() -> pathlib.Path:
    env = os.environ.get("C3P3_FMU")
    return pathlib.Path(env).resolve() if env else REPO_ROOT / "target" / "fmu" / "C3P3.fmu"


@pytest.fixture(scope="session")
def fmu3_file() -> str:
    p = fmu3_path()
    if not p.is_file():
        pytest.fail(
            f"C3P3.fmu not found at {p}. Build it first with `cargo xtask fmu` "
            "(or point $C3P3_FMU at an FMU).",
            pytrace=False,
        )
    return str(p)


def slip_fmu_path(version: int = 2) -> pathlib.Path:
    """The slip-model FMU (fmu-interface.md "Slip model"): $C3PSLIP_FMU / $C3PSLIP3_FMU, else
    target/fmu/C3Pslip.fmu / C3Pslip3.fmu."""
    var, name = ("C3PSLIP_FMU", "C3Pslip.fmu") if version == 2 else ("C3PSLIP3_FMU", "C3Pslip3.fmu")
    env = os.environ.get(var)
    return pathlib.Path(env).resolve() if env else REPO_ROOT / "target" / "fmu" / name


def _require(p: pathlib.Path, var: str) -> str:
    if not p.is_file():
        pytest.fail(f"{p.name} not found at {p}. Build it first with `cargo xtask fmu` "
                    f"(or point ${var} at an FMU).", pytrace=False)
    return str(p)


@pytest.fixture(scope="session")
def slip_fmu_file() -> str:
    return _require(slip_fmu_path(2), "C3PSLIP_FMU")


@pytest.fixture(scope="session")
def slip_fmu3_file() -> str:
    return _require(slip_fmu_path(3), "C3PSLIP3_FMU")


@pytest.fixture(scope="session")
def slip_fmu(slip_fmu_file):
    """A session-wide unzipped C3Pslip.fmu (fmu_helpers.Fmu)."""
    from fmu_helpers import Fmu

    f = Fmu(slip_fmu_file)
    yield f
    f.cleanup()


@pytest.fixture(scope="session")
def slip_fmu3(slip_fmu3_file):
    """A session-wide unzipped C3Pslip3.fmu (slip_fmu_helpers.SlipFmu3)."""
    from slip_fmu_helpers import SlipFmu3

    f = SlipFmu3(slip_fmu3_file)
    yield f
    f.cleanup()


def n_caster_fmu(version: int, n: int) -> str:
    """The N-caster FMU of FMI `version` (2 or 3) from $C3P_FMU_N<n> / $C3P3_FMU_N<n>."""
    var = f"C3P{'3' if version == 3 else ''}_FMU_N{n}"
    env = os.environ.get(var)
    if env and pathlib.Path(env).is_file():
        return env
    why = f"${var} is {'not set' if not env else f'{env!r}, not a file'}"
    hint = ("the N-caster FMUs are built by `cargo xtask test` (or `cargo xtask casters`, "
            "which prints the variables to set)")
    if os.environ.get("C3P_REQUIRE_N_CASTERS") == "1":
        pytest.fail(f"{why}, and $C3P_REQUIRE_N_CASTERS=1 requires it: {hint}", pytrace=False)
    pytest.skip(f"{why}: {hint}")


@pytest.fixture(scope="session")
def fmu3(fmu3_file):
    """A session-wide unzipped C3P3.fmu (see fmi3_helpers.Fmu3)."""
    from fmi3_helpers import Fmu3

    f = Fmu3(fmu3_file)
    yield f
    f.cleanup()


@pytest.fixture(scope="session")
def fmu(fmu_file):
    """A session-wide unzipped FMU (see fmu_helpers.Fmu)."""
    from fmu_helpers import Fmu

    f = Fmu(fmu_file)
    yield f
    f.cleanup()


@pytest.fixture(scope="session")
def me(fmu):
    """The FMU, for the Model Exchange tests (test_model_exchange*.py): it must have ME."""
    assert fmu.md.modelExchange is not None, \
        "the FMU has no <ModelExchange> element (old Co-Simulation-only FMU?)"
    return fmu


def pytest_terminal_summary(terminalreporter):
    """Print the largest deviations collected by test_model_exchange*.py and test_fmi3_*.py."""
    for modname, label in (("me_helpers", "test_model_exchange*.py"), ("fmi3_helpers", "test_fmi3_*.py")):
        mod = sys.modules.get(modname)
        devs = getattr(mod, "MAX_DEV", None) if mod else None
        if devs:
            terminalreporter.section(f"largest deviations ({label})")
            for k, v in sorted(devs.items()):
                terminalreporter.write_line(f"{k}: {v:.3e}")
