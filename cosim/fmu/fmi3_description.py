"""The FMI 3.0 model description of a native FMU, translated from its FMI 2.0 one (the Python
shell's declaration, native_build.py), and its ``sources/buildDescription.xml``.

One declaration, two standards: the same names, value references, descriptions, units,
start values, causalities and variabilities; FMI 2.0's Real, Integer and Boolean become
FMI 3.0's Float64, Int32 and Boolean; the model structure's 1-based indices become value
references; the GUID is the instantiation token. The FMU is a plain co-simulation FMU
(no event mode, no clocks): docs/native.md, "FMI 3.0", says why.
"""
from __future__ import annotations

from xml.etree import ElementTree

from cosim.errors import RunError

#: the binaries' folder (FMI 3.0, 2.5.1.1: the platform tuple)
PLATFORM = "x86_64-linux"
_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
_ROOT_ATTRIBUTES = ("modelName", "description", "author", "version", "license", "generationTool",
                    "generationDateAndTime", "variableNamingConvention")
_COSIMULATION_ATTRIBUTES = {  # FMI 2.0's name: FMI 3.0's
    "modelIdentifier": "modelIdentifier", "needsExecutionTool": "needsExecutionTool",
    "canBeInstantiatedOnlyOncePerProcess": "canBeInstantiatedOnlyOncePerProcess",
    "canGetAndSetFMUstate": "canGetAndSetFMUState", "canSerializeFMUstate": "canSerializeFMUState",
    "canHandleVariableCommunicationStepSize": "canHandleVariableCommunicationStepSize",
}
#: what FMI 3.0 asks that FMI 2.0 did not: no event mode, no intermediate update, no early return
_COSIMULATION_FMI3 = {"hasEventMode": "false", "providesIntermediateUpdate": "false",
                      "mightReturnEarlyFromDoStep": "false", "providesDirectionalDerivatives": "false"}


def fmi3_model_description(fmi2: ElementTree.Element) -> bytes:
    """The FMI 3.0 ``modelDescription.xml`` of the native FMU whose FMI 2.0 one is ``fmi2``."""
    root = ElementTree.Element("fmiModelDescription", {"fmiVersion": "3.0"})
    for key in _ROOT_ATTRIBUTES:
        if fmi2.get(key) is not None:
            root.set(key, fmi2.get(key))
    root.set("instantiationToken", fmi2.get("guid"))
    if fmi2.find("TypeDefinitions") is not None:
        raise RunError(f"{fmi2.get('modelName')}: the FMI 3.0 build does not translate TypeDefinitions")
    cosim = fmi2.find("CoSimulation")
    attributes = {new: cosim.get(old) for old, new in _COSIMULATION_ATTRIBUTES.items() if cosim.get(old)}
    ElementTree.SubElement(root, "CoSimulation", {**attributes, **_COSIMULATION_FMI3})
    for kept in ("UnitDefinitions", "LogCategories", "DefaultExperiment"):
        node = fmi2.find(kept)
        if node is not None:
            root.append(node)
    for category in root.iterfind("LogCategories/Category"):
        category.set("description", category.get("description", "").replace("fmi2", "fmi3"))
    variables = fmi2.find("ModelVariables").findall("ScalarVariable")
    model_variables = ElementTree.SubElement(root, "ModelVariables")
    seconds = root.find("UnitDefinitions/Unit[@name='s']") is not None
    model_variables.append(_time(len(variables), seconds))
    model_variables.extend(_variable(v) for v in variables)
    references = [v.get("valueReference") for v in variables]
    root.append(_model_structure(fmi2.find("ModelStructure"), references))
    ElementTree.indent(root, "\t")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root, encoding="utf-8")


def _time(value_reference: int, seconds: bool) -> ElementTree.Element:
    """FMI 3.0's independent variable (FMI 2.0 has none): the value reference after the model's
    variables, which fmi3_functions.c's fmi3GetFloat64 answers with the instance's time."""
    time = ElementTree.Element("Float64", {"name": "time", "valueReference": str(value_reference),
                                           "description": "Simulation time", "causality": "independent",
                                           "variability": "continuous"})
    if seconds:
        time.set("unit", "s")
    return time


def _variable(scalar: ElementTree.Element) -> ElementTree.Element:
    kind = next(child for child in scalar if child.tag in _TYPES)
    attributes = {key: scalar.get(key) for key in ("name", "valueReference", "description", "causality",
                                                    "variability", "initial") if scalar.get(key) is not None}
    return ElementTree.Element(_TYPES[kind.tag], {**attributes, **kind.attrib})


def _model_structure(fmi2: ElementTree.Element, references: list[str]) -> ElementTree.Element:
    """FMI 2.0's Outputs and InitialUnknowns (1-based indices into ModelVariables) as FMI 3.0's
    Output and InitialUnknown elements (value references)."""
    structure = ElementTree.Element("ModelStructure")
    for group, element in (("Outputs", "Output"), ("InitialUnknowns", "InitialUnknown")):
        for unknown in fmi2.iterfind(f"{group}/Unknown"):
            attributes = {"valueReference": references[int(unknown.get("index")) - 1]}
            if unknown.get("dependencies") is not None:
                attributes["dependencies"] = " ".join(references[int(i) - 1]
                                                      for i in unknown.get("dependencies").split())
            if unknown.get("dependenciesKind") is not None:
                attributes["dependenciesKind"] = unknown.get("dependenciesKind")
            ElementTree.SubElement(structure, element, attributes)
    return structure


def build_description(model_identifier: str, c_files: list[str]) -> bytes:
    """``sources/buildDescription.xml`` (FMI 3.0, 2.5.3.1): the C sources, compiled as C99, with
    ``sources/`` on the include path (-ffp-contract=off: docs/native.md)."""
    root = ElementTree.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    configuration = ElementTree.SubElement(root, "BuildConfiguration", {"modelIdentifier": model_identifier})
    files = ElementTree.SubElement(configuration, "SourceFileSet", {"language": "C99", "compiler": "gcc",
                                                                    "compilerOptions": "-ffp-contract=off"})
    for name in c_files:
        ElementTree.SubElement(files, "SourceFile", {"name": name})
    ElementTree.SubElement(files, "IncludeDirectory", {"name": "."})
    ElementTree.indent(root, "  ")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root, encoding="utf-8")
