"""The simulator of an FMU by its FMI version: ``simulator.Simulator`` (FMI 2.0, no fmpy) or
``fmi3_simulator.Fmi3Simulator`` (FMI 3.0, fmpy's FMU3Slave, imported only for one)."""
from __future__ import annotations

from cosim.master.simulator import Simulator


def simulator_for(instance_name: str, model_description, unzip_dir: str):
    """The simulator of an FMU of its model description's FMI version (2.0: ``Simulator``, 3.0:
    ``fmi3_simulator.Fmi3Simulator``, which imports fmpy: only a run with an FMI 3.0 FMU does)."""
    if model_description.fmiVersion == "3.0":
        from cosim.master.fmi3_simulator import Fmi3Simulator

        return Fmi3Simulator(instance_name, model_description, unzip_dir)
    return Simulator(instance_name, model_description, unzip_dir)
