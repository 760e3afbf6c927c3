"""Loading a scenario file: read it, check it in two passes, both before anything runs, and
collect every problem (not just the first). The JSON schema (``scenario.schema.json``) checks
structure, keys and types; resolution (``cosim.scenario.resolve``) then checks the scenario
against the FMUs' model descriptions. Each problem is one line: ``<file>: <key>: <what is
wrong>``. The format is documented in ``docs/scenario-format.md``.
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

from cosim.fmu.fmu_info import variables_of
from cosim.problems import ScenarioError, did_you_mean, schema_problem
from cosim.scenario.document import read_document, schema_errors
from cosim.scenario.model import FmuInstance, Overrides, Scenario
from cosim.scenario.resolve import Resolver


#: What a resolution step may raise when it meets a part of the document the schema refused
_MALFORMED = (KeyError, TypeError, AttributeError, ValueError, IndexError, ArithmeticError)
#: The top-level keys each resolution step reads: a step runs after schema problems only where
#: none of them has one (else its findings would be consequences of those, not problems of their own)
_STEP_READS = {
    "load_fmus": {"fmus"},
    "times": {"fmus", "start_time", "stop_time", "base_step"},
    "connections": {"fmus", "connections"},
    "inputs": {"fmus", "inputs"},
    "parameters": {"fmus"},
    "events": {"fmus", "events", "start_time", "stop_time", "base_step"},
    "output": {"fmus", "output", "start_time", "stop_time", "base_step"},
    "check_drivers": {"fmus", "connections", "inputs"},
    "order": {"fmus", "order", "algorithm", "connections"},
    "roles": {"fmus", "roles"},
}


def _later_problems(document: dict, path: Path, overrides: Overrides, build: bool, errors: list) -> list[str]:
    """After the schema's ``errors``, the problems the resolution still finds in the parts the
    schema accepted, so that every independent problem is reported at once: a step runs only
    where every key it reads passed the schema, and is left out where it meets a malformed part."""
    broken = {str(e.absolute_path[0]) if e.absolute_path else "" for e in errors}
    if "" in broken:  # a problem of the whole document (a missing required key, an unknown one)
        return []
    r = Resolver(document, path, overrides, build)

    def attempt(step: str, *args, default=None):
        if _STEP_READS[step] & broken:
            return default
        try:
            return getattr(r, step)(*args)
        except _MALFORMED:
            return default

    loaded = attempt("load_fmus", default={})
    times = attempt("times", loaded)
    connections = attempt("connections", loaded, default=[])
    inputs = attempt("inputs", loaded, default=[])
    attempt("parameters", loaded)
    if times is not None:
        attempt("events", loaded, times[0], times[1])
        attempt("output", loaded, times[2])
    attempt("check_drivers", connections, inputs, loaded)
    attempt("order", connections)
    attempt("roles", loaded)
    return r.problems


def load_scenario(path: Path, overrides: Optional[Overrides] = None, build: bool = True) -> Scenario:
    """Read, check and resolve a scenario; ScenarioError lists every problem found."""
    path = Path(path)
    overrides = overrides or Overrides()
    document = read_document(path)
    errors = schema_errors(document)
    if errors:
        problems = [f"{path}: {schema_problem(e)}" for e in errors]
        raise ScenarioError(problems + [p for p in _later_problems(document, path, overrides, build, errors)
                                        if p not in problems])
    r = Resolver(document, path, overrides, build)
    for name in overrides.steps:
        if name not in document["fmus"]:
            r.problems.append(f"--step {name}: unknown instance{did_you_mean(name, document['fmus'])}")
    loaded = r.load_fmus()
    start_ns, stop_ns, base_ns, steps = r.times(loaded)
    connections = r.connections(loaded)
    inputs = r.inputs(loaded)
    parameters = r.parameters(loaded)
    events = r.events(loaded, start_ns, stop_ns)
    r.check_drivers(connections, inputs, loaded, parameters)
    order = r.order(connections)
    output = r.output(loaded, base_ns)
    roles = r.roles(loaded)
    if r.problems:
        raise ScenarioError(r.problems)
    fmus = {name: FmuInstance(name, path_, steps[name], parameters[name], variables_of(md), md,
                              own_process=document["fmus"][name].get("process") == "own")
            for name, (path_, md) in loaded.items()}
    return Scenario(path=path, name=document.get("name", path.stem),
                    description=document.get("description", ""), start_ns=start_ns, stop_ns=stop_ns,
                    base_ns=base_ns, order=order,
                    algorithm=overrides.algorithm or document.get("algorithm", "gauss-seidel"),
                    fmus=fmus, connections=connections, inputs=inputs, events=events, output=output,
                    warnings=r.warnings, document=document, roles=roles, built=r.built)

