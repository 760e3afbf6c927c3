"""Studies: several scenario runs and figures comparing them (e.g. scenarios/paper.yaml).

A study file has ``runs`` (label: scenario file, or {scenario: file, set: {NAME: VALUE},
csv: file}: the scenario with values changed as ``--set`` does and its CSV elsewhere) and
``figures`` (each drawn with one line per run). Every run's own CSV, metadata and figures are written as a
scenario's; the study's figures go where its ``figures[].file`` say (relative to
the study file). With --native or --native-plant every file the study writes gains -native or
-native-plant (``_for_builds``).
"""
from __future__ import annotations

import copy
import json
import os
from pathlib import Path, PurePosixPath
from typing import Callable, Optional

from cosim.analysis.plotting import zoom_problems
from cosim.errors import InputError
from cosim.master.interrupts import StopSignals
from cosim.problems import ScenarioError, schema_problem

_FIGURE = {"$ref": "scenario.schema.json#/$defs/figure"}
STUDY_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "type": "object", "additionalProperties": False, "required": ["runs"],
    "properties": {
        "name": {"type": "string"}, "description": {"type": "string"},
        "runs": {"type": "object", "minProperties": 1, "additionalProperties": {"oneOf": [
            {"type": "string"},
            {"type": "object", "additionalProperties": False, "required": ["scenario"],
             "properties": {"scenario": {"type": "string"}, "set": {"type": "object"},
                            "csv": {"type": "string"}}}]}},
        "figures": {"type": "array", "items": {"type": "object"}},
        "report": {"type": "object", "additionalProperties": False, "required": ["kind", "folder"],
                   "properties": {"kind": {"enum": ["paper", "line-speed"]}, "folder": {"type": "string"},
                                  "without": {"type": "string"}, "with": {"type": "string"},
                                  "published": {"type": "string"}}},
    },
}


def is_study(path: Path) -> bool:
    from cosim.scenario.document import read_document

    return "runs" in read_document(Path(path))


def _load(path: Path) -> dict:
    import jsonschema

    from cosim.scenario.document import read_document, schema

    document = read_document(path)
    problems = [f"{path}: {schema_problem(e)}"
                for e in jsonschema.Draft202012Validator(STUDY_SCHEMA).iter_errors(document)]
    figure_schema = {"$schema": "https://json-schema.org/draft/2020-12/schema",
                     "$defs": schema()["$defs"], "$ref": "#/$defs/figure"}
    for k, fig in enumerate(document.get("figures", []) if isinstance(document.get("figures"), list) else []):
        errors = list(jsonschema.Draft202012Validator(figure_schema).iter_errors(fig))
        for e in errors:
            problems.append(f"{path}: figures[{k}]{'.' if e.absolute_path else ''}{schema_problem(e)}"
                            .replace("(top level)", "").replace("]: .", "]."))
        problems += [] if errors else [f"{path}: figures[{k}].{problem}" for problem in zoom_problems(fig)]
    if problems:
        raise ScenarioError(problems)
    return document


def _run_spec(path: Path, label: str, run, overrides):
    """(scenario file, overrides) of one of the study's runs: its own ``set`` and ``csv`` on top
    of the command line's."""
    from dataclasses import replace

    spec = run if isinstance(run, dict) else {"scenario": run}
    run_path = path.parent / spec["scenario"]
    if not run_path.is_file():
        raise InputError(f"{path}: runs.{label}: scenario file {spec['scenario']} not found")
    given = {name: json.dumps(value) for name, value in spec.get("set", {}).items()}
    csv = (path.parent / spec["csv"]).resolve() if "csv" in spec else None
    return run_path, replace(overrides, set={**overrides.set, **given}, out=csv)


