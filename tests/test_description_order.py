"""The child elements of `fmiModelDescription` in both FMUs' modelDescription.xml come in the order
of the standard's schema (issue 23 item 1).

FMI Library (FMIL: the XML reader of OpenModelica, PyFMI, libcosim and the FMI Compliance
Checker) reads the children in the schema's order and skips one that comes too late, with
"XML element 'ModelExchange' cannot be placed after element 'CoSimulation', skipping": such an
FMU has no Model Exchange for those tools. fmpy's `validate_fmu` does not catch it, because
fmi2ModelDescription.xsd wraps ModelExchange and CoSimulation in a `sequence maxOccurs="2"`, which
formally admits CoSimulation first. So the order is checked here, against the sequences below,
written from the XSDs (fmi2ModelDescription.xsd of FMI 2.0.x, fmi3ModelDescription.xsd of FMI 3.0),
not read from the FMU or from our Rust code. FMIL's own verdict is in test_libcosim.py.
"""
from __future__ import annotations

import zipfile
import xml.etree.ElementTree as ET

import pytest

# fmi2ModelDescription.xsd, element fmiModelDescription.
FMI2_SEQUENCE = ["ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions",
                 "LogCategories", "DefaultExperiment", "VendorAnnotations", "ModelVariables",
                 "ModelStructure"]
# fmi3ModelDescription.xsd, element fmiModelDescription (FMI 3.0 has no VendorAnnotations; its
# Annotations come last).
FMI3_SEQUENCE = ["ModelExchange", "CoSimulation", "ScheduledExecution", "UnitDefinitions",
                 "TypeDefinitions", "LogCategories", "DefaultExperiment", "ModelVariables",
                 "ModelStructure", "Annotations"]


def root_children(fmu_file: str) -> list[str]:
    with zipfile.ZipFile(fmu_file) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    assert root.tag == "fmiModelDescription", root.tag
    return [child.tag for child in root]


def out_of_order(children: list[str], sequence: list[str]) -> list[str]:
    """The problems with `children` as a subsequence of `sequence` (each at most once, in its
    order, none unknown); empty if there are none."""
    problems, last = [], -1
    for c in children:
        if c not in sequence:
            problems.append(f"{c} is not a child of fmiModelDescription in the schema")
        elif sequence.index(c) <= last:
            problems.append(f"{c} after {sequence[last]}")
        else:
            last = sequence.index(c)
    return problems


def test_the_check_catches_the_old_fmi2_order():
    old = ["CoSimulation", "ModelExchange", "UnitDefinitions", "LogCategories",
           "DefaultExperiment", "ModelVariables", "ModelStructure"]
    assert out_of_order(old, FMI2_SEQUENCE) == ["ModelExchange after CoSimulation"]
    assert out_of_order(["ModelVariables", "Annotations"], FMI2_SEQUENCE)
    assert out_of_order(["ModelVariables", "ModelVariables"], FMI2_SEQUENCE)


@pytest.mark.parametrize("which", ["C3P.fmu", "C3P3.fmu"])
def test_the_description_follows_the_schema_sequence(which, request):
    fmu_file = request.getfixturevalue("fmu_file" if which == "C3P.fmu" else "fmu3_file")
    sequence = FMI2_SEQUENCE if which == "C3P.fmu" else FMI3_SEQUENCE
    children = root_children(fmu_file)
    print(f"{which}: {', '.join(children)}")
    assert not out_of_order(children, sequence), (children, out_of_order(children, sequence))
    # Both interfaces are declared, Model Exchange first.
    assert children[:2] == ["ModelExchange", "CoSimulation"], children
