"""Bad calls of C3P3.fmu, one subprocess per case (fmi3_cases.py): fmi3Error, a log line naming
the function, and nothing lost."""
from __future__ import annotations

import subprocess
import sys

import pytest

import fmi3_cases
from conftest import TESTS_DIR


# ====================================================================== bad calls
@pytest.mark.parametrize("case", list(fmi3_cases.CASES))
def test_fmi3_bad_call(fmu3_file, case):
    p = subprocess.run([sys.executable, str(TESTS_DIR / "fmi3_cases.py"), fmu3_file, case],
                       capture_output=True, text=True, timeout=120, cwd=str(TESTS_DIR))
    detail = f"\n--- stdout\n{p.stdout[-3000:]}\n--- stderr\n{p.stderr[-5000:]}"
    assert p.returncode == 0 and "CASE OK" in p.stdout, \
        f"case {case}: exit code {p.returncode} (negative = killed by signal){detail}"
