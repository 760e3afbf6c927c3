"""What an FMU file declares: its variables (for the master and for `cosim info`, as a table)
and its digest."""
from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import os
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

from cosim.cache import read_entry, write_entry
from cosim.errors import InputError


@dataclass(frozen=True)
class Variable:
    """What the master needs to know of one model variable."""

    name: str
    value_reference: int
    type: str  # Real, Integer, Boolean, String (FMI 2.0's names: an FMI 3.0 Float64 is Real, ``KINDS``)
    causality: str
    variability: str
    unit: str
    start: object
    description: str
    fmi_type: str = ""  # the type as the FMU's FMI version names it (Real, Enumeration; Float64, UInt8, ...)


#: The generationTool of the project's native (C) builds (``native_build``)
NATIVE_GENERATION_TOOL = "readhesion-cosim native (C), cosim build --native"


def build_kind(model_description) -> str:
    """What an FMU is built as, for the run summary: Python (pythonfmu), native (C) (the project's
    C twins) or, for any other FMU, the tool its modelDescription names."""
    tool = model_description.generationTool or ""
    if tool.startswith("PythonFMU"):
        return "Python"
    if tool.startswith(NATIVE_GENERATION_TOOL):  # (" --fmi3" after it: the FMI 3.0 build)
        return "native (C)"
    return tool or "unnamed tool"


def variables_of(model_description) -> dict[str, Variable]:
    """name: Variable of a model description (fmpy's, or ModelFacts: made once, shared; read only)."""
    if isinstance(model_description, ModelFacts):
        return model_description.variables
    return _variables(model_description)


#: The FMI 2.0 kind of each type name an FMU may give (FMI 2.0, 2.2.7; FMI 3.0, 2.4.7): what the
#: scenario's checks and connections go by, so that an FMI 3.0 Float64 connects to an FMI 2.0 Real
KINDS = {"Real": "Real", "Integer": "Integer", "Enumeration": "Integer", "Boolean": "Boolean", "String": "String",
         "Float64": "Real", "Float32": "Real", **{f"{s}Int{n}": "Integer" for s in ("", "U") for n in (8, 16, 32, 64)}}


