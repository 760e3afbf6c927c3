"""Reading a scenario (or study, or sweep) file: safe YAML with YAML 1.2's numbers, alias
bombs refused, and the scenario's JSON schema (``scenario.schema.json``), whose errors are one
line each (``cosim.problems.schema_problem``)."""
from __future__ import annotations

import json
import re
from importlib import resources
from pathlib import Path

import yaml

from cosim.errors import InputError


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's numbers: ``1e-4`` and ``1E-4`` are floats.

    PyYAML follows YAML 1.1, whose float needs a dot (``1.0e-4``), so ``1e-4`` would be
    the string '1e-4'; an engineer writes it without one. The resolvers are copied, not
    shared, so PyYAML's own SafeLoader is left as it is.
    """


_Loader.yaml_implicit_resolvers = {first: list(resolvers)
                                   for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def read_document(path: Path) -> dict:
    """Parse a YAML file safely (no code executes); InputError naming the file otherwise."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the file ({exc})") from None
    try:
        document = yaml.load(text, Loader=_Loader)  # safe: no tag constructs an object
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{path}{where}: YAML syntax error: {problem}") from None
    except Exception as exc:  # a tagged scalar PyYAML cannot construct (!!timestamp x, 2001-13-45)
        raise InputError(f"{path}: YAML value error: {exc}") from None
    if not isinstance(document, dict):
        raise InputError(f"{path}: expected a mapping of scenario keys at the top level, "
                         f"got {type(document).__name__}")
    _check_aliases(document, path)
    return document


#: More values than a scenario needs (long tables belong in a csv signal): only alias
#: expansion ("billion laughs") gets there.
MAX_DOCUMENT_NODES = 1_000_000


def _check_aliases(document, path: Path) -> None:
    """Refuse a YAML alias that contains itself, or aliases that expand without bound."""
    count, stack = 0, [(document, ())]
    while stack:
        node, ancestors = stack.pop()
        count += 1
        if count > MAX_DOCUMENT_NODES:
            raise InputError(f"{path}: the document expands to more than {MAX_DOCUMENT_NODES:,} "
                             f"values (nested YAML aliases?)")
        children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
        for child in children:
            if isinstance(child, (dict, list)):
                if id(child) in ancestors or child is node:
                    raise InputError(f"{path}: a YAML alias refers to a value that contains it")
                stack.append((child, ancestors + (id(node),)))


def schema() -> dict:
    """The scenario schema (``scenario.schema.json``) as a dict."""
    return json.loads(resources.files("cosim.scenario").joinpath("scenario.schema.json").read_text())


def schema_errors(document: dict) -> list:
    """The scenario schema's ValidationErrors of ``document``, in the order of their key paths."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(schema())
    return sorted(validator.iter_errors(document), key=lambda e: (list(map(str, e.absolute_path)), e.validator))


def article(causality: str) -> str:
    """A causality as a phrase: \"an output\", \"a parameter\"."""
    return {"output": "an output", "input": "an input", "parameter": "a parameter",
            "local": "a local variable", "independent": "the independent variable",
            "calculatedParameter": "a calculated parameter"}.get(causality, causality)
