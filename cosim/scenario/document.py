"""Reading a scenario (or study, or sweep) file: safe YAML with YAML 1.2's numbers, alias
bombs refused, and the scenario's JSON schema (``scenario.schema.json``), whose errors are one
line each (``cosim.problems.schema_problem``)."""
from __future__ import annotations

import hashlib
import json
import re
from importlib import resources
from pathlib import Path

import yaml

from cosim.cache import read_entry, write_entry
from cosim.errors import InputError


#: PyYAML's safe loader on its C parser (libyaml) where PyYAML was built with it (a tenth of the
#: pure-Python loader's time a scenario), else the pure-Python one: the same documents either way
#: (tests/scenario/test_scenario_validation.py)
SAFE_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


class _Loader(SAFE_LOADER):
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


def document_kind(path: Path) -> str:
    """What a file for ``cosim run`` is, from its top-level keys: "sweep" (it names a
    ``scenario``), "study" (it has ``runs``) or "scenario"; read without the sweep package."""
    document = read_document(path)
    return "sweep" if "scenario" in document else "study" if "runs" in document else "scenario"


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
    """The scenario schema's ValidationErrors of ``document``, in the order of their key paths.

    A document the schema has accepted before (the same JSON, the same schema) is not checked
    again: its digest is kept in the cache folder (``cosim.cache``), so a rerun does not import
    jsonschema (a fifth of a short run's time)."""
    key = _accepted_key(document)
    if key is not None and read_entry(ACCEPTED, key) is not None:
        return []
    import jsonschema

    validator = jsonschema.Draft202012Validator(schema())
    errors = sorted(validator.iter_errors(document), key=lambda e: (list(map(str, e.absolute_path)), e.validator))
    if not errors and key is not None:
        write_entry(ACCEPTED, key, b"")
    return errors


def _string_keys(node) -> bool:
    if isinstance(node, dict):
        return all(isinstance(k, str) and _string_keys(v) for k, v in node.items())
    return all(_string_keys(v) for v in node) if isinstance(node, list) else True


ACCEPTED = "schema-accepted"  # the cache's folder of accepted documents' digests


def _accepted_key(document: dict):
    """The digest of the document's JSON and of the schema, or None for a document that is not
    plain JSON (a YAML date, a key that is not a string: the schema is asked each time)."""
    if not _string_keys(document):
        return None  # (JSON would write a key 1 as "1")
    try:
        text = json.dumps(document, sort_keys=True)
    except (TypeError, ValueError):
        return None
    schema_text = resources.files("cosim.scenario").joinpath("scenario.schema.json").read_bytes()
    return hashlib.sha256(schema_text + b"\0" + text.encode("utf-8")).hexdigest()


def article(causality: str) -> str:
    """A causality as a phrase: \"an output\", \"a parameter\"."""
    return {"output": "an output", "input": "an input", "parameter": "a parameter",
            "local": "a local variable", "independent": "the independent variable",
            "calculatedParameter": "a calculated parameter"}.get(causality, causality)
