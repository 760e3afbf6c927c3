"""Running an exported SSP archive in the two SSP hosts tested, libcosim (libcosimpy) and Ecos
(ecospy), each returning the named signals at every step at full precision (their CSV loggers
keep only 6 digits), as a table with the columns of our result CSVs (``time``, ``instance.variable``)."""
from __future__ import annotations

import ctypes
import sys
from pathlib import Path

import pandas as pd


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


