"""The benchmark's CoFmuPy runner: a scenario translated into CoFmuPy's configuration and run in CoFmuPy's venv.

``run`` loads the scenario with the project's loader (in this environment), writes
CoFmuPy's JSON configuration and a CSV of the step schedules into the work folder, and
runs ``cofmupy_driver.py`` in ``bench/.venv-cofmupy`` (``cofmupy_env``), which prints
the record as one JSON line. The translation:

- each FMU with its parameters, constant inputs and the start values of its scheduled
  inputs as CoFmuPy ``initialization`` values;
- each connection as an FMU-to-FMU connection;
- each step schedule as a column of one CSV data stream (``previous`` interpolation),
  its change times moved 1 ns earlier: this master counts a time within 1 ns of a
  change as the change (``cosim.scenario.schedules.TIME_TOLERANCE``), while CoFmuPy's clock adds
  up its step and may stand a hair before the change;
- the scenario's algorithm as ``cosim_method`` (``jacobi`` or ``gauss_seidel``).

CoFmuPy has one global step, starts at t = 0 and has no events: a scenario whose FMUs
have different steps, that starts later, has events, or drives an input with anything
but constants and steps is refused.

    python bench/cofmupy_runner.py SCENARIO --stop-time T --out DIR [--fmu-dir DIR] [--log]
"""
from __future__ import annotations

import csv
import json
import subprocess
from pathlib import Path
from typing import Optional

from cosim.scenario import signals
from cosim.scenario.model import NS, Overrides, Scenario
from cosim.scenario.load import load_scenario
from cosim.scenario.schedules import TIME_TOLERANCE
from cofmupy_env import ensure_venv
from engines import EngineError, command_line, last_line
from scenario_copy import retarget

DRIVER = Path(__file__).resolve().parent / "cofmupy_driver.py"
METHODS = {"jacobi": "jacobi", "gauss-seidel": "gauss_seidel"}


def _check_translatable(scenario: Scenario) -> None:
    steps = {f.step_ns for f in scenario.fmus.values()}
    problems = []
    if len(steps) > 1:
        problems.append("its FMUs have different steps (CoFmuPy has one global step)")
    if scenario.start_ns:
        problems.append("it starts after t = 0 (CoFmuPy starts at 0)")
    if scenario.events:
        problems.append("it has events (CoFmuPy has none)")
    unsupported = [s.where for s in scenario.inputs if not isinstance(s.signal, (signals.Constant, signals.Steps))]
    if unsupported:
        problems.append(f"{', '.join(unsupported)} is neither a constant nor steps")
    if problems:
        raise EngineError(f"{scenario.path}: cannot run in CoFmuPy: {'; '.join(problems)}")


def _write_schedules(scenario: Scenario, path: Path) -> list[str]:
    """The step schedules as one CSV (``t`` then one column per input); the column names."""
    scheduled = [s for s in scenario.inputs if isinstance(s.signal, signals.Steps)]
    changes = sorted({t for s in scheduled for t in s.signal.times})
    names = [".".join(s.target) for s in scheduled]
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["t", *names])
        for t in changes:
            writer.writerow([repr(max(t - TIME_TOLERANCE, 0.0)), *(repr(float(s.signal(t))) for s in scheduled)])
    return names


def _fmus(scenario: Scenario) -> list[dict]:
    start = {s.target: s.signal(scenario.start_time) for s in scenario.inputs}
    return [{"id": name, "path": str(fmu.path),
             "initialization": {**fmu.parameters,
                                **{var: value for (inst, var), value in start.items() if inst == name}}}
            for name, fmu in scenario.fmus.items()]


def cofmupy_config(scenario: Scenario, work_dir: Path) -> dict:
    """CoFmuPy's configuration of the scenario (the schedules CSV written into ``work_dir``)."""
    _check_translatable(scenario)
    schedules = Path(work_dir) / "cofmupy-inputs.csv"
    connections = [{"source": {"type": "fmu", "id": c.source[0], "variable": c.source[1]},
                    "target": [{"type": "fmu", "id": c.target[0], "variable": c.target[1]}]}
                   for c in scenario.connections]
    for name in _write_schedules(scenario, schedules):
        instance, variable = name.split(".", 1)
        connections.append({"source": {"type": "csv", "path": str(schedules), "variable": name,
                                       "interpolation": "previous"},
                            "target": [{"type": "fmu", "id": instance, "variable": variable}]})
    return {"fmus": _fmus(scenario), "connections": connections,
            "cosim_method": METHODS[scenario.algorithm], "iterative": False}


def run(scenario_path: Path, stop_time: float, fmu_dir: Optional[Path], work_dir: Path,
        log: bool = False) -> dict:
    """Run the scenario to ``stop_time`` in CoFmuPy (in its venv); the record of ``engines.result``."""
    work_dir = Path(work_dir).resolve()
    scenario = load_scenario(retarget(scenario_path, work_dir, fmu_dir), Overrides(stop_time=stop_time))
    config = work_dir / "cofmupy.json"
    config.write_text(json.dumps(cofmupy_config(scenario, work_dir), indent=2))
    step_ns = scenario.base_ns
    command = [str(ensure_venv()), str(DRIVER), str(config), "--step", repr(step_ns / NS),
               "--steps", str(scenario.stop_ns // step_ns), "--order", ",".join(scenario.order)]
    if log:
        command += ["--csv", str(work_dir / "cofmupy.csv")]
    completed = subprocess.run(command, capture_output=True, text=True, cwd=work_dir)
    errors = work_dir / "cofmupy-driver.log"
    errors.write_text(completed.stderr)
    if completed.returncode != 0:
        raise EngineError(f"the CoFmuPy run failed: {last_line(completed.stderr)} (all of it in {errors})")
    return {**json.loads(last_line(completed.stdout)), "scenario": str(Path(scenario_path).resolve())}


if __name__ == "__main__":
    command_line(run, __doc__)
