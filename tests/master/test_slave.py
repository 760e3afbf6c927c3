"""One interface for the master's FMU instances (cosim.master.slave): the FMI 2.0 and FMI 3.0
simulators of the master's process and an FMU in a process of its own (either version) are each a
``Slave`` with its ``Adapter``, and each declares what tells it apart, which is all the master
asks of it (the compiled loop's fit, the concurrent step, CPU time from another process)."""
import inspect

import pytest
from fmpy import read_model_description

from cosim.errors import RunError
from cosim.fmu.native_build import build_all_native
from cosim.master.fmi2 import extract
from cosim.master.fmi3_simulator import Fmi3Simulator
from cosim.master.remote import RemoteAdapter, RemoteSimulator
from cosim.master.simulator import FmuAdapter, Simulator
from cosim.master.simulators import simulator_for
from cosim.master.slave import Adapter, Slave


@pytest.fixture(scope="module")
def controllers(native_fmus, tmp_path_factory) -> dict:
    """The native controller as an FMI 2.0 and an FMI 3.0 FMU: version -> path."""
    ((fmi3, _),) = build_all_native(tmp_path_factory.mktemp("fmi3"), ["ReadhesionController"], fmi_version=3)
    return {"2.0": native_fmus["ReadhesionController"], "3.0": fmi3}


def test_the_three_slaves_and_two_adapters_implement_the_whole_interface():
    for kind in (Simulator, Fmi3Simulator, RemoteSimulator):
        assert issubclass(kind, Slave) and not inspect.isabstract(kind), kind
    for kind in (FmuAdapter, RemoteAdapter):
        assert issubclass(kind, Adapter) and not inspect.isabstract(kind), kind
    assert (FmuAdapter.concurrent, RemoteAdapter.concurrent) == (False, True)


@pytest.mark.parametrize("version", ["2.0", "3.0"])
@pytest.mark.parametrize("where", ["master", "own"])
def test_each_slave_declares_what_tells_it_apart(controllers, tmp_path, version, where):
    path = controllers[version]
    unzipped = extract(str(path), str(tmp_path / "unzipped"))
    kind = RemoteSimulator if where == "own" else simulator_for
    sim = kind("controller", read_model_description(str(path)), unzipped)
    try:
        adapter = sim.adapter(["omega_motor"], ["T_e_ref"])
        sim.setup(0.0)
        sim.exit_initialization()
        assert isinstance(sim, Slave) and isinstance(adapter, Adapter) and adapter.simulator is sim
        assert sim.fmi_version == version
        # any FMI 3.0 FMU may end the simulation; the project's native FMI 2.0 ones never do
        assert (sim.may_terminate, sim.terminated) == (version == "3.0", False)
        assert adapter.concurrent == (where == "own")
        cpu = sim.cpu_seconds()
        assert cpu is None if where == "master" else cpu > 0.0
        assert (adapter.worker_seconds is None) == (where == "master")
        if (version, where) == ("2.0", "master"):  # the one the compiled loop calls
            calls = adapter.c_calls()
            assert calls.do_step and calls.component and len(calls.inputs) == len(calls.outputs) == 1
        else:
            with pytest.raises(RunError, match="controller: "):
                adapter.c_calls()
    finally:
        sim.close()
