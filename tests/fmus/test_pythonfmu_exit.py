"""The workaround for pythonfmu 0.7's double free of its global state at process exit."""
import subprocess
import sys

import pytest

from scenario_util import plant_step_document, write_scenario


_FOUND_AND_RELEASED = """
import sys
from fmpy import simulate_fmu
from cosim.fmu import pythonfmu_exit
fmu = sys.argv[1]
simulate_fmu(fmu, stop_time=1e-3, output_interval=1e-4)
assert any(p.endswith("RollerRig.so") for p in pythonfmu_exit.loaded_fmu_libraries()), "not found"
assert pythonfmu_exit.release_pythonfmu_states() >= 1, "none released"
# the state is recreated on demand: the FMU still runs afterwards
assert len(simulate_fmu(fmu, stop_time=1e-3, output_interval=1e-4)) == 11, "not run again"
"""


def test_loaded_pythonfmu_libraries_are_found_and_released(built_fmus):
    # in a fresh interpreter: the suite's other in-process tests load pythonfmu libraries of their own
    # (seen: found alone, not found after the suite's earlier in-process runs)
    done = subprocess.run([sys.executable, "-c", _FOUND_AND_RELEASED, str(built_fmus["RollerRig"])],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr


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
