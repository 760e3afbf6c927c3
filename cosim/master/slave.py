"""The master's one interface to an FMU instance, wherever it runs: libcosim's slave interface,
which serves local and remote alike, in this project's terms.

``Slave`` is the instance: its lifecycle (set up, leave initialisation, close), its variables
set and read by name, and an ``Adapter`` for the per-step exchange of a fixed list of driven
inputs and read outputs, the part the algorithm steps (``algorithm.Node``). Three slaves
implement it: ``simulator.Simulator`` (FMI 2.0) and ``fmi3_simulator.Fmi3Simulator`` (FMI 3.0)
in the master's process, ``remote.RemoteSimulator`` (either version) in a process of its own;
their adapters are ``simulator.FmuAdapter`` and ``remote.RemoteAdapter``.

What tells them apart, each declares; the master asks these and never probes for a method:

- ``Slave.fmi_version``: "2.0" or "3.0";
- ``Slave.may_terminate``: may it ask to end the simulation (then ``terminated`` says it did);
- ``Slave.cpu_seconds()``: the CPU time of its own process, or None in the master's (counted there);
- ``Adapter.concurrent``: it steps in a process of its own, between ``begin_step`` and
  ``end_step``, while the master steps the others (``algorithm.Algorithm.step``);
- ``Adapter.c_calls()``: its per-step calls as C functions of this process, for the loop in C
  (``compiled_loop``), which calls FMI 2.0 slaves of this process only (``compiled_loop.unfit_reason``).
"""
from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Callable, Optional, Sequence

from cosim.errors import RunError


class Slave(ABC):
    """An instantiated FMU as the master drives it."""

    name: str  # the instance's name in the scenario
    fmi_version: str  # "2.0" or "3.0"
    may_terminate: bool  # may it ask to end the simulation (FMI 3.0 terminateSimulation, FMI 2.0 fmi2Terminated)
    terminated: bool  # it asked to, in its last step: the step stands and the run ends after it
    messages: list  # its log: (status, text), kept for the metadata

    @abstractmethod
    def setup(self, start_time: float) -> None:
        """Set up the experiment and enter initialisation mode."""

    @abstractmethod
    def exit_initialization(self) -> None:
        """Leave initialisation mode (its outputs are computed now)."""

    @abstractmethod
    def set_values(self, values: dict[str, object]) -> None:
        """Set variables by name (any type), for parameters and start values."""

    @abstractmethod
    def get_values(self, names: Sequence[str]) -> list:
        """Read variables by name (any type)."""

    @abstractmethod
    def adapter(self, input_names: list[str], output_names: list[str]) -> "Adapter":
        """This slave as the algorithm sees it: these driven inputs and read outputs, exchanged each step."""

    @abstractmethod
    def cpu_seconds(self) -> Optional[float]:
        """The CPU time its own process has used so far [s]; None in the master's process."""

    @abstractmethod
    def close(self) -> None:
        """Terminate and free the FMU; safe to call again."""


@dataclass(frozen=True)
class CCalls:
    """A slave's per-step calls as C functions of this process, for the loop in C (``compiled_loop``)."""

    do_step: int  # the address of its fmi2DoStep
    component: int  # its fmi2Component
    inputs: list  # per FMI type (type, address of the fmi2Set function, value references, positions)
    outputs: list  # the same for the fmi2Get functions
    failure: Callable[[str, int, float], RunError]  # (call: "setting", "doStep" or "getting", status, time)


class Adapter(ABC):
    """A slave seen by the algorithm: fixed lists of driven inputs and read outputs."""

    name: str
    simulator: Slave  # the slave it exchanges with
    input_names: list[str]
    output_names: list[str]
    concurrent: bool  # steps in a process of its own (begin_step / end_step)
    #: (seconds in doStep, in get/set) measured in its own process; None in the master's,
    #: where the algorithm times the calls (``algorithm.Node``)
    worker_seconds: Optional[tuple[float, float]] = None

    @abstractmethod
    def write_inputs(self, values: Sequence[float]) -> None:
        """The inputs of the next step, in the order of ``input_names``."""

    @abstractmethod
    def step(self, time: float, step_size: float) -> None:
        """One communication step from ``time``."""

    @abstractmethod
    def read_outputs(self) -> list[float]:
        """The outputs, in the order of ``output_names``."""

    def begin_step(self, values: Sequence[float], time: float, step_size: float) -> None:
        """Start a step with these inputs; a concurrent adapter returns at once."""
        raise RunError(f"{self.name}: steps in the master's process, not between begin_step and end_step")

    def end_step(self) -> list[float]:
        """Await the step begun, and give its outputs."""
        raise RunError(f"{self.name}: steps in the master's process, not between begin_step and end_step")

    def c_calls(self) -> CCalls:
        """Its per-step calls for the loop in C; RunError where they are not C functions of this process."""
        raise RunError(f"{self.name}: its calls are not C functions of the master's process, which the "
                       f"compiled loop calls")  # (compiled_loop.unfit_reason says which runs it takes)
