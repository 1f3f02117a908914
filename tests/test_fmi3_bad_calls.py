"""Bad calls of C3P3.fmu, one subprocess per case (fmi3_cases.py): fmi3Error, a log line naming
the function, and nothing lost."""
from __future__ import annotations

import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile
import zlib

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import fmi3_cases
from conftest import TESTS_DIR
from fmi3_helpers import (CASTER, DERIVATIVES3, INPUTS3, PLATFORM, STATES3, Fmu3, from2, to3,
                          raw_f64, raw_i32, raw_vrs, call_status, OK)
from fmu_helpers import OUT_SCALAR, OUT_VEC, expand, run_scenario, scenario_params
from me_helpers import MeInstance, SINGULAR, inputs_dict, me_params, random_point
from reference import jacobian as RJ
from reference.params import DEFAULT
from reference.scenarios import SCENARIOS
from test_fmi_behaviour import DEFAULTS, EXPECTED_UNITS, VEC_UNITS
from traj_common import fmu_run
from fmi3_helpers import record as _record, raw_md as _raw_md


# ====================================================================== bad calls
@pytest.mark.parametrize("case", list(fmi3_cases.CASES))
def test_fmi3_bad_call(fmu3_file, case):
    p = subprocess.run([sys.executable, str(TESTS_DIR / "fmi3_cases.py"), fmu3_file, case],
                       capture_output=True, text=True, timeout=120, cwd=str(TESTS_DIR))
    detail = f"\n--- stdout\n{p.stdout[-3000:]}\n--- stderr\n{p.stderr[-5000:]}"
    assert p.returncode == 0 and "CASE OK" in p.stdout, \
        f"case {case}: exit code {p.returncode} (negative = killed by signal){detail}"
