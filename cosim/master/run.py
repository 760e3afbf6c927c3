"""Running a scenario end to end: load, check, instantiate, run, record, clean up.

``run_scenario`` never leaves an FMU instantiated, a temporary folder behind
or a result that looks complete when it is not, and never replaces the last
complete result with an incomplete one: the CSV and its metadata are finalised
on every path (see ``results``), the metadata says how the run ended, and a run
that did not complete writes ``<name>.partial.csv`` beside the earlier result.
"""
from __future__ import annotations

import dataclasses
import shutil
import sys
import tempfile
import time as wallclock
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

from cosim import __version__
from cosim.errors import RunError
from cosim.master.execution import Execution, RunStatus
from cosim.fmu.fmu_build import built_digest
from cosim.fmu.fmu_info import file_sha256
from cosim.master.interrupts import StopSignals
from cosim.analysis.csvio import metadata_path, partial_path, write_json_atomically
from cosim.analysis.phase_peaks import PHASE_COLUMNS, PhasePeaks
from cosim.analysis.roles import as_read
from cosim.master.progress import progress_for
from cosim.master.results import CsvRecorder, check_output_target, package_versions
from cosim.scenario.model import NS, Overrides, Scenario
from cosim.scenario.load import load_scenario
from cosim.master.fmi2 import extract
from cosim.master.simulator import close_all
from cosim.master.simulators import simulator_for
from cosim.master.slave import Slave
from cosim.master.step_loop import StopRequested


