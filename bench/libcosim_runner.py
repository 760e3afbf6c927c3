"""The benchmark's libcosim runner: a scenario exported for libcosim and run by libcosimpy in this process.

``run`` copies the scenario into the work folder (``scenario_copy``), exports it with
``cosim.interop.export`` (OspSystemStructure.xml with the FMUs, steps, parameters, start values
and connections; a libcosim scenario file with the input schedules as override events)
and runs it with libcosim's ``fixedStep`` algorithm, which is this master's Jacobi
algorithm whatever the scenario says. The set-up time covers loading and instantiating
the FMUs and libcosim's initialisation, which it does in the first step: so the first
step is timed with the set-up and the loop times the remaining steps (``timed_steps``).
With ``log`` libcosim's CSV observer records every variable and the per-simulator logs
are merged into one result table (``cosim libcosim-csv``); without it nothing is observed.

    python bench/libcosim_runner.py SCENARIO --stop-time T --out DIR [--fmu-dir DIR] [--log]
"""
from __future__ import annotations

import ctypes
import shutil
from pathlib import Path
from typing import Optional

from cosim.fmu import pythonfmu_exit
from cosim.interop.libcosim_logs import read_libcosim_logs
from cosim.analysis.csvio import write_csv_atomically
from cosim.interop.export import export_osp
from cosim.scenario.model import NS, Overrides
from cosim.scenario.load import load_scenario
from engines import EngineError, Stopwatch, command_line, package_versions, result
from scenario_copy import retarget


def _libcosimpy():
    """libcosimpy's classes, or EngineError saying how to install it."""
    try:
        from libcosimpy.CosimExecution import CosimExecution
        from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
        from libcosimpy.CosimManipulator import CosimManipulator
        from libcosimpy.CosimObserver import CosimObserver
    except ImportError as exc:
        raise EngineError(f"libcosimpy is not importable ({exc}); install it with "
                          f"pip install -e '.[bench]'") from None
    log_output_level(CosimLogLevel.ERROR)
    return CosimExecution, CosimManipulator, CosimObserver


class _Version(ctypes.Structure):
    _fields_ = [("major", ctypes.c_int), ("minor", ctypes.c_int), ("patch", ctypes.c_int)]


def _libcosim_version() -> str:
    """The version of the libcosim inside libcosimpy (its C API says; libcosimpy does not)."""
    from libcosimpy._internal import libcosimc

    function = libcosimc().cosim_libcosim_version
    function.restype, function.argtypes = _Version, []
    version = function()
    return f"{version.major}.{version.minor}.{version.patch}"


def _simulate(libcosimpy: tuple, osp: Path, stop_ns: int, log_dir: Optional[Path]) -> tuple[float, float, float]:
    """Set up and run the exported system; (set-up seconds, loop wall seconds, loop CPU seconds)."""
    CosimExecution, CosimManipulator, CosimObserver = libcosimpy
    stopwatch = Stopwatch()
    execution = CosimExecution.from_osp_config_file(str(osp))
    if log_dir is not None:
        execution.add_observer(CosimObserver.create_to_dir(str(log_dir)))
    manager = CosimManipulator.create_scenario_manager()
    execution.add_manipulator(manager)
    if not execution.load_scenario(manager, str(osp / "scenario.yaml")):
        raise EngineError(f"libcosim refused the scenario file {osp / 'scenario.yaml'}")
    if not execution.step(1):  # libcosim initialises the FMUs here
        raise EngineError("libcosim failed to initialise the system or to take its first step")
    set_up, _ = stopwatch.lap()
    completed = execution.simulate_until(stop_ns)  # libcosim counts integer nanoseconds
    loop, loop_cpu = stopwatch.lap()
    reached = execution.status().current_time
    del execution  # frees the FMUs and closes the logs
    if not completed or reached != stop_ns:
        raise EngineError(f"libcosim stopped at t={reached / NS:.9g} s of {stop_ns / NS:.9g} s")
    return set_up, loop, loop_cpu


def run(scenario_path: Path, stop_time: float, fmu_dir: Optional[Path], work_dir: Path,
        log: bool = False) -> dict:
    """Run the scenario to ``stop_time`` in libcosim; the record of ``engines.result``."""
    libcosimpy = _libcosimpy()
    work_dir = Path(work_dir).resolve()
    scenario = load_scenario(retarget(scenario_path, work_dir, fmu_dir), Overrides(stop_time=stop_time))
    osp = work_dir / "osp"
    export_osp(scenario, osp)
    log_dir = osp / "logs" if log else None
    if log_dir is not None:
        shutil.rmtree(log_dir, ignore_errors=True)  # libcosim adds files; the merge reads them all
    pythonfmu_exit.register()  # libcosim loads the pythonfmu libraries into this process
    steps = (scenario.stop_ns - scenario.start_ns) // scenario.base_ns
    set_up, loop, loop_cpu = _simulate(libcosimpy, osp, scenario.stop_ns, log_dir)
    csv = None
    if log:
        csv = work_dir / "libcosim.csv"
        write_csv_atomically(read_libcosim_logs(log_dir), csv)
    return result("libcosim", loop, loop_cpu, set_up, scenario.stop_time - scenario.start_time, csv,
                  {**package_versions("libcosimpy", "readhesion-cosim", "numpy", "scipy"),
                   "libcosim": _libcosim_version()},
                  algorithm="jacobi (libcosim fixedStep)", step=scenario.base_ns / NS,
                  steps=steps, timed_steps=steps - 1, scenario=str(Path(scenario_path).resolve()))


if __name__ == "__main__":
    command_line(run, __doc__)
