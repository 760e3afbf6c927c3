"""Export a scenario as an SSP 1.0 archive (System Structure and Parameterization, Modelica
Association): ``SystemStructure.ssd`` with the instances, their connections and parameter values,
the FMUs under ``resources/``, and the scenario's time-varying inputs travelling with it as a
signal-source FMU (``pythonfmu_src/SignalSource.py``, or with --native its C twin
``native/SignalSource.c``: then an archive of native FMUs has nothing of Python) whose step tables
are its parameters.

Written for the two SSP hosts tested (docs/third-party.md, "SSP"): Ecos and libcosim parse the
prefixes literally, so the file uses exactly ``ssd:``, ``ssc:``, ``ssv:`` and ``osp:``; every
connected variable has a connector with its type; the base step is libcosim's
``osp:FixedStepAlgorithm`` annotation and each instance's step an ``osp:StepSizeHint`` (Ecos takes
the base step from its caller). Parameters and constant inputs are one inline parameter set per
component, named ``initialValues`` (Ecos applies it when named: ``init(parameter_set=...)``;
libcosim applies a component's first set). Both hosts couple Jacobi-style, so the archive runs as
``cosim run --algorithm jacobi`` does.

A step input is its table; a ramp, table or CSV input is sampled at every step of its receiver,
where this master evaluates it. Events (override, bias, reset) have no SSP form: a scenario with
events is refused.
"""
from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path
from xml.etree.ElementTree import Element, SubElement, register_namespace, tostring

from cosim.fmu.fmu_build import SIGNAL_SOURCE, build
from cosim.errors import InputError
from cosim.scenario import signals
from cosim.scenario.model import NS, InputSignal, Scenario

NAMESPACES = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}
for _prefix, _uri in NAMESPACES.items():  # ElementTree writes these prefixes, which both hosts need
    register_namespace(_prefix, _uri)
PARAMETER_SET = "initialValues"
SOURCE = SIGNAL_SOURCE
SOURCE_OUTPUTS = 8  # SignalSource.OUTPUTS
MAX_TABLE_ROWS = 100_000


def _q(prefix: str, tag: str) -> str:
    return f"{{{NAMESPACES[prefix]}}}{tag}"


def _osp_annotation(parent: Element, tag: str, attributes: dict) -> Element:
    annotations = SubElement(parent, _q("ssd", "Annotations"))
    annotation = SubElement(annotations, _q("ssc", "Annotation"), {"type": "com.opensimulationplatform"})
    return SubElement(annotation, _q("osp", tag), attributes)


def _value(parent: Element, kind: str, value) -> None:
    text = str(bool(value)).lower() if kind == "Boolean" else str(int(value)) if kind == "Integer" else (
        value if kind == "String" else repr(float(value)))
    SubElement(parent, _q("ssv", kind), {"value": text})


def input_table(scenario: Scenario, s: InputSignal) -> str:
    """The step table "t0 v0; t1 v1; ..." that gives input ``s`` at every step of its receiver."""
    if isinstance(s.signal, signals.Steps):
        times = [scenario.start_time] + [t for t in s.signal.times if scenario.start_time < t < scenario.stop_time]
    else:
        step = scenario.fmus[s.target[0]].step_ns
        count = (scenario.stop_ns - scenario.start_ns) // step
        if count > MAX_TABLE_ROWS:
            raise InputError(f"{scenario.path}: inputs.{'.'.join(s.target)}: sampling this signal at every step "
                             f"gives {count} table rows (at most {MAX_TABLE_ROWS}); use steps, or a coarser step")
        times = [(scenario.start_ns + k * step) / NS for k in range(count)]
    return "; ".join(f"{t!r} {float(s.signal(t))!r}" for t in times)


def _component(system: Element, name: str, source: str, connectors: dict, parameters: dict, step: float) -> None:
    """One ssd:Component: its connectors {variable: (kind, type)} and parameter values {name: (type, value)}."""
    component = SubElement(system, _q("ssd", "Component"),
                           {"name": name, "type": "application/x-fmu-sharedlibrary", "source": source})
    listed = SubElement(component, _q("ssd", "Connectors"))
    for variable, (kind, type_) in connectors.items():
        SubElement(SubElement(listed, _q("ssd", "Connector"), {"name": variable, "kind": kind}), _q("ssc", type_))
    if parameters:
        binding = SubElement(SubElement(component, _q("ssd", "ParameterBindings")), _q("ssd", "ParameterBinding"))
        values = SubElement(binding, _q("ssd", "ParameterValues"))
        parameter_set = SubElement(values, _q("ssv", "ParameterSet"), {"version": "1.0", "name": PARAMETER_SET})
        listed = SubElement(parameter_set, _q("ssv", "Parameters"))
        for variable, (type_, value) in parameters.items():
            _value(SubElement(listed, _q("ssv", "Parameter"), {"name": variable}), type_, value)
    _osp_annotation(component, "StepSizeHint", {"value": repr(step)})


def varying_inputs(scenario: Scenario) -> list[InputSignal]:
    """The inputs the signal source carries: those not constant."""
    return [s for s in scenario.inputs if not isinstance(s.signal, signals.Constant)]


