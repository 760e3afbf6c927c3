"""What a sweep varies: a name (``instance.variable``, or a path to a value in the scenario
document such as ``inputs.controller.omega_ref.steps[1][1]``) resolved against the scenario and
its FMUs into where its value goes in a case's document, or the one-line problem with it."""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Optional

from cosim.problems import did_you_mean, key_path
from cosim.scenario.document import article, schema as scenario_schema
from cosim.scenario.model import Scenario


@dataclass(frozen=True)
class Varied:
    """One varied name, and where its value goes in a case's scenario document."""

    name: str
    keys: tuple  # the path in the scenario document; mappings on the way are created
    unit: str  # of the FMU variable, for axis labels; "" for a document path


def _resolve(name: str, scenario: Scenario, any_value: bool = False) -> Varied | str:
    """What ``name`` varies in ``scenario``, or the problem with it (``any_value``: for a named
    case, as ``_document_value``)."""
    first = re.split(r"[.\[]", name, maxsplit=1)[0]
    if first in scenario_schema()["properties"]:
        return _document_value(name, scenario, any_value)
    instance, dot, variable = name.partition(".")
    if not dot or not variable:
        keys = scenario_schema()["properties"]
        return (f"{name!r} must be instance.variable or a path in the scenario document "
                f"(starting with one of {', '.join(keys)}){did_you_mean(first, keys)}")
    if instance not in scenario.fmus:
        return f"unknown instance {instance!r}{did_you_mean(instance, scenario.fmus)}"
    variables = scenario.fmus[instance].variables
    if variable not in variables:
        return f"{instance} has no variable {variable!r}{did_you_mean(variable, variables)}"
    var = variables[variable]
    if var.causality == "parameter":
        return Varied(name, ("fmus", instance, "parameters", variable), var.unit)
    if var.causality == "input":
        return Varied(name, ("inputs", name), var.unit)
    return f"{name} is {article(var.causality)}: only parameters and inputs can be varied"


def _document_value(name: str, scenario: Scenario, any_value: bool = False) -> Varied | str:
    """A path such as ``inputs.controller.omega_ref.steps[1][1]`` to an existing number or
    true/false; a mapping key may hold dots (``controller.omega_ref``): the longest key that
    matches is taken. With ``any_value`` (a named case's value) the path may lead to any value,
    and its last key may be one the scenario does not have yet, in a mapping it has
    (``fmus.controller.process``): the rest of the name is that key."""
    node, rest, keys = scenario.document, name, []
    while rest:
        index = re.match(r"\[(\d+)\]", rest)
        if index:
            if not isinstance(node, list) or int(index.group(1)) >= len(node):
                size = f"a list of {len(node)}" if isinstance(node, list) else "not a list"
                return f"{key_path(keys)} is {size}: there is no {index.group(0)}"
            key, rest = int(index.group(1)), rest[index.end():]
        else:
            rest = rest[1:] if keys and rest.startswith(".") else rest
            if not isinstance(node, dict):
                return f"{key_path(keys)} is not a mapping: there is no key {rest!r}"
            matches = [k for k in node if isinstance(k, str) and re.match(re.escape(k) + r"(?=$|[.\[])", rest)]
            if not matches and any_value and "[" not in rest:
                problem = _new_key_problem(keys, rest, scenario)
                if problem:
                    return problem
                keys.append(rest)
                break
            if not matches:
                where = f"{key_path(keys)} in the scenario" if keys else "the scenario"
                return (f"{where} has no key that {rest!r} starts with"
                        f"{did_you_mean(rest.split('[')[0], [str(k) for k in node])}")
            key = max(matches, key=len)
            rest = rest[len(key):]
        keys.append(key)
        node = node[key]
    if keys[0] == "output":
        return "the sweep sets the output of its cases; output cannot be varied"
    if not any_value and not isinstance(node, (bool, int, float)):
        return f"{name} is {type(node).__name__}, not a number or true/false: name one value"
    return Varied(name, tuple(keys), "")


def _new_key_problem(keys: list, key: str, scenario: Scenario) -> Optional[str]:
    """Why ``key`` cannot be added to the mapping at ``keys`` of the scenario document (None if
    it can): a key the scenario format does not have there, or an input or parameter that its
    FMU does not have."""
    if keys == ["inputs"]:
        target = key
    elif len(keys) == 3 and keys[0] == "fmus" and keys[2] == "parameters":
        target = f"{keys[1]}.{key}"
    else:
        known = _schema_node(keys).get("properties")
        if known is None or key in known:  # a mapping of names (fmus), or a key of the format
            return None
        return (f"{key_path(keys) if keys else 'a scenario'} has no key {key!r}{did_you_mean(key, known)}; "
                f"known keys: {', '.join(known)}")
    resolved = _resolve(target, scenario)
    return resolved if isinstance(resolved, str) else None


def _schema_node(keys: list) -> dict:
    """The scenario schema's node for the value at ``keys`` (mapping keys and list indices)."""
    schema = scenario_schema()

    def followed(node):
        while isinstance(node, dict) and "$ref" in node:
            node = schema["$defs"][node["$ref"].rsplit("/", 1)[-1]]
        return node if isinstance(node, dict) else {}

    node = schema
    for key in keys:
        node = followed(node)
        node = node.get("items") if isinstance(key, int) else (
            node.get("properties", {}).get(key) or node.get("additionalProperties"))
    return followed(node)


def checked(name: str, scenario: Scenario, taken: dict[str, Varied], any_value: bool = False) -> Varied | str:
    """What ``name`` varies (``_resolve``), or the problem with it; a name that sets a value another name in ``taken`` sets, or contains or
    is inside such a value, is a problem."""
    resolved = _resolve(name, scenario, any_value)
    if isinstance(resolved, str):
        return resolved
    for other in taken.values():
        shorter = min(len(other.keys), len(resolved.keys))
        if other.keys == resolved.keys:
            return f"sets the same value as {other.name}"
        if other.keys[:shorter] == resolved.keys[:shorter]:
            return f"overlaps {other.name}: one sets a value inside the other"
    return resolved