@dataclass
class RunSummary:
    scenario: Scenario
    csv: Path
    metadata: Path
    status: RunStatus
    figures: list[Path] = field(default_factory=list)
    phase_lines: Optional[list[str]] = None  # the key figures per friction phase, kept as the rows came

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second of the run loop."""
        simulated = self.status.time_reached - self.scenario.start_time
        return simulated / self.status.wall_time if self.status.wall_time > 0 else float("inf")


def _metadata(facts: dict, status: str, extra: Optional[dict] = None) -> dict:
    """The run's metadata: the facts of its scenario, FMUs and packages (``_facts``, gathered
    once a run), its status and ``extra``."""
    return {"status": status, "completed": status == "completed", **facts, **(extra or {})}


def _facts(scenario: Scenario) -> dict:
    return {
        "scenario": {"path": str(scenario.path.resolve()), "name": scenario.name,
                     "document": scenario.document},
        "start_time": scenario.start_time,
        "stop_time": scenario.stop_time,
        "base_step": scenario.base_ns / NS,
        "algorithm": scenario.algorithm,
        "order": scenario.order,
        "fmus": {name: {"path": str(f.path), "sha256": file_sha256(f.path),
                        "model_version": f.model_description.version,
                        "source_hash": built_digest(f.path), "step": f.step_ns / NS,
                        "parameters": f.parameters}
                 for name, f in scenario.fmus.items()},
        "output_interval": scenario.output.interval_ns / NS,
        "columns": ["time", *(".".join(c) for c in scenario.output.columns)],
        "roles": scenario.roles,
        "versions": {"cosim": __version__, **package_versions()},
        "warnings": scenario.warnings,
    }


def run_scenario(path: Path, overrides: Optional[Overrides] = None, force: bool = False,
                 progress: Optional[bool] = None, timeout: Optional[float] = None,
                 scenario: Optional[Scenario] = None) -> RunSummary:
    """Run one scenario file. Bad input raises InputError before anything is written.

    The last complete result (CSV, metadata, figures) is replaced only by a run that completes;
    one that does not keeps its rows in ``<name>.partial.csv`` (``results``). The summary's
    ``csv`` and ``metadata`` are the files this run wrote."""
    scenario = scenario or load_scenario(Path(path), overrides)
    csv = scenario.output.csv
    check_output_target(csv, force)
    partial = partial_path(csv)
    columns = [".".join(c) for c in scenario.output.columns]
    recorder = CsvRecorder(csv, columns)
    peaks = _phase_peaks(scenario, columns)
    bar = progress_for(scenario.start_time, scenario.stop_time, scenario.name, progress)
    workdir = Path(tempfile.mkdtemp(prefix="cosim-run-"))
    simulators: dict[str, Slave] = {}  # (filled as they are instantiated: closed on every path out)
    started = wallclock.perf_counter()
    facts = _facts(scenario)
    status = RunStatus(False, "failed", "", scenario.start_time, 0, 0.0, {})
    written, figures = partial, []
    # signals only flag a stop (interrupts.py) until the result files below are all written
    with StopSignals() as signals:
        try:
            partial.unlink(missing_ok=True)  # an earlier attempt's rows: this run's replace them
            write_json_atomically(_metadata(facts, "running"), metadata_path(partial))
            recorder.open()
            simulators.update(_instantiate(scenario, workdir))
            execution = Execution(scenario, simulators)
            execution.initialise()
            status = execution.run([recorder, bar, *([peaks] if peaks else [])], timeout=timeout, stop=signals)
        except RunError as exc:
            status = RunStatus(False, "failed", str(exc), scenario.start_time, recorder.rows,
                               wallclock.perf_counter() - started, {})
        except (KeyboardInterrupt, StopRequested) as exc:
            status = RunStatus(False, "interrupted", f"interrupted ({type(exc).__name__}) during set-up",
                               scenario.start_time, recorder.rows, wallclock.perf_counter() - started, {})
        finally:
            bar.close()
            status, written = _finish(recorder, status, csv, partial)
            close_problems = close_all(simulators)
            shutil.rmtree(workdir, ignore_errors=True)
            write_json_atomically(_metadata(facts, status.status, _outcome(status, recorder, simulators, started,
                                                                           close_problems)), metadata_path(written))
        if status.completed:
            metadata_path(partial).unlink(missing_ok=True)  # the complete result stands for this run
            figures = _draw_figures(scenario, csv)
    return RunSummary(scenario, written, metadata_path(written), status, figures,
                      phase_lines=peaks.lines() if peaks else None)


def _finish(recorder: CsvRecorder, status: RunStatus, csv: Path, partial: Path) -> tuple[RunStatus, Path]:
    """The rows written out: to the CSV if the run completed, else to the partial CSV; (the
    run's status, a failure if the rows could not all be written; the file written)."""
    try:
        recorder.finish(csv if status.completed else partial)
    except RunError as exc:  # the rows could not all be written: the result is incomplete
        status = dataclasses.replace(status, completed=False, status="failed",
                                     message="; ".join(m for m in (status.message, str(exc)) if m))
    return status, csv if status.completed else partial


def _outcome(status: RunStatus, recorder: CsvRecorder, simulators: dict, started: float,
             close_problems: list[str]) -> dict:
    """What the metadata says of how the run went, beside its facts (``_facts``)."""
    fmu_logs = {name: [m for m in sim.messages if m[0] >= 1] for name, sim in simulators.items()}
    return {
        "message": status.message, "time_reached": status.time_reached, "rows": recorder.rows,
        "wall_time": wallclock.perf_counter() - started, "run_wall_time": status.wall_time,
        "run_cpu_time": status.cpu_time, "fmu_seconds": status.fmu_seconds, "loop": status.loop,
        "csv_writer": {"kind": recorder.writer_kind, "wait_seconds": recorder.wait_seconds},
        "peak_memory_mib": _peak_memory_mib(),
        "close_problems": close_problems,
        "fmu_log": {n: [{"status": s, "message": m} for s, m in msgs] for n, msgs in fmu_logs.items()},
    }


def _draw_figures(scenario: Scenario, csv: Path) -> list[Path]:
    """The scenario's own figures of its complete result."""
    if not scenario.output.figures:
        return []
    import pandas as pd

    from cosim.analysis.plotting import draw

    frame = pd.read_csv(csv)
    return [draw({scenario.name: frame}, spec, csv.parent / spec["file"], scenario.roles)
            for spec in scenario.output.figures]


def _phase_peaks(scenario: Scenario, columns: list[str]) -> Optional[PhasePeaks]:
    """The observer that keeps the run summary's phase figures, if the run records their columns."""
    row = ["time", *columns]  # a row as the recorders get it
    by_name = {name: column for column, name in as_read(row, scenario.roles).items()}
    if not all(c in by_name for c in PHASE_COLUMNS):
        return None
    return PhasePeaks([row.index(by_name[c]) for c in PHASE_COLUMNS], len(row))


def _peak_memory_mib() -> Optional[float]:
    """This process's peak resident memory so far [MiB] (None where resource is missing)."""
    try:
        import resource
    except ImportError:  # Windows
        return None
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / (1 << 20) if sys.platform == "darwin" else peak / 1024  # bytes on macOS, KiB on Linux


def _instantiate(scenario: Scenario, workdir: Path) -> dict[str, Slave]:
    """One slave an instance: in this process by its FMI version, or in a process of its own."""
    unzipped: dict[Path, str] = {}
    simulators: dict[str, Slave] = {}
    try:
        for name in scenario.order:
            fmu = scenario.fmus[name]
            if fmu.path not in unzipped:
                unzipped[fmu.path] = extract(str(fmu.path), str(workdir / f"{len(unzipped)}-{fmu.path.stem}"))
            if fmu.own_process:  # (multiprocessing imported only for an FMU in a process of its own)
                from cosim.master.remote import RemoteSimulator as kind
            else:
                kind = simulator_for  # (FMI 2.0's Simulator or FMI 3.0's)
            simulators[name] = kind(name, fmu.model_description, unzipped[fmu.path])
    except BaseException:
        close_all(simulators)
        raise
    return simulators
