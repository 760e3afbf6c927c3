"""Running our exports in the third-party hosts tested: an SSP archive in libcosim (libcosimpy) and
Ecos (ecospy), each returning the named signals at every step at full precision (their CSV loggers
keep only 6 digits), as a table with the columns of our result CSVs (``time``, ``instance.variable``);
an OSP folder in libcosim, read back from its CSV logs (``run_osp_in_libcosim``)."""
from __future__ import annotations

import ctypes
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from cosim.interop.libcosim_logs import read_libcosim_logs


def run_in_libcosim(ssp: Path, stop_time: float, step: float, signals: list[str]) -> pd.DataFrame:
    """libcosim's fixed-step (Jacobi) run of ``ssp``: it reads the base step from the archive."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_ssp_file(ssp_path=str(Path(ssp).resolve()))
    slaves = {s.name.decode(): s.index for s in execution.slave_infos()}
    references = {(name, v.name.decode()): v.reference for name, index in slaves.items()
                  for v in execution.slave_variables(index)}
    steps = round(stop_time / step)
    series = CosimObserver.create_time_series(buffer_size=steps + 2)  # every step (the default keeps 10,000)
    execution.add_observer(series)
    wanted = [tuple(s.split(".", 1)) for s in signals]
    for instance, variable in wanted:
        series.start_time_series(slaves[instance], references[(instance, variable)], CosimVariableType.REAL)
    assert execution.step(steps), "libcosim: a step failed"
    columns = {}
    for instance, variable in wanted:
        times, _, values = series.time_series_real_samples(slaves[instance], references[(instance, variable)],
                                                           from_step=0, sample_count=steps + 1)
        columns["time"] = [t / 1e9 for t in times]
        columns[f"{instance}.{variable}"] = list(values)
    execution.stop()
    return pd.DataFrame(columns)


def load_ecospy():
    """ecospy needs Intel TBB's libtbb.so.12 loaded first (the ``tbb`` wheel puts it in the venv)."""
    library = Path(sys.prefix) / "lib" / "libtbb.so.12"
    if library.exists():
        ctypes.CDLL(str(library), mode=ctypes.RTLD_GLOBAL)
    import ecospy

    return ecospy


def run_in_ecos(ssp: Path, stop_time: float, step: float, signals: list[str]) -> pd.DataFrame:
    """Ecos's fixed-step (Jacobi) run of ``ssp`` with the archive's parameter set ``initialValues``."""
    ecospy = load_ecospy()
    ids = [s.replace(".", "::", 1) for s in signals]
    rows = []

    class Recorder(ecospy.SimulationListener):
        def post(self, info):
            rows.append([info.time] + [simulation.get_real(i) for i in ids])

    with ecospy.EcosSimulation(ssp_path=str(Path(ssp).resolve()), step_size=step) as simulation:
        recorder = Recorder()
        simulation.add_listener("recorder", recorder)
        assert simulation.init(parameter_set="initialValues"), ecospy.EcosLib.get_last_error()
        rows.append([0.0] + [simulation.get_real(i) for i in ids])
        simulation.step(round(stop_time / step))
        simulation.terminate()
    return pd.DataFrame(rows, columns=["time", *signals])




def assert_matches(theirs: pd.DataFrame, ours: pd.DataFrame, signals: list[str], stop_time: float, step: float,
                   slip: float = 0.01) -> None:
    """Every step of ``theirs`` against ``ours`` (joined on time to the nanosecond): each signal within
    1e-6 of its range in ours, and ours saw a creepage beyond ``slip`` (the case tests something)."""
    theirs = theirs.assign(time=theirs["time"].round(9))
    joined = ours.assign(time=ours["time"].round(9)).merge(theirs, on="time", suffixes=("", "_theirs"))
    assert len(joined) >= round(stop_time / step)  # every step compared
    for signal in signals:
        scale = np.ptp(ours[signal])
        worst = np.max(np.abs(joined[signal] - joined[f"{signal}_theirs"]))
        assert worst <= 1e-6 * scale, f"{signal}: {worst:.3g} against {1e-6 * scale:.3g}"
    assert ours["rig.creepage"].abs().max() > slip


def run_osp_in_libcosim(folder: Path, stop_time: float) -> pd.DataFrame:
    """Run an exported OSP system (``cosim export``'s folder) with libcosim, its scenario loaded, and
    read its CSV logs as one table."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.ERROR)
    execution = CosimExecution.from_osp_config_file(str(folder))
    execution.add_observer(CosimObserver.create_to_dir(str(folder / "logs")))
    manager = CosimManipulator.create_scenario_manager()
    execution.add_manipulator(manager)
    execution.load_scenario(manager, str(folder / "scenario.yaml"))
    assert execution.simulate_until(round(stop_time * 1e9))  # libcosim counts integer nanoseconds
    del execution  # frees the FMUs; the logs are complete
    return read_libcosim_logs(folder / "logs")
