"""What the benchmark's engine runners share: the result record, the error they raise and their command line.

Every runner's ``run(scenario_path, stop_time, fmu_dir, work_dir, log=False)`` returns the
record of ``result``; its command line prints that record as one JSON line. This module
uses the standard library only: the CoFmuPy driver imports it inside CoFmuPy's own venv.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Callable, Optional


class EngineError(RuntimeError):
    """An engine could not be set up or run; the message says why in one line."""


def result(engine: str, wall_time: float, cpu_time: float, setup_time: float, simulated: float,
           csv: Optional[Path], versions: dict, **details) -> dict:
    """One run's record: ``wall_time`` is the simulation loop alone, ``cpu_time`` the CPU
    seconds the process spent in it (all threads; steadier than wall time on a shared
    machine), ``setup_time`` the loading, instantiation and initialisation before it;
    the rest is in ``details``."""
    return {"engine": engine, "wall_time": wall_time, "cpu_time": cpu_time, "setup_time": setup_time,
            "simulated": simulated, "real_time_factor": simulated / wall_time,
            "csv": str(csv) if csv else None, "versions": versions, **details}


class Stopwatch:
    """Wall and process CPU seconds since the last ``lap`` (or since creation)."""

    def __init__(self):
        self._wall, self._cpu = time.perf_counter(), time.process_time()

    def lap(self) -> tuple[float, float]:
        wall, cpu = time.perf_counter(), time.process_time()
        elapsed = (wall - self._wall, cpu - self._cpu)
        self._wall, self._cpu = wall, cpu
        return elapsed


def package_versions(*names: str) -> dict:
    """The Python version and the installed version of each package ("not installed" if absent)."""
    found = {"python": platform.python_version()}
    for name in names:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def last_line(text: str) -> str:
    """The last non-empty line of a process's output (its JSON record, or its error)."""
    lines = [line for line in text.splitlines() if line.strip()]
    return lines[-1] if lines else ""


def command_line(run: Callable[..., dict], description: str) -> None:
    """``RUNNER SCENARIO --stop-time T --out DIR [--fmu-dir DIR] [--log]``: print the record as
    one JSON line; an engine or scenario error is one line on stderr and exit code 2."""
    from cosim.errors import CosimError

    parser = argparse.ArgumentParser(description=description.splitlines()[0])
    parser.add_argument("scenario", type=Path, help="scenario YAML file")
    parser.add_argument("--stop-time", type=float, required=True, help="simulated seconds")
    parser.add_argument("--out", type=Path, required=True, help="work folder for the engine's files")
    parser.add_argument("--fmu-dir", type=Path, default=None,
                        help="take the FMUs from this folder (built there if missing) instead of the scenario's paths")
    parser.add_argument("--log", action="store_true", help="write the result CSV (timed runs leave it off)")
    args = parser.parse_args()
    try:
        record = run(args.scenario, args.stop_time, args.fmu_dir, args.out, log=args.log)
    except (EngineError, CosimError) as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        sys.exit(2)
    print(json.dumps(record))