def system_structure(scenario: Scenario, sources: dict[str, str], source_name: str) -> Element:
    """The ssd document; ``sources``: {instance: FMU path in the archive}."""
    varying = varying_inputs(scenario)
    root = Element(_q("ssd", "SystemStructureDescription"), {"name": scenario.name, "version": "1.0"})
    system = SubElement(root, _q("ssd", "System"), {"name": scenario.name, "description": " ".join(scenario.description.split())})
    elements = SubElement(system, _q("ssd", "Elements"))
    feeds = [(f"y{k}", s.target) for k, s in enumerate(varying, start=1)]  # (source output, the input it drives)
    if varying:
        tables = {f"table_y{k}": ("String", input_table(scenario, s)) for k, s in enumerate(varying, start=1)}
        _component(elements, source_name, f"resources/{SOURCE}.fmu", {y: ("output", "Real") for y, _ in feeds},
                   {**tables, "eps": ("Real", scenario.base_ns / NS / 2)}, scenario.base_ns / NS)
    constants = {s.target: s.signal.value for s in scenario.inputs if isinstance(s.signal, signals.Constant)}
    for name in scenario.order:
        fmu = scenario.fmus[name]
        ends = [c.source for c in scenario.connections if c.source[0] == name]
        ends += [c.target for c in scenario.connections if c.target[0] == name] + [t for _, t in feeds if t[0] == name]
        connectors = {v: (fmu.variables[v].causality, fmu.variables[v].type) for _, v in ends}
        values = {v: (fmu.variables[v].type, value) for v, value in fmu.parameters.items()}
        values.update({v: (fmu.variables[v].type, value) for (inst, v), value in constants.items() if inst == name})
        _component(elements, name, sources[name], connectors, values, fmu.step_ns / NS)
    connections = SubElement(system, _q("ssd", "Connections"))
    links = [(c.source, c.target) for c in scenario.connections]
    links += [((source_name, output), target) for output, target in feeds]
    for (a, b), (c, d) in links:
        SubElement(connections, _q("ssd", "Connection"),
                   {"startElement": a, "startConnector": b, "endElement": c, "endConnector": d})
    experiment = SubElement(root, _q("ssd", "DefaultExperiment"),
                            {"startTime": repr(scenario.start_time), "stopTime": repr(scenario.stop_time)})
    algorithm = _osp_annotation(experiment, "Algorithm", {})
    SubElement(algorithm, _q("osp", "FixedStepAlgorithm"), {"baseStepSize": repr(scenario.base_ns / NS)})
    return root


def _archive_sources(scenario: Scenario) -> dict[str, tuple[Path, str]]:
    """{instance: (FMU file, resources/<file> in the archive)}; one copy of a file two instances share."""
    sources, taken = {}, {}
    for name in scenario.order:
        path = scenario.fmus[name].path.resolve()
        if path not in taken:
            stem = path.stem if path.stem not in {Path(p).stem for p in taken.values()} | {SOURCE} else f"{name}-{path.stem}"
            taken[path] = f"resources/{stem}.fmu"
        sources[name] = (path, taken[path])
    return sources


def _build_source(folder: Path, native: bool) -> tuple[Path, bool]:
    if native:
        from cosim.fmu.native_build import build_native

        return build_native(SOURCE, folder / "native")
    return build(SOURCE, folder)


def export_ssp(scenario: Scenario, out: Path, native_source: bool = False) -> Path:
    """``out/<scenario name>.ssp``, written whole or not at all; ``native_source``: the signal source's
    C build (it needs a C compiler, as every native build)."""
    if scenario.events:
        raise InputError(f"{scenario.path}: events: an SSP has no events (override, bias, reset); "
                         f"export without them, or use --format osp (libcosim's scenario carries them)")
    varying = varying_inputs(scenario)
    if len(varying) > SOURCE_OUTPUTS:
        raise InputError(f"{scenario.path}: inputs: {len(varying)} time-varying inputs; an SSP export carries "
                         f"at most {SOURCE_OUTPUTS} (the signal source's outputs)")
    source_name = next(n for n in ("signals", "signal_source", "cosim_signals") if n not in scenario.fmus)
    sources = _archive_sources(scenario)
    document = tostring(system_structure(scenario, {n: entry for n, (_, entry) in sources.items()}, source_name),
                        encoding="unicode")
    archive = Path(out) / f"{scenario.name}.ssp"
    archive.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=archive.parent) as folder:
        part = Path(folder) / archive.name
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as ssp:
            ssp.writestr("SystemStructure.ssd", '<?xml version="1.0" encoding="UTF-8"?>\n' + document + "\n")
            for path, entry in dict.fromkeys(sources.values()):  # (in the scenario's order, each file once)
                ssp.write(path, entry, compress_type=zipfile.ZIP_STORED)
            if varying:
                source, _ = _build_source(Path(folder), native_source)
                ssp.write(source, f"resources/{SOURCE}.fmu", compress_type=zipfile.ZIP_STORED)
        os.replace(part, archive)
    return archive
