"""Fixtures of the c3p package's tests (python/tests): the installed wheel's ``c3p`` against
C3P.fmu through fmpy. The FMU comes from $C3P_FMU, else <repo>/target/fmu/C3P.fmu; a missing FMU
fails the tests that need it (``cargo xtask fmu`` builds it). The fmpy helpers and the reference
data are the main suite's (<repo>/tests), so both suites drive the FMU the same way."""
from __future__ import annotations

import os
import pathlib
import sys

import pytest

REPO_ROOT = pathlib.Path(__file__).resolve().parents[2]
SUITE = REPO_ROOT / "tests"
if str(SUITE) not in sys.path:
    sys.path.insert(0, str(SUITE))


@pytest.fixture(scope="session")
def fmu():
    from fmu_helpers import Fmu

    env = os.environ.get("C3P_FMU")
    path = pathlib.Path(env).resolve() if env else REPO_ROOT / "target" / "fmu" / "C3P.fmu"
    if not path.is_file():
        pytest.fail(f"C3P.fmu not found at {path}: build it with `cargo xtask fmu` or set $C3P_FMU",
                    pytrace=False)
    f = Fmu(str(path))
    yield f
    f.cleanup()
