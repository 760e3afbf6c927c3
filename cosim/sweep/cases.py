"""A sweep's cases: each a folder ``<output>/cases/<id>/`` with its own scenario document
(``scenario.yaml``: the sweep's scenario with the case's values written in, standalone), its plan
(``case.json``: id, the case's name if it has one, values and the hash of its inputs) and, once
run, its result. A case whose document the scenario loader rejects is an invalid value of that
case, not of the sweep: it fails alone (``prepare_cases``). The sweep file that makes the cases is
``cosim.sweep.sweep_file``; the oracle's cases of a campaign, ``cosim.sweep.oracle``.
"""
from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Optional

import yaml

from traction_physics.parameters import ParameterError

from cosim.errors import InputError
from cosim.problems import ScenarioError
from cosim.scenario.load import load_scenario
from cosim.scenario.model import Scenario

CASE_DOCUMENT = "scenario.yaml"
CASE_PLAN = "case.json"
CASE_CSV = "result.csv"
CASE_NAME = "case_name"  # a named case's name: a key of case.json, a column of the summary



@dataclass(frozen=True)
class Case:
    index: int
    id: str
    values: dict[str, Any]
    folder: Path
    document: dict
    input_hash: str
    name: Optional[str] = None  # of a named case (cases:)
    oracle_lag: Optional[int] = None  # of a case run by the oracle (scorecard.oracle; cosim.sweep.oracle)

    @property
    def scenario_file(self) -> Path:
        return self.folder / CASE_DOCUMENT

    @property
    def csv(self) -> Path:
        return self.folder / CASE_CSV

    @property
    def plan(self) -> dict:
        named = {} if self.name is None else {CASE_NAME: self.name}
        oracle = {} if self.oracle_lag is None else {"oracle_lag": self.oracle_lag}
        return {"case": self.id, "index": self.index, **named, **oracle, "values": self.values,
                "input_hash": self.input_hash}


def canonical(data) -> bytes:
    return json.dumps(data, sort_keys=True, separators=(",", ":"), default=str).encode()


def case_id(index: int, values: dict, name: Optional[str] = None) -> str:
    """Stable across reruns: the case's place and a short hash of its values (and name)."""
    named = values if name is None else {CASE_NAME: name, "values": values}
    return f"{index:04d}-{hashlib.sha256(canonical(named)).hexdigest()[:8]}"


def base_document(scenario: Scenario) -> dict:
    """The scenario's document made standalone for a case folder: FMU and CSV-signal paths
    absolute, no ``build`` (the sweep built the FMUs once; a case only reads them), the result
    ``result.csv`` beside the document."""
    document = copy.deepcopy(scenario.document)
    for name, spec in document["fmus"].items():
        spec["path"] = str(scenario.fmus[name].path)
        spec.pop("build", None)
    for signal in document.get("inputs", {}).values():
        if isinstance(signal, dict) and "csv" in signal:
            signal["csv"]["file"] = str((scenario.path.parent / signal["csv"]["file"]).resolve())
    document.setdefault("output", {})["csv"] = CASE_CSV
    return document


def with_values(document: dict, values: dict, varied: dict) -> dict:
    """``document`` with each value written where its ``Varied`` (``varied[name].keys``) puts it."""
    document = copy.deepcopy(document)
    for name, value in values.items():
        node = document
        *parents, last = varied[name].keys
        for key in parents:
            node = node.setdefault(key, {}) if isinstance(node, dict) else node[key]
        node[last] = copy.deepcopy(value)
    return document


# ---- case folders ----------------------------------------------------------------

def write_if_changed(path: Path, text: str) -> None:
    """Rewrite only a changed file, so an unchanged case keeps its folder as it was."""
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def prepare_cases(cases: list[Case]) -> dict[str, str]:
    """Write every case's folder and load its scenario; returns case id -> why it is invalid."""
    invalid = {}
    for case in cases:
        case.folder.mkdir(parents=True, exist_ok=True)
        write_if_changed(case.scenario_file, yaml.safe_dump(case.document, sort_keys=False))
        write_if_changed(case.folder / CASE_PLAN, json.dumps(case.plan, indent=2) + "\n")
        try:
            load_scenario(case.scenario_file, build=False)
        except ScenarioError as exc:
            invalid[case.id] = "; ".join(p.removeprefix(f"{case.scenario_file}: ") for p in exc.problems)
        except (InputError, ParameterError) as exc:
            invalid[case.id] = str(exc)
    return invalid
