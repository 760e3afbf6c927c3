"""Runs a CoFmuPy configuration inside CoFmuPy's venv and prints the run's record as one JSON line.

Started by ``cofmupy_runner`` with the venv's interpreter:

    .venv-cofmupy/bin/python bench/cofmupy_driver.py CONFIG --step H --steps N --order A,B,C [--csv OUT]

It drives CoFmuPy's ``Coordinator`` as a user would: ``start`` (parse, graph, load and
instantiate the FMUs, initialise them), then ``do_step`` N times at the global step H.
Where CoFmuPy 1.0.0 differs from this project's master, the driver adapts it, each a
documented step below (docs/benchmark.md):

- its FMI 2 handler reads and writes every variable as Real, and pythonfmu refuses a
  Real access to a Boolean or Integer variable (the controller's ``readhesion_active``
  output, ``readhesion_enabled`` and ``torque_profile``): ``_typed_access`` makes the
  handler use each variable's own type, with its per-call pattern unchanged;
- it feeds the first step with the start values of the connected inputs, where this
  master feeds the outputs read after initialisation: ``_feed_initial_outputs``;
- inside a strongly connected group of FMUs it steps in set order (arbitrary): the
  group is sorted by the scenario's order (``--order``); this matters to Gauss-Seidel only;
- it never terminates or frees its FMUs: the driver does, then releases pythonfmu's
  global state (``cosim/fmu/pythonfmu_exit.py``, loaded from its file) so the process
  exits cleanly.

CoFmuPy records every output of every step in memory whatever is asked; ``--csv``
only decides whether that record is written out, after the timed loop, in this
project's format (``time``, then ``instance.variable``; a row per step end).
"""
from __future__ import annotations

import argparse
import contextlib
import csv
import importlib.util
import json
import shutil
import sys
from pathlib import Path

from engines import Stopwatch, package_versions, result

PYTHONFMU_EXIT = Path(__file__).resolve().parents[1] / "cosim" / "fmu" / "pythonfmu_exit.py"


def _pythonfmu_exit():
    """The project's standalone ``pythonfmu_exit`` module, loaded from its file (no project install here)."""
    spec = importlib.util.spec_from_file_location("pythonfmu_exit", PYTHONFMU_EXIT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _typed_access() -> None:
    """CoFmuPy's Fmu2Handler with each variable read and set through its own type's FMI call."""
    from cofmupy.wrappers import Fmu2Handler

    def set_variable(self, name, value):
        variable = self.var_name2attr[name]
        getattr(self.fmu, f"set{variable.type}")([variable.valueReference], value)

    def step(self, current_time, step_size, input_dict):  # CoFmuPy's, but for the typed getter
        for name, value in input_dict.items():  # as CoFmuPy: every input as Real
            self.fmu.setReal([self.var_name2attr[name].valueReference], value)
        self.fmu.doStep(currentCommunicationPoint=current_time, communicationStepSize=step_size)
        variables = self.var_name2attr
        return {name: getattr(self.fmu, f"get{variables[name].type}")([variables[name].valueReference])
                for name in self.get_output_names()}

    Fmu2Handler._set_variable = set_variable
    Fmu2Handler.step = step


def _start(config: Path, order: list[str]):
    """A started Coordinator, its groups in the scenario's order; CoFmuPy's prints go to stderr."""
    from cofmupy import Coordinator

    coordinator = Coordinator()
    with contextlib.redirect_stdout(sys.stderr):
        coordinator.start(str(config))
    master = coordinator.master
    master.sequence_order = [sorted(group, key=order.index) for group in master.sequence_order]
    return coordinator


def _outputs(master) -> dict:
    """Every output of every FMU as it stands: {(instance, variable): value}."""
    return {(name, variable): handler.get_variable(variable)[0]
            for name, handler in master.fmu_handlers.items() for variable in handler.get_output_names()}


def _feed_initial_outputs(master, initial: dict) -> None:
    """Set every connected input to its source's output after initialisation, as this master does."""
    fed = {}
    for source, targets in master.connections.items():
        for instance, variable in targets:
            fed.setdefault(instance, {})[variable] = [initial[source]]
    master.set_inputs(input_dict=fed)


def _write_csv(path: Path, step: float, initial: dict, results: dict) -> None:
    """The recorded outputs in this project's format: row 0 after initialisation, row k after step k."""
    columns = list(initial)
    with open(path, "w", newline="") as stream:
        writer = csv.writer(stream)
        writer.writerow(["time", *(f"{i}.{v}" for i, v in columns)])
        writer.writerow([repr(0.0), *(repr(float(initial[c])) for c in columns)])
        for k in range(len(results["time"])):
            writer.writerow([repr((k + 1) * step), *(repr(float(results[c][k])) for c in columns)])


def _close(master) -> None:
    """Terminate and free every FMU (CoFmuPy does not) and remove its extracted folder."""
    for handler in master.fmu_handlers.values():
        handler.fmu.terminate()
        handler.fmu.freeInstance()
        shutil.rmtree(handler.fmu.unzipDirectory, ignore_errors=True)


def run(config: Path, step: float, steps: int, order: list[str], csv_path: Path | None) -> dict:
    """Set up, time ``steps`` steps of ``step`` seconds, optionally write the CSV; the record."""
    _pythonfmu_exit().register()
    _typed_access()
    stopwatch = Stopwatch()
    coordinator = _start(config, order)
    initial = _outputs(coordinator.master)
    _feed_initial_outputs(coordinator.master, initial)
    set_up, _ = stopwatch.lap()
    for _ in range(steps):
        coordinator.do_step(step)
    loop, loop_cpu = stopwatch.lap()
    if csv_path is not None:
        _write_csv(csv_path, step, initial, coordinator.get_results())
    _close(coordinator.master)
    return result("cofmupy", loop, loop_cpu, set_up, round(steps * step, 9), csv_path,
                  package_versions("cofmupy", "fmpy", "numpy", "scipy"),
                  algorithm=coordinator.master.cosim_method, step=step, steps=steps, timed_steps=steps,
                  sequence_order=coordinator.master.sequence_order)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path, help="CoFmuPy JSON configuration")
    parser.add_argument("--step", type=float, required=True, help="CoFmuPy's global step [s]")
    parser.add_argument("--steps", type=int, required=True, help="number of steps")
    parser.add_argument("--order", required=True, help="the scenario's stepping order, comma-separated")
    parser.add_argument("--csv", type=Path, default=None, help="write the recorded outputs here")
    args = parser.parse_args()
    print(json.dumps(run(args.config, args.step, args.steps, args.order.split(","), args.csv)))


if __name__ == "__main__":
    main()
