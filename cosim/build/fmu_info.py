"""What an FMU file declares: its variables (for the master and for `cosim info`, as a table)
and its digest."""
from __future__ import annotations

import hashlib
import zipfile
from dataclasses import dataclass
from pathlib import Path

from cosim.errors import InputError


@dataclass(frozen=True)
class Variable:
    """What the master needs to know of one model variable."""

    name: str
    value_reference: int
    type: str  # Real, Integer, Boolean, String
    causality: str
    variability: str
    unit: str
    start: object
    description: str


def variables_of(model_description) -> dict[str, Variable]:
    return {v.name: Variable(v.name, v.valueReference, v.type, v.causality, v.variability,
                             v.unit or "", v.start, v.description or "")
            for v in model_description.modelVariables}


def file_sha256(path: Path) -> str:
    """The SHA-256 of a file (an FMU's identity in a run's metadata and a sweep's plan)."""
    h = hashlib.sha256()
    with open(path, "rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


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
