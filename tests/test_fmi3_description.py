"""C3P3.fmu's package and description (fmu-interface.md "FMI 3.0 (C3P3.fmu)"): fmpy validation,
fmiVersion 3.0, instantiationToken, both interfaces, the FMI 2.0 variables renamed (arrays with
Dimension, platform scalars), units, ModelStructure consistent with C3P.fmu's, the documentation's
name table."""
from __future__ import annotations

import zipfile

import pytest
from fmpy.validation import validate_fmu

from fmi3_helpers import (CASTER, DERIVATIVES3, PLATFORM, STATES3, to3)
from test_fmi_behaviour import DEFAULTS, EXPECTED_UNITS, VEC_UNITS
from fmi3_helpers import raw_md as _raw_md


# ====================================================================== description
def test_fmi3_fmu_validates(fmu3_file):
    problems = validate_fmu(fmu3_file)
    assert problems == [], problems


def test_fmi3_package_and_interfaces(fmu3_file, fmu3, fmu):
    with zipfile.ZipFile(fmu3_file) as z:
        names = z.namelist()
    assert "modelDescription.xml" in names and "documentation/index.html" in names
    assert "binaries/x86_64-linux/C3P.so" in names, names
    assert not any("\\" in n for n in names)
    root = _raw_md(fmu3_file)
    assert root.get("fmiVersion") == "3.0"
    assert root.get("guid") is None
    token = root.get("instantiationToken")
    assert token and token == fmu3.md.instantiationToken
    assert root.get("variableNamingConvention") == "structured"
    for tag in ("ModelExchange", "CoSimulation"):
        el = root.find(tag)
        assert el is not None, f"no <{tag}>"
        assert el.get("modelIdentifier") == "C3P"
        for attr in ("canGetAndSetFMUState", "canSerializeFMUState",
                     "providesDirectionalDerivatives", "providesAdjointDerivatives"):
            assert el.get(attr) == "true", (tag, attr, el.attrib)
        assert el.get("canBeInstantiatedOnlyOncePerProcess") in (None, "false")
        assert el.get("needsExecutionTool") in (None, "false")
    cs = root.find("CoSimulation")
    assert cs.get("canHandleVariableCommunicationStepSize") == "true"
    assert cs.get("hasEventMode") in (None, "false")
    assert root.find("ScheduledExecution") is None
    assert fmu3.md.numberOfContinuousStates == 15
    assert fmu3.md.numberOfEventIndicators == 0
    # the same model: same modelName, generation tool (equations hash) and version as C3P.fmu
    r2 = _raw_md(fmu.path)
    for a in ("modelName", "generationTool", "version"):
        assert root.get(a) == r2.get(a), a


def _unit(v):
    return v.unit or (v.declaredType.unit if v.declaredType is not None else None)


def test_fmi3_variables_are_the_fmi2_variables_renamed(fmu3, fmu):
    """Every FMI 2.0 variable has its FMI 3.0 counterpart of the spec's mapping with the same
    unit, causality, variability and start; per-caster groups are Float64 arrays of one
    Dimension 3, platform quantities scalars; nothing else is added except `time`."""
    v3 = fmu3.vars
    problems = []
    seen = set()
    for v2 in fmu.md.modelVariables:
        n3, i = to3(v2.name)
        seen.add(n3)
        if n3 not in v3:
            problems.append(f"{v2.name} -> {n3}: missing")
            continue
        v = v3[n3]
        if (i is None) != (not v.dimensions):
            problems.append(f"{n3}: array {bool(v.dimensions)}, expected {i is not None}")
        if _unit(v) != _unit(v2):
            problems.append(f"{n3}: unit {_unit(v)!r} vs FMI 2.0 {_unit(v2)!r}")
        if v.causality != v2.causality or v.variability != v2.variability:
            problems.append(f"{n3}: {v.causality}/{v.variability} vs FMI 2.0 "
                            f"{v2.causality}/{v2.variability}")
        if v2.start is not None:
            starts = str(v.start).split()
            s = starts[i] if i is not None else starts[0] if starts else None
            if s is None or float(s) != float(v2.start):
                problems.append(f"{n3}: start {v.start!r} vs FMI 2.0 {v2.name} {v2.start!r}")
        want = {"Real": "Float64", "Integer": "Int32"}[v2.type]
        if v.type != want:
            problems.append(f"{n3}: type {v.type}, expected {want}")
    for n in CASTER:
        v = v3[n]
        if v.type != "Float64" or [d.start for d in v.dimensions] != [3]:
            problems.append(f"{n}: {v.type} with dimensions {[d.start for d in v.dimensions]}")
    for comps in PLATFORM.values():
        for c in comps:
            if v3[c].dimensions:
                problems.append(f"{c}: must be a scalar")
    extra = set(v3) - seen - {"time"}
    if extra:
        problems.append(f"not in C3P.fmu: {sorted(extra)}")
    t = v3["time"]
    if not (t.valueReference == 0 and t.causality == "independent"):
        problems.append(f"time: vr {t.valueReference}, causality {t.causality}")
    for n in ("mode", "max_internal_steps"):
        if v3[n].type != "Int32":
            problems.append(f"{n}: {v3[n].type}")
    assert not problems, "\n".join(problems)


