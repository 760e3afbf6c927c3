"""The workaround for pythonfmu 0.7's double free of its global state at process exit."""
import subprocess
import sys

import pytest
from fmpy import simulate_fmu

from cosim.build import pythonfmu_exit
from scenario_util import plant_step_document, write_scenario


def test_loaded_pythonfmu_libraries_are_found_and_released(built_fmus):
    simulate_fmu(built_fmus["RollerRig"], stop_time=1e-3, output_interval=1e-4)
    paths = pythonfmu_exit.loaded_fmu_libraries()
    assert any(p.endswith("RollerRig.so") for p in paths)
    assert pythonfmu_exit.release_pythonfmu_states() >= 1
    # the state is recreated on demand: the FMU still runs afterwards
    result = simulate_fmu(built_fmus["RollerRig"], stop_time=1e-3, output_interval=1e-4)
    assert len(result) == 11


@pytest.mark.slow
def test_cosim_processes_exit_cleanly_every_time(built_fmus, tmp_path):
    # without the workaround about 7 in 100 such processes aborted at exit
    # ("corrupted double-linked list"); 60 clean exits make a regression very likely seen
    doc = plant_step_document(built_fmus, stop_time=0.004)
    doc["output"]["csv"] = str(tmp_path / "out.csv")
    path = write_scenario(tmp_path, doc)
    codes = [subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path)],
                            capture_output=True).returncode for _ in range(60)]
    assert codes == [0] * 60
