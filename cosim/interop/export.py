"""Export a scenario for libcosim: OspSystemStructure.xml plus a libcosim scenario file.

The system structure holds the FMUs (sources relative to the export folder), their
steps as multiples of the base step, their parameters as initial values, constant
inputs as initial values, and the connections. Every input signal's value at
the start time becomes an initial value; its later changes become the scenario
file's events: a step signal is one ``override`` per step; a ramp, table or CSV
signal is sampled at every later step of the receiving FMU (an ``override`` each);
the scenario's own events (override, bias, reset) are copied. libcosim's
``fixedStep`` algorithm exchanges values after all simulators have stepped, which
is this master's Jacobi algorithm (docs/third-party.md).
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Optional, Sequence
from xml.dom import minidom
from xml.etree.ElementTree import Element, SubElement, tostring

import yaml

from cosim.scenario import signals
from cosim.errors import InputError
from cosim.scenario.model import NS, Scenario

OSP_NAMESPACE = "http://opensimulationplatform.com/MSMI/OSPSystemStructure"
MAX_SAMPLED_EVENTS = 100_000


def _value_element(parent: Element, kind: str, value) -> None:
    text = str(value).lower() if kind == "Boolean" else repr(int(value) if kind == "Integer" else float(value))
    SubElement(parent, kind, {"value": text})


def system_structure(scenario: Scenario, folder: Path) -> Element:
    root = Element("OspSystemStructure", {"xmlns": OSP_NAMESPACE, "version": "0.1"})
    SubElement(root, "StartTime").text = repr(scenario.start_time)
    SubElement(root, "BaseStepSize").text = repr(scenario.base_ns / NS)
    SubElement(root, "Algorithm").text = "fixedStep"
    simulators = SubElement(root, "Simulators")
    # every signal starts at its value at the start time (libcosim logs t = 0 before events)
    constants = {s.target: float(s.signal(scenario.start_time)) for s in scenario.inputs}
    for name in scenario.order:
        fmu = scenario.fmus[name]
        source = Path(os.path.relpath(fmu.path, folder)).as_posix()
        sim = SubElement(simulators, "Simulator", {"name": name, "source": source,
                                                   "stepSize": repr(fmu.step_ns / NS)})
        values = dict(fmu.parameters)
        values.update({var: v for (inst, var), v in constants.items() if inst == name})
        if values:
            initial = SubElement(sim, "InitialValues")
            for var, value in values.items():
                node = SubElement(initial, "InitialValue", {"variable": var})
                _value_element(node, fmu.variables[var].type, value)
    connections = SubElement(root, "Connections")
    for c in scenario.connections:
        conn = SubElement(connections, "VariableConnection")
        SubElement(conn, "Variable", {"simulator": c.source[0], "name": c.source[1]})
        SubElement(conn, "Variable", {"simulator": c.target[0], "name": c.target[1]})
    return root


def scenario_events(scenario: Scenario) -> dict:
    """libcosim's scenario document: the time-varying inputs and the events."""
    events = []
    for s in scenario.inputs:
        model, variable = s.target
        if isinstance(s.signal, signals.Constant):
            continue
        if isinstance(s.signal, signals.Steps):
            times = [t for t in s.signal.times if scenario.start_time < t <= scenario.stop_time]
        else:
            step = scenario.fmus[model].step_ns
            count = (scenario.stop_ns - scenario.start_ns) // step
            if count > MAX_SAMPLED_EVENTS:
                raise InputError(f"{scenario.path}: inputs.{model}.{variable}: sampling this signal at "
                                 f"every step of {model} gives {count} libcosim events (at most "
                                 f"{MAX_SAMPLED_EVENTS}); use steps, or a coarser step")
            times = [(scenario.start_ns + k * step) / NS for k in range(1, count)]
        for t in times:
            events.append({"time": t, "model": model, "variable": variable, "action": "override",
                           "value": float(s.signal(t))})
    for e in scenario.events:
        event = {"time": e.time, "model": e.target[0], "variable": e.target[1], "action": e.action}
        if e.action != "reset":
            event["value"] = e.value
        events.append(event)
    events.sort(key=lambda e: e["time"])
    return {"description": f"Time-varying inputs of {scenario.name} (exported by cosim)",
            "events": events, "end": scenario.stop_time}


def export_osp(scenario: Scenario, folder: Path) -> tuple[Path, Path]:
    """Write OspSystemStructure.xml and scenario.yaml into ``folder``."""
    folder = Path(folder).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    structure = folder / "OspSystemStructure.xml"
    text = minidom.parseString(tostring(system_structure(scenario, folder))).toprettyxml(indent="  ")
    structure.write_text(text)
    events = folder / "scenario.yaml"
    events.write_text(yaml.safe_dump(scenario_events(scenario), sort_keys=False))
    return structure, events


def _python_left(scenario: Scenario, native_source: bool, note: Callable[[str], None]) -> None:
    """Every FMU of the scenario native but the signal source Python (no --native): the one FMU of the
    archive that needs Python in the host, and how to leave it out."""
    from cosim.fmu.fmu_info import build_kind
    from cosim.interop.ssp import varying_inputs

    varying = [".".join(s.target) for s in varying_inputs(scenario)]
    if varying and not native_source and all(build_kind(f.model_description) != "Python"
                                             for f in scenario.fmus.values()):
        note(f"the archive's signal source (the time-varying {', '.join(varying)}) is the Python build, the one "
             f"FMU that needs Python in the host: --native packs its C build")


def export_scenario(scenario: Scenario, kind: str, out: Path, instances: Optional[Sequence[str]] = None,
                    note: Callable[[str], None] = lambda text: None, native: bool = False) -> list[Path]:
    """``cosim export``: ``kind`` "osp" (libcosim), "ssp" (an SSP 1.0 archive, cosim.interop.ssp) or
    "container" (``instances`` as one FMU, cosim.interop.container); ``note`` hears what the user
    should know; ``native`` (--native): the SSP's signal source is the C build. The files written."""
    if kind == "container":
        from cosim.interop.container import export_container

        return export_container(scenario, out, instances, note)
    if instances:
        raise InputError("--instances goes with --format container")
    if kind == "ssp":
        from cosim.interop.ssp import export_ssp

        written = [export_ssp(scenario, out, native_source=native)]
        _python_left(scenario, native, note)
        if scenario.algorithm != "jacobi":
            note("Ecos and libcosim couple Jacobi-style: compare with cosim run --algorithm jacobi")
        if len({f.step_ns for f in scenario.fmus.values()}) > 1 or scenario.start_ns:
            note("Ecos steps every component at its one step size from t = 0 (it ignores the archive's step "
                 "hints and start time): run this archive in libcosim")
        return written
    if instances:
        raise InputError("--instances goes with --format container")
    if scenario.algorithm != "jacobi":
        note(f"libcosim's fixedStep algorithm is Jacobi; this scenario runs {scenario.algorithm} here, "
             f"so expect step-sized differences")
    return export_osp(scenario, out)