def test_fmi3_units_as_specified(fmu3):
    units = dict(EXPECTED_UNITS)
    for base, us in VEC_UNITS.items():
        for i, u in enumerate(us):
            units[f"{base}[{i + 1}]"] = u
    wrong = {}
    for n2, u in units.items():
        n3, _ = to3(n2)
        if _unit(fmu3.vars[n3]) != u:
            wrong[n3] = (_unit(fmu3.vars[n3]), u)
    assert not wrong, wrong
    for n, d in DEFAULTS.items():
        assert float(fmu3.vars[n].start) == d, n
    defined = {u.name for u in fmu3.md.unitDefinitions}
    used = {_unit(v) for v in fmu3.md.modelVariables if _unit(v)}
    assert used <= defined, used - defined
    root = _raw_md(fmu3.path)
    for u in root.find("UnitDefinitions"):
        assert u.find("BaseUnit") is not None, u.get("name")


def _merge_kinds(kinds):
    kinds = set(kinds)
    return kinds.pop() if len(kinds) == 1 else "dependent"


def _structure(lst):
    return {u.variable.name: dict(zip([d.name for d in u.dependencies],
                                      u.dependenciesKind or ["dependent"] * len(u.dependencies)))
            for u in lst}


@pytest.mark.parametrize("section", ["outputs", "derivatives", "initialUnknowns"])
def test_fmi3_model_structure_is_fmi2s_by_whole_variables(fmu3, fmu, section):
    """Output / ContinuousStateDerivative / InitialUnknown of C3P3.fmu = C3P.fmu's, with the
    elements' dependencies united per whole FMI 3.0 variable (providesPerElementDependencies is
    false) and the kinds merged (one kind if all elements agree, else 'dependent')."""
    s3 = _structure(getattr(fmu3.md, section))
    s2 = _structure(getattr(fmu.md, section))
    order3 = [u.variable.name for u in getattr(fmu3.md, section)]
    if section == "derivatives":
        assert order3 == DERIVATIVES3, order3
        assert [u.variable.derivative.name for u in fmu3.md.derivatives] == STATES3
    if section == "outputs":
        assert set(order3) == {v.name for v in fmu3.md.modelVariables if v.causality == "output"}
    expected: dict = {}
    for n2, deps in s2.items():
        if n2 == "v_body[3]":           # = phi_dot in FMI 3.0, listed there once (as v[3])
            continue
        n3, _ = to3(n2)
        e = expected.setdefault(n3, {})
        for d, k in deps.items():
            e.setdefault(to3(d)[0], []).append(k)
    expected = {n: {d: _merge_kinds(k) for d, k in deps.items()} for n, deps in expected.items()}
    problems = []
    if set(s3) != set(expected):
        problems.append(f"unknowns: only FMI 3.0 {sorted(set(s3) - set(expected))}, "
                        f"only FMI 2.0 {sorted(set(expected) - set(s3))}")
    for n in set(s3) & set(expected):
        if set(s3[n]) != set(expected[n]):
            problems.append(f"{n}: dependencies only FMI 3.0 {sorted(set(s3[n]) - set(expected[n]))}"
                            f", only FMI 2.0 {sorted(set(expected[n]) - set(s3[n]))}")
        else:
            for d in s3[n]:
                if s3[n][d] != expected[n][d]:
                    problems.append(f"{n} wrt {d}: kind {s3[n][d]!r}, FMI 2.0 elements "
                                    f"give {expected[n][d]!r}")
    assert not problems, "\n".join(problems)


def test_fmi3_documentation_has_the_name_table(fmu3_file, fmu3):
    """fmu-interface.md: documentation/index.html has the table FMI 2.0 name <-> FMI 3.0 name."""
    with zipfile.ZipFile(fmu3_file) as z:
        html = z.read("documentation/index.html").decode()
    missing = [c for comps in PLATFORM.values() for c in comps if c not in html]
    assert not missing, f"C3P3.fmu's documentation/index.html does not name {missing}"