def _for_builds(document: dict, suffix: str) -> dict:
    """The study with the name of every file it writes gaining ``suffix`` (--native, --native-plant:
    ``-native``, ``-native-plant``), so its runs on those builds keep the Python runs' results, figures
    and report as they are. (A run without its own csv gains it from the scenario's output, as ``cosim
    run`` of one scenario does.)"""
    if not suffix:
        return document
    document = copy.deepcopy(document)
    for run in document["runs"].values():
        if isinstance(run, dict) and "csv" in run:
            run["csv"] = _suffixed(run["csv"], suffix)
    for figure in document.get("figures", []):
        figure["file"] = _suffixed(figure["file"], suffix)
    if document.get("report"):
        document["report"]["folder"] = document["report"]["folder"].rstrip("/") + suffix
    return document


def _suffixed(name: str, suffix: str) -> str:
    path = PurePosixPath(name)
    return str(path.with_name(f"{path.stem}{suffix}{path.suffix}"))


def _check_runs(path: Path, document: dict, scenarios: dict) -> None:
    """Before anything runs: every run writes a CSV of its own, and the report names runs."""
    writers = {}
    for label, scenario in scenarios.items():
        csv = Path(scenario.output.csv).resolve()
        if csv in writers:
            raise InputError(f"{path}: runs.{writers[csv]} and runs.{label} would write the same CSV {csv}: "
                             f"give one of them a csv of its own (runs.{label}.csv)")
        writers[csv] = label
    report = document.get("report") or {}
    for key in ("without", "with", "published"):
        if (key != "published" or key in report) and report and report.get(key) not in scenarios:
            raise InputError(f"{path}: report.{key}: must name one of the runs ({', '.join(scenarios)}), "
                             f"got {report.get(key)!r}")


def validate_study(path: Path) -> list[list[str]]:
    from cosim.scenario.load import load_scenario
    from cosim.scenario.model import Overrides

    path = Path(path)
    document = _load(path)
    scenarios = {label: load_scenario(*_run_spec(path, label, run, Overrides()))
                 for label, run in document["runs"].items()}
    _check_runs(path, document, scenarios)
    return [scenario.warnings for scenario in scenarios.values()]


def run_study(path: Path, overrides, force: bool, progress: Optional[bool], timeout: Optional[float],
              echo: Callable[[str], None], warn: Callable[[list], None], profile: bool = False) -> bool:
    """Run every scenario of the study, then draw its figures; True if all completed."""
    from cosim.analysis.plotting import draw
    from cosim.scenario.load import load_scenario

    path = Path(path)
    document = _for_builds(_load(path), overrides.build_suffix)
    if overrides.out is not None:
        raise InputError("--out names one CSV; a study writes one per run (set output.csv in its scenarios)")
    scenarios = {}
    for label, run in document["runs"].items():  # check everything before running anything
        scenarios[label] = load_scenario(*_run_spec(path, label, run, overrides))
        warn(scenarios[label].warnings)
    _check_runs(path, document, scenarios)
    before = {label: _digest(scenario.output.csv) for label, scenario in scenarios.items()}
    # a signal between the runs, or while the figures and report are written, only flags a stop
    with StopSignals() as signals:
        frames = _run_each(scenarios, signals, force, progress, timeout, echo, profile)
        if len(frames) < len(scenarios):
            changed = [label for label in frames if _digest(scenarios[label].output.csv) != before[label]]
            if changed:  # the study's figures and report describe these runs' earlier results
                _withdraw_outputs(path, document, changed, [label for label in scenarios if label not in frames],
                                  echo)
            return False
        for spec in document.get("figures", []):
            roles = next(iter(scenarios.values())).roles
            echo(f"  figure {draw(frames, spec, (path.parent / spec['file']).resolve(), roles)}")
        report = document.get("report")
        if report:
            _write_report(path, report, frames, scenarios, echo)
    return True


