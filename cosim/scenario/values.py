"""Values a scenario file or the command line gives to an FMU variable: text parsed, and the
value checked against the variable's FMI type."""
from __future__ import annotations

from cosim.fmu.fmu_info import Variable


def parse_value(text: str):
    """Command-line text as true/false or a number (ValueError if neither)."""
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    return float(text)


def type_problem(var: Variable, value) -> str:
    """Why ``value`` cannot be given to ``var`` (its FMI type), or \"\" if it can."""
    if var.type == "Boolean" and not isinstance(value, bool):
        return f"{var.name} is Boolean: expected true or false, got {value!r}"
    if var.type in ("Real", "Integer") and (isinstance(value, bool) or not isinstance(value, (int, float))):
        return f"{var.name} is {var.type}: expected a number, got {value!r}"
    if var.type == "Integer" and not float(value).is_integer():
        return f"{var.name} is Integer: expected a whole number, got {value!r}"
    if var.type == "String" and not isinstance(value, str):
        return f"{var.name} is String: expected text, got {value!r}"
    return ""


def parse_override(text, where: str, problems: list[str]):
    """A --set value (text) as a number or true/false; if neither, None and a problem appended to
    ``problems`` (the one line about it: the caller skips the value)."""
    if not isinstance(text, str):
        return text
    try:
        return parse_value(text)
    except ValueError:
        problems.append(f"{where}: expected a number or true/false, got {text!r}")
        return None
