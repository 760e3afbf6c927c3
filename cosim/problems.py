"""Turning what is wrong with a scenario into one line each, naming file and key."""
from __future__ import annotations

from typing import Iterable

from cosim.errors import InputError


class ScenarioError(InputError):
    """One or more problems with a scenario file; each is one line naming file and key."""

    def __init__(self, problems: list[str]):
        self.problems = [one_line(p) for p in problems]
        super().__init__("\n".join(self.problems))


def one_line(text: str) -> str:
    """``text`` with line breaks and other control characters escaped (a key may hold them)."""
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in text)


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """' (did you mean 'x'?)' for the closest candidate, or ''."""
    import difflib  # (only for a problem found: a run without one does without it)

    match = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean '{match[0]}'?)" if match else ""


def key_path(parts) -> str:
    """fmus.motor.step / connections[2].from from a jsonschema-style path."""
    text = ""
    for part in parts:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


def _describe(value) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


_TYPE_NAMES = {"number": "a number", "string": "a string", "boolean": "true or false",
               "object": "a mapping", "array": "a list", "integer": "an integer"}


def schema_problem(error) -> str:
    """One line for a jsonschema ValidationError, in the words of the scenario format."""
    where = key_path(error.absolute_path)
    kind = error.validator
    if kind == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        unexpected = sorted((k for k in error.instance if k not in allowed), key=str)
        key = unexpected[0]
        hint = did_you_mean(key, allowed) if allowed and isinstance(key, str) else ""
        known = f"; known keys: {', '.join(allowed)}" if allowed else ""
        shown = f"'{key}'" if isinstance(key, str) else f"{key!r} (keys are names)"
        return f"{where}: unknown key {shown}{hint}{known}"
    if kind == "required":
        missing = error.message.split("'")[1]
        return f"{where}: missing required key '{missing}'"
    if kind == "type":
        expected = error.validator_value
        expected = [expected] if isinstance(expected, str) else expected
        words = " or ".join(_TYPE_NAMES.get(t, t) for t in expected)
        return f"{where}: expected {words}, got {_describe(error.instance)}"
    if kind == "enum":
        options = ", ".join(repr(v) for v in error.validator_value)
        return f"{where}: expected one of {options}, got {_describe(error.instance)}"
    if kind in ("exclusiveMinimum", "minimum"):
        sign = ">" if kind == "exclusiveMinimum" else ">="
        return f"{where}: must be {sign} {error.validator_value}, got {_describe(error.instance)}"
    if kind == "pattern":
        return f"{where}: {_describe(error.instance)} is not a valid name (letters, digits, _)"
    if kind in ("minItems", "maxItems") and error.schema.get("prefixItems"):
        return f"{where}: expected a [time, value] pair, got {_describe(error.instance)}"
    if kind in ("minProperties", "maxProperties") and "steps" in error.schema.get("properties", {}):
        return (f"{where}: a signal has exactly one of value, steps, ramp, table, csv; "
                f"got {', '.join(map(str, error.instance)) or 'none'}")
    if kind == "minProperties":
        return f"{where}: must not be empty"
    if kind == "uniqueItems":
        return f"{where}: lists an entry twice"
    return f"{where}: {error.message}"