def _run_each(scenarios: dict, signals: StopSignals, force, progress, timeout, echo, profile) -> dict:
    """Run the study's scenarios in turn until one is interrupted: label -> table of each that completed."""
    import click
    import pandas as pd

    from cosim.master.run import run_scenario
    from cosim.master.summary import print_run_summary

    frames = {}
    for label, scenario in scenarios.items():
        if signals.received:
            click.echo(f"cosim: error: study interrupted ({signals.received}) before run {label!r}", err=True)
            break
        echo(f"run {label!r}:")
        summary = run_scenario(scenario.path, force=force, progress=progress, timeout=timeout,
                               scenario=scenario)
        print_run_summary(summary, echo, profile=profile)
        if summary.status.completed:
            frames[label] = pd.read_csv(summary.csv)
        elif summary.status.status == "interrupted":
            break  # the user asked to stop: start no further run
    return frames


def _digest(csv: Path) -> Optional[str]:
    from cosim.fmu.fmu_info import file_sha256

    return file_sha256(csv) if Path(csv).is_file() else None


def _withdraw_outputs(path: Path, document: dict, changed: list[str], missing: list[str], echo) -> None:
    """A study that did not complete, where runs that completed now ``changed`` their CSVs,
    removes its figures and report, which describe their earlier results, and leaves in
    report.md why."""
    from cosim.analysis.csvio import write_atomically

    figures = [(path.parent / spec["file"]).resolve() for spec in document.get("figures", [])]
    report = document.get("report")
    note = (path.parent / report["folder"]).resolve() / "report.md" if report else None
    stale_report = note is not None and note.is_file()
    if stale_report:
        figures += [note.parent / name for name in _report_figures(note.read_text())]
    removed = [f for f in figures if f.is_file()]
    for figure in removed:
        figure.unlink()
    if stale_report:
        text = (f"# No report: the study did not complete\n\n`cosim run {path.name}`: the runs "
                f"{_labels(changed)} completed with new results, the runs {_labels(missing)} did "
                f"not (their last complete results, if any, are as they were; the rows of a run that stopped "
                f"are in its `.partial.csv`). The report and figures of the earlier results no longer matched "
                f"and were removed: run the study again for them.\n")
        write_atomically(note, lambda stream: stream.write(text))
    echo(f"  study incomplete: removed {len(removed)} figure(s){' and the report' if stale_report else ''} "
         f"of earlier results, which no longer match the runs that completed ({_labels(changed)})")


def _labels(labels: list[str]) -> str:
    return ", ".join(repr(label) for label in labels)


def _report_figures(markdown: str) -> list[str]:
    """The figure files a report shows (its ``![name](file)`` lines)."""
    import re

    names = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", markdown)
    return [name for name in names if Path(name).name == name and name.endswith(".png")]  # its own folder's


def _write_report(path: Path, report: dict, frames: dict, scenarios: dict, echo) -> None:
    """The study's report (``report.kind``) from its runs' tables, in role names."""
    from cosim.analysis import line_speed_report, paper_report
    from cosim.analysis.roles import role_view

    in_roles = {label: role_view(frame, scenarios[label].roles) for label, frame in frames.items()}
    folder = (path.parent / report["folder"]).resolve()
    if report["kind"] == "line-speed":
        from cosim.sweep.rig_parameters import rig_parameters

        scenario = scenarios[report["with"]]
        name = scenario.roles.get("rig", "rig")
        document = copy.deepcopy(scenario.document)
        if name in scenario.fmus:  # the FMU the run loaded (its native build with --native)
            document["fmus"][name]["path"] = str(scenario.fmus[name].path)
        rig = rig_parameters(document, name, Path(scenario.path).parent)
        if isinstance(rig, str):
            raise InputError(f"{path}: report: {rig}")
        written = line_speed_report.write(in_roles[report["without"]], in_roles[report["with"]], folder, rig)
    else:
        sources = tuple(os.path.relpath(scenarios[report[key]].output.csv, folder) for key in ("without", "with"))
        written = paper_report.write(in_roles[report["without"]], in_roles[report["with"]], folder,
                                     in_roles.get(report.get("published")), sources)
    echo(f"  report {written}")
