"""The parameters' one source: the robot description robots/c3p.toml, which the generator reads
and the reference (reference/params.py) reads too. Here it is held against the spec (the
defaults of c3p-model.md §3 / fmu-interface.md, written out below from the spec, not read from
the code) and the built FMUs against it (every description parameter in both
modelDescription.xml files with the description's start, min, max and unit)."""
from __future__ import annotations

import math

import pytest
from fmpy import read_model_description

from reference.params import DEFAULT, K_I, K_P, LAMBDA2, PHYSICAL, RANGES, UNITS, ALPHA, _DESC

# fmu-interface.md, Parameters (defaults and units)
SPEC = {"h": (0.343, "m"), "d": (0.04, "m"), "r": (0.04, "m"), "M_p": (25.0, "kg"),
        "I_p": (3.51, "kg.m2"), "m_w": (0.5, "kg"), "I_wx": (4e-4, "kg.m2"),
        "I_wz": (2e-4, "kg.m2"), "m_l": (1.0, "kg"), "I_l": (1e-3, "kg.m2"), "e_l": (0.5, "1"),
        "K_p": (4.0, "1/s"), "K_i": (4.0, "1/s2"), "lambda2": (1e-2, "1/(kg.m2)"),
        "rel_tol": (1e-8, "1"), "abs_tol": (1e-10, "1"), "max_step": (0.05, "s")}


def test_the_description_holds_the_spec_defaults_and_units():
    values = {**{n: getattr(DEFAULT, n) for n in PHYSICAL},
              "K_p": K_P, "K_i": K_I, "lambda2": LAMBDA2,
              **{n: _DESC["parameters"]["runtime"][n]["value"] for n in ("rel_tol", "abs_tol", "max_step")}}
    for name, (value, unit) in SPEC.items():
        assert values[name] == value, (name, values[name], value)
        assert UNITS[name] == unit, (name, UNITS[name], unit)
    # c3p-model.md §1: hips at 30°, 150°, 270°
    spec_alpha = (math.pi / 6, 5 * math.pi / 6, 3 * math.pi / 2)
    assert len(ALPHA) == 3 and all(abs(a - b) < 1e-15 for a, b in zip(ALPHA, spec_alpha)), ALPHA


@pytest.mark.parametrize("which", ["fmi2", "fmi3"])
def test_every_description_parameter_is_in_the_fmu_as_described(fmu_file, fmu3_file, which):
    md = read_model_description(fmu_file if which == "fmi2" else fmu3_file)
    by_name = {v.name: v for v in md.modelVariables}
    runtime = _DESC["parameters"]["runtime"]
    for name in list(PHYSICAL) + list(runtime):
        v = by_name.get(name)
        assert v is not None, f"{which}: {name} of robots/c3p.toml is not in modelDescription.xml"
        assert v.causality == "parameter", (name, v.causality)
        default = getattr(DEFAULT, name) if name in PHYSICAL else runtime[name]["value"]
        assert float(v.start) == default, (which, name, v.start, default)
        lo, hi = RANGES[name]
        assert (float(v.min), float(v.max)) == (lo, hi), (which, name, v.min, v.max, lo, hi)
        unit = v.unit or (v.declaredType.unit if v.declaredType is not None else None)
        assert unit == UNITS[name], (which, name, unit, UNITS[name])
