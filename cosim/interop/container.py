"""Export some of a scenario's FMUs (by default the plant: the instances in the rig and motor
roles) as one FMI 2.0 co-simulation FMU, so that a user drops the whole rig into a tool of theirs
and tests their own controller against it (docs/third-party.md, "The plant as one FMU").

The container is fmu-manipulation-toolbox's (``fmucontainer``): a compiled FMU that embeds the
chosen FMUs under ``resources/`` and steps them, each communication step, in the scenario's order
(``sequential``) when the scenario is Gauss-Seidel, all from the previous outputs when it is
Jacobi; the connections among them are its internal links. FMPy's container was the other
candidate: it exchanges only before all components step (Jacobi), so it cannot keep a
Gauss-Seidel plant's exchange. Every input of a chosen instance that no internal link drives is
an input of the container, every output an output, both named ``<instance>.<variable>``; the
scenario's parameters of the chosen instances are the embedded FMUs' start values.

Beside the container the export writes ``scenario.yaml``: the scenario with the container in
place of the instances it holds (instance ``plant``), runnable as it is (``cosim run``).
"""
from __future__ import annotations

import copy
import logging
import os
import shutil
import tempfile
from pathlib import Path
from typing import Optional, Sequence

import yaml

from cosim.analysis.csvio import write_atomically
from cosim.errors import InputError, install_hint
from cosim.scenario.model import NS, Connection, Scenario

#: The container's instance name in the exported scenario
CONTAINER_INSTANCE = "plant"
#: The plant's roles (cosim.analysis.roles), the instances exported by default
PLANT_ROLES = ("motor", "rig")


def chosen_instances(scenario: Scenario, instances: Optional[Sequence[str]]) -> list[str]:
    """The instances to put in the container, in the scenario's order (default: the plant's)."""
    if not instances:
        missing = [role for role in PLANT_ROLES if role not in scenario.roles]
        if missing:
            raise InputError(f"{scenario.path}: no instance plays the plant's {' and '.join(missing)} role; "
                             f"name the instances (--instances) or the roles (roles:)")
        instances = [scenario.roles[role] for role in PLANT_ROLES]
    instances = [name.strip() for name in instances]
    if not all(instances) or len(set(instances)) != len(instances):
        raise InputError(f"--instances {','.join(instances)}: expected distinct instance names, comma-separated")
    unknown = [name for name in instances if name not in scenario.fmus]
    if unknown:
        raise InputError(f"--instances: unknown instance {unknown[0]!r}; the scenario has {', '.join(scenario.fmus)}")
    steps = {scenario.fmus[name].step_ns for name in instances}
    if len(steps) > 1:
        raise InputError(f"--instances: {', '.join(instances)} step at different rates; a container steps its "
                         f"FMUs at one communication step")
    return [name for name in scenario.order if name in instances]


def _start_text(kind: str, value) -> str:
    if kind == "Boolean":
        return "1" if value else "0"
    return str(int(value)) if kind == "Integer" else repr(float(value))


def internal_links(scenario: Scenario, chosen: list[str]) -> list[Connection]:
    """The connections among the ``chosen`` instances: the container's internal links."""
    return [c for c in scenario.connections if c.source[0] in chosen and c.target[0] in chosen]


def build_container(scenario: Scenario, chosen: list[str], fmu_path: Path) -> Path:
    """The container FMU of the ``chosen`` instances at ``fmu_path``."""
    try:
        from fmu_manipulation_toolbox.assembly import AssemblyNode
    except ImportError:
        raise InputError("cosim export --format container needs fmu-manipulation-toolbox: "
                         + install_hint("container", "fmu-manipulation-toolbox>=2.0")) from None
    embedded = {name: f"embedded_{name}.fmu" for name in chosen}  # its links' locals: embedded_<name>.<var>
    node = AssemblyNode(fmu_path.name, step_size=scenario.fmus[chosen[0]].step_ns / NS,
                        sequential=scenario.algorithm == "gauss-seidel", mt=False, auto_link=False,
                        auto_input=False, auto_output=False, auto_parameter=False)
    internal = internal_links(scenario, chosen)
    linked = {c.target for c in internal}
    with tempfile.TemporaryDirectory() as folder:
        for name in chosen:
            shutil.copyfile(scenario.fmus[name].path, Path(folder) / embedded[name])
            node.add_fmu(embedded[name])
        for c in internal:
            node.add_link(embedded[c.source[0]], c.source[1], embedded[c.target[0]], c.target[1])
        for name in chosen:
            fmu = scenario.fmus[name]
            for var in fmu.variables.values():
                if var.causality == "input" and (name, var.name) not in linked:
                    node.add_input(f"{name}.{var.name}", embedded[name], var.name)
                elif var.causality == "output":
                    node.add_output(embedded[name], var.name, f"{name}.{var.name}")
            for var, value in fmu.parameters.items():
                node.add_start_value(embedded[name], var, _start_text(fmu.variables[var].type, value))
        fmu_path.parent.mkdir(parents=True, exist_ok=True)
        # its warnings are about what is meant: outputs of the embedded FMUs left unexposed, the
        # motor-rig loop initialised once in order (docs/third-party.md)
        toolbox_log = logging.getLogger("fmu_manipulation_toolbox")
        level, toolbox_log.level = toolbox_log.level, logging.ERROR
        try:
            node.make_fmu(Path(folder))
        finally:
            toolbox_log.setLevel(level)
        shutil.move(str(Path(folder) / fmu_path.name), fmu_path)
    return fmu_path