def _variables(model_description) -> dict[str, Variable]:
    return {v.name: Variable(v.name, v.valueReference, KINDS.get(v.type, v.type), v.causality, v.variability,
                             v.unit or "", v.start, v.description or "", v.type)
            for v in model_description.modelVariables}


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file (an FMU's identity in a run's metadata and a sweep's plan), read
    once a process while the file's size and modification time stay the same."""
    status = os.stat(path)
    return _sha256(str(Path(path).resolve()), status.st_size, status.st_mtime_ns)


@functools.lru_cache(maxsize=256)
def _sha256(path: str, size: int, mtime_ns: int) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# ---- what a run reads of a model description, kept per FMU file ------------------------
@dataclass(frozen=True)
class VariableRef:
    """A variable an initial unknown is, or depends on."""

    name: str
    causality: str


@dataclass(frozen=True)
class CoSimulationFacts:
    modelIdentifier: str


@dataclass(frozen=True)
class VariableFacts:
    name: str
    valueReference: int
    type: str
    causality: str
    variability: str
    unit: Optional[str]
    start: object
    description: Optional[str]


@dataclass(frozen=True)
class UnknownFacts:
    variable: VariableRef
    dependencies: Optional[tuple]  # of VariableRef (None: not stated, FMI 2.0 2.2.8)


@dataclass(frozen=True)
class ModelFacts:
    """The part of an FMU's model description that the scenario's checks and the master read,
    under fmpy's attribute names (so either stands for the other there); made from fmpy's
    reading once per FMU file and kept in the cache folder by the file's SHA-256
    (``model_facts``)."""

    fmiVersion: str
    guid: str
    version: Optional[str]
    modelName: str
    description: Optional[str]
    coSimulation: Optional[CoSimulationFacts]
    modelVariables: tuple
    initialUnknowns: tuple
    generationTool: Optional[str] = None  # (the run summary's build kind: build_kind)

    @functools.cached_property
    def variables(self) -> dict[str, Variable]:
        return _variables(self)

    @classmethod
    def of(cls, md) -> "ModelFacts":
        """From fmpy's ``ModelDescription``."""
        variables = tuple(VariableFacts(v.name, v.valueReference, v.type, v.causality, v.variability, v.unit,
                                        v.start, v.description) for v in md.modelVariables)
        unknowns = tuple(UnknownFacts(_ref(u.variable), None if u.dependencies is None else
                                      tuple(_ref(d) for d in u.dependencies)) for u in md.initialUnknowns)
        co_simulation = CoSimulationFacts(md.coSimulation.modelIdentifier) if md.coSimulation else None
        return cls(md.fmiVersion, md.guid, md.version, md.modelName, md.description, co_simulation, variables,
                   unknowns, md.generationTool)

    def to_json(self) -> bytes:
        return json.dumps({"format": FACTS_FORMAT, **dataclasses.asdict(self)}).encode("utf-8")

    @classmethod
    def from_json(cls, text: bytes) -> Optional["ModelFacts"]:
        """The facts of ``to_json``, or None for another format (a cache entry of another version)."""
        data = json.loads(text)
        if data.pop("format", None) != FACTS_FORMAT:
            return None
        co = data.pop("coSimulation")
        return cls(**{**data, "coSimulation": CoSimulationFacts(**co) if co else None,
                      "modelVariables": tuple(VariableFacts(**v) for v in data["modelVariables"]),
                      "initialUnknowns": tuple(UnknownFacts(VariableRef(**u["variable"]),
                                                            None if u["dependencies"] is None
                                                            else tuple(VariableRef(**d) for d in u["dependencies"]))
                                               for u in data["initialUnknowns"])})


def _ref(variable) -> VariableRef:
    return VariableRef(variable.name, variable.causality)


FACTS_FORMAT = 2  # (a change of ModelFacts' fields changes it: 2 added generationTool)
FACTS_KIND = "model-description"  # the cache's folder of ModelFacts


def model_facts(path: Path) -> ModelFacts:
    """The ModelFacts of the FMU file at ``path``: from the cache folder when this file (by its
    SHA-256) was read before, else read with fmpy (which raises on a malformed description) and
    kept. fmpy, and numpy with it, is imported only here, only for a file not read before."""
    key = file_sha256(path)
    kept = read_entry(FACTS_KIND, key)
    if kept is not None:
        try:
            facts = ModelFacts.from_json(kept)
        except (ValueError, TypeError, KeyError, AttributeError):  # a damaged entry: read the file again
            facts = None
        if facts is not None:
            return facts
    from fmpy import read_model_description

    facts = ModelFacts.of(read_model_description(str(path), validate=False))
    write_entry(FACTS_KIND, key, facts.to_json())
    return facts


def _read(path: Path):
    from fmpy import read_model_description

    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: file not found")
    try:
        md = read_model_description(str(path), validate=False)
    except (zipfile.BadZipFile, KeyError):
        raise InputError(f"{path}: not an FMU (not a zip archive with a modelDescription.xml)") from None
    except Exception as exc:
        raise InputError(f"{path}: unreadable modelDescription.xml ({exc})") from None
    return md


def describe(path: Path) -> str:
    """A plain-text table of the FMU's variables."""
    md = _read(path)
    kinds = [k for k, v in (("co-simulation", md.coSimulation), ("model exchange", md.modelExchange)) if v]
    lines = [f"{md.modelName}  (FMI {md.fmiVersion}, {', '.join(kinds)}; version {md.version or '-'})"]
    if md.description:
        lines.append(md.description)
    rows = [("name", "causality", "variability", "type", "unit", "start", "description")]
    for v in md.modelVariables:
        start = "" if v.start is None else str(v.start)
        rows.append((v.name, v.causality, v.variability, v.type, v.unit or "", start, v.description or ""))
    widths = [max(len(r[i]) for r in rows) for i in range(6)]
    for r in rows:
        lines.append("  ".join(c.ljust(w) for c, w in zip(r[:6], widths)) + "  " + r[6])
    return "\n".join(lines)


def markdown_table(path: Path) -> str:
    """The FMU's variables as a Markdown table (docs/fmus.md is made of these)."""
    md = _read(path)
    lines = [f"### {md.modelName}", "",
             "| name | causality | type | unit | start | description |", "|---|---|---|---|---|---|"]
    for v in md.modelVariables:
        start = "" if v.start is None else (f"{float(v.start):.6g}" if v.type == "Real" else str(v.start))
        lines.append(f"| `{v.name}` | {v.causality} | {v.type} | {v.unit or ''} | {start} | {v.description} |")
    return "\n".join(lines) + "\n"
