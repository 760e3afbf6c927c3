"""The modelDescription of a project FMU, completed: pythonfmu 0.7 writes no units, a start
value in ``%.16g`` (which does not read back to the same double) and a ModelStructure without
the initial unknowns' dependencies. Here: the units every variable carries (FMI 2.0
UnitDefinitions, SI base-unit exponents), exact start values, and a ModelStructure whose
outputs depend on no input and whose initial unknowns depend on the parameters and the
shell's ``initial_inputs`` (docs/fmus.md). ``fmu_support.FmuShell.to_xml`` calls it.

Bundled into each FMU beside ``fmu_support``, as ``fmu_description_<hash>`` (docs/fmus.md).
"""
from __future__ import annotations

from typing import Callable
from xml.etree.ElementTree import Element, SubElement

#: SI base-unit exponents of every unit the FMUs use (FMI 2.0 UnitDefinitions).
UNITS = {
    "1": {},
    "s": {"s": 1},
    "1/s": {"s": -1},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "s/m": {"s": 1, "m": -1},
    "rad/s": {"rad": 1, "s": -1},
    "rad": {"rad": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "kg": {"kg": 1},
    "N.s/m": {"kg": 1, "s": -1},
    "N.s2/m2": {"kg": 1, "m": -1},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N.m/s": {"kg": 1, "m": 2, "s": -3},
    "N.m.s/rad": {"kg": 1, "m": 2, "s": -1, "rad": -1},
    "N.m/rad": {"kg": 1, "m": 2, "s": -2, "rad": -1},
    "kg.m2": {"kg": 1, "m": 2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "A": {"A": 1},
    "V": {"kg": 1, "m": 2, "s": -3, "A": -1},
    "Wb": {"kg": 1, "m": 2, "s": -2, "A": -1},
    "H": {"kg": 1, "m": 2, "s": -2, "A": -2},
    "Ohm": {"kg": 1, "m": 2, "s": -3, "A": -2},
    # variances (the EKF's tuning): the square of the unit of their quantity
    "A2": {"A": 2},
    "Wb2": {"kg": 2, "m": 4, "s": -4, "A": -2},
    "rad2/s2": {"rad": 2, "s": -2},
    "N2": {"kg": 2, "m": 2, "s": -4},
}

#: The unit of a variance of a quantity in ``unit``, and how a description writes it
VARIANCE_UNITS = {"A": ("A2", "A^2"), "Wb": ("Wb2", "Wb^2"), "rad/s": ("rad2/s2", "(rad/s)^2"),
                  "N": ("N2", "N^2"), "1": ("1", "1")}


def complete_description(root: Element, units: dict[str, str], value_of: Callable[[str], float],
                         initial_inputs: tuple) -> None:
    """Units and exact start values on the Real variables of ``root`` (``units``: variable ->
    unit; ``value_of``: a variable's start value), their UnitDefinitions, and the ModelStructure."""
    add_unit_definitions(root, units)
    variables = root.find("ModelVariables")
    outputs, knowns = [], []
    for index, node in enumerate(variables.findall("ScalarVariable"), start=1):
        name = node.get("name")
        unit = units.get(name)
        real = node.find("Real")
        if real is not None:
            real.set("unit", unit)
            if real.get("start") is not None:  # pythonfmu's %.16g does not round-trip
                real.set("start", repr(float(value_of(name))))
        if node.get("causality") == "output":
            outputs.append(index)
        elif node.get("causality") == "parameter" or name in initial_inputs:
            knowns.append(index)
    rewrite_model_structure(root, outputs, knowns)


def add_unit_definitions(root: Element, units: dict[str, str]) -> None:
    """A UnitDefinition for every unit a Real variable carries (Integer and Boolean
    variables carry none in FMI 2.0, so their "1" defines nothing)."""
    reals = {node.get("name") for node in root.iter("ScalarVariable") if node.find("Real") is not None}
    used = sorted({unit for name, unit in units.items() if name in reals})
    node = Element("UnitDefinitions")
    for unit in used:
        unit_node = SubElement(node, "Unit", {"name": unit})
        SubElement(unit_node, "BaseUnit", {k: str(v) for k, v in UNITS[unit].items()})
    # FMI 2.0 order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, ...
    position = list(root).index(root.find("CoSimulation")) + 1
    root.insert(position, node)


def rewrite_model_structure(root: Element, outputs: list[int], knowns: list[int]) -> None:
    """Outputs depend on no input (no direct feedthrough); all are initial unknowns, computed
    from the parameters and the ``initial_inputs`` (their indices: ``knowns``)."""
    old = root.find("ModelStructure")
    if old is not None:
        root.remove(old)
    structure = SubElement(root, "ModelStructure")
    if outputs:
        out_node = SubElement(structure, "Outputs")
        init_node = SubElement(structure, "InitialUnknowns")
        initial = " ".join(map(str, knowns))
        for index in outputs:
            SubElement(out_node, "Unknown", {"index": str(index), "dependencies": ""})
            SubElement(init_node, "Unknown", {"index": str(index), "dependencies": initial})