def _port(text: str, chosen: list[str]) -> str:
    instance = text.partition(".")[0]
    return f"{CONTAINER_INSTANCE}.{text}" if instance in chosen else text


def container_scenario(scenario: Scenario, chosen: list[str], fmu_path: Path, folder: Path) -> dict:
    """The scenario document with the container (instance ``plant``) in place of ``chosen``;
    paths relative to ``folder``, where it is written."""
    doc = copy.deepcopy(scenario.document)
    here = scenario.path.parent

    def moved(path: str) -> str:
        return Path(os.path.relpath((here / path).resolve(), folder.resolve())).as_posix()

    fmus = {name: spec for name, spec in doc["fmus"].items() if name not in chosen}
    for name, spec in fmus.items():  # the FMU the scenario loaded (with --native, its native build)
        spec["path"] = moved(str(scenario.fmus[name].path))
    fmus[CONTAINER_INSTANCE] = {"path": fmu_path.name, "step": scenario.fmus[chosen[0]].step_ns / NS}
    doc["fmus"] = fmus
    if "order" in doc:
        doc["order"] = [n for n in scenario.order if n not in chosen[1:]]
        doc["order"][doc["order"].index(chosen[0])] = CONTAINER_INSTANCE
    connections = []
    for c in doc.get("connections", []):
        targets = c["to"] if isinstance(c["to"], list) else [c["to"]]
        outside = [_port(t, chosen) for t in targets
                   if not (c["from"].partition(".")[0] in chosen and t.partition(".")[0] in chosen)]
        if outside:
            connections.append({"from": _port(c["from"], chosen), "to": outside if len(outside) > 1 else outside[0]})
    doc["connections"] = connections
    doc["inputs"] = {_port(k, chosen): v for k, v in doc.get("inputs", {}).items()}
    for spec in doc["inputs"].values():
        if isinstance(spec, dict) and "csv" in spec:
            spec["csv"]["file"] = moved(spec["csv"]["file"])
    for event in doc.get("events", []):
        event["variable"] = _port(event["variable"], chosen)
    doc["roles"] = {role: (f"{CONTAINER_INSTANCE}.{name}" if name in chosen else name)
                    for role, name in scenario.roles.items()}
    output = doc.setdefault("output", {})
    if "csv" in output:  # (as loaded: with --native, its -native name)
        output["csv"] = moved(str(scenario.output.csv))[:-len(".csv")] + "-container.csv"
    output["variables"] = [_port(pattern, chosen) for pattern in output.get("variables", ["*"])]
    output.pop("figures", None)  # they name the instances' columns; draw them from the CSV (cosim plot)
    doc["name"] = f"{scenario.name}-container"
    return doc


def export_container(scenario: Scenario, out: Path, instances: Optional[Sequence[str]] = None,
                     note=lambda text: None) -> list[Path]:
    """``out/Plant.fmu`` (the container) and ``out/scenario.yaml`` (the scenario around it)."""
    chosen = chosen_instances(scenario, instances)
    fmu_path = Path(out) / "Plant.fmu"
    document = container_scenario(scenario, chosen, fmu_path, Path(out))  # (before the build: no half export)
    linked = {".".join(c.target) for c in internal_links(scenario, chosen)}
    dropped = sorted(linked & {".".join(column) for column in scenario.output.columns})
    if dropped:
        note(f"{', '.join(dropped)}: internal links of the container, not recorded in its run "
             f"(their values are their sources')")
    build_container(scenario, chosen, fmu_path)
    scenario_file = Path(out) / "scenario.yaml"
    write_atomically(scenario_file, lambda stream: stream.write(yaml.safe_dump(document, sort_keys=False)))
    return [fmu_path, scenario_file]
