"""One FMU instance in a co-simulation: its FMI 2.0 calls (``fmi2.Fmi2Slave``) addressed by variable names,
in the master's process (``slave.Slave``, as ``remote.RemoteSimulator`` is in a process of its own).

Names are resolved to value references once; the per-step calls (set inputs,
doStep, get outputs) go through ctypes functions bound once, with
arrays allocated once, so a step allocates nothing but the Python floats.
The log of the FMU is collected with its status so that a failure can be
reported with the FMU's own words.
"""
from __future__ import annotations

import ctypes
from ctypes import POINTER, c_size_t
from operator import itemgetter
from typing import Sequence

from cosim.master.fmi2 import (Fmi2Slave, FmiCallError, calloc, fmi2Boolean, fmi2CallbackAllocateMemoryTYPE,
                               fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                               fmi2Component, fmi2Integer, fmi2Real, fmi2Status, fmi2ValueReference, free)

from cosim.fmu import pythonfmu_exit
from cosim.fmu.fmu_info import NATIVE_GENERATION_TOOL, variables_of
from cosim.errors import RunError
from cosim.master.slave import Adapter, CCalls, Slave

STATUS_NAMES = {0: "ok", 1: "warning", 2: "discard", 3: "error", 4: "fatal", 5: "pending"}
DISCARD, FATAL = 2, 4
CASTS = {"Real": float, "Integer": int, "Boolean": bool, "String": str}  # a value of each kind, for its set call


def bound_function(fmu: Fmi2Slave, name: str):
    """The FMU's C function ``name`` (fmi2Get*/fmi2Set* or fmi2DoStep) with its FMI 2.0
    signature, straight from the loaded library: the per-step calls skip the status check's
    wrapper. ``dll[name]`` gives a function object of our own, so the slave's bindings are left
    as they are."""
    function = fmu.dll[name]
    if name == "fmi2DoStep":
        function.argtypes = [fmi2Component, fmi2Real, fmi2Real, fmi2Boolean]
    else:
        kind = Batch._CTYPES[name[len("fmi2Get"):]]
        function.argtypes = [fmi2Component, POINTER(fmi2ValueReference), c_size_t, POINTER(kind)]
    function.restype = fmi2Status
    return function


class Batch:
    """A fixed list of variables of one type, read or written in one FMI call: ``function(*args)``
    (FMI 2.0: component, value references, their number, values; FMI 3.0 adds the number of values)."""

    _CTYPES = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean}

    def __init__(self, function, ctype, component, kind: str, vrs: Sequence[int], counted: bool = False):
        self.n = len(vrs)
        self.vrs = (fmi2ValueReference * self.n)(*vrs)
        self.values = (ctype * self.n)()
        self.function = function
        self.component = component
        self.kind = kind
        self.floats = ctype in (fmi2Real, ctypes.c_float)  # (a read gives Python floats as they are)
        self.cast = float if self.floats else int  # (a bool is an int: an fmi3Boolean takes it as it is)
        self.args = (component, self.vrs, self.n, self.values) + ((self.n,) if counted else ())

    @classmethod
    def fmi2(cls, fmu: Fmi2Slave, kind: str, vrs: Sequence[int], getter: bool) -> "Batch":
        kind = FMI2_CALL_TYPES.get(kind, kind)
        function = bound_function(fmu, f"fmi2{'Get' if getter else 'Set'}{kind}")
        return cls(function, cls._CTYPES[kind], fmu.component, kind, vrs)


#: the fmi2Get/fmi2Set function of each FMI 2.0 type that has none of its own (FMI 2.0, 2.1.7)
FMI2_CALL_TYPES = {"Enumeration": "Integer"}


def may_ask_to_end(model_description) -> bool:
    """May the FMU ask to end the simulation (FMI 3.0 terminateSimulation, FMI 2.0 fmi2Terminated)? Any
    FMI 3.0 FMU and any FMI 2.0 FMU of another tool; not a PythonFMU one (pythonfmu never asks, and
    its status functions are not called) nor the project's native ones (whose fmi2Terminated is false)."""
    if model_description.fmiVersion == "3.0":
        return True
    return not (model_description.generationTool or "").startswith(("PythonFMU", NATIVE_GENERATION_TOOL))


class Simulator(Slave):
    """An instantiated FMI 2.0 FMU in the master's process: set, step and get by name; lifecycle
    errors become RunError."""

    fmi_version = "2.0"
    CALL_ERRORS: tuple = (FmiCallError,)  # what a lifecycle call raises for a status above warning
    DO_STEP = "fmi2DoStep"

    def __init__(self, instance_name: str, model_description, unzip_dir: str):
        self.name = instance_name
        self.model_description = model_description
        self.variables = variables_of(model_description)
        self.messages: list[tuple[int, str]] = []
        self.fatal = False
        self.terminated = False  # the FMU asked to end the simulation (fmi2Terminated after fmi2Discard)
        self.may_terminate = may_ask_to_end(model_description)
        self._fmu = Fmi2Slave(model_description.guid, unzip_dir, model_description.coSimulation.modelIdentifier,
                              instance_name)
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(self._on_log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks = callbacks  # the FMU keeps pointers into this struct
        self._instantiated = False
        self._do_step = bound_function(self._fmu, "fmi2DoStep")
        pythonfmu_exit.register()
        try:
            self._fmu.instantiate(callbacks, logging_on=True)
        except Exception as exc:
            raise RunError(f"{instance_name}: fmi2Instantiate failed{self._last_error()}") from exc
        self._instantiated = True

    # ---- logging ---------------------------------------------------------------
    def _on_log(self, env, instance, status, category, message):
        text = (message or b"").decode("utf-8", errors="replace").replace("\n", " ")
        self.messages.append((int(status), text))

    def _last_error(self) -> str:
        errors = [text for status, text in self.messages if status >= 3]
        return f": {errors[-1]}" if errors else ""

    # ---- lifecycle -------------------------------------------------------------
    def _checked(self, what: str, function, *args):
        try:
            return function(*args)
        except self.CALL_ERRORS as exc:
            self.fatal = exc.status >= FATAL
            raise RunError(f"{self.name}: {what} returned {STATUS_NAMES.get(exc.status, exc.status)}"
                           f"{self._last_error()}") from exc

    def setup(self, start_time: float) -> None:
        self._checked("fmi2SetupExperiment", self._fmu.setup_experiment, start_time)
        self._checked("fmi2EnterInitializationMode", self._fmu.enter_initialization_mode)

    def exit_initialization(self) -> None:
        # the status decides (FMI 2.0, 2.1.3): a message logged at "error" by a call that returned
        # fmi2OK (fmu-manipulation-toolbox's container logs its solver's set-up so) goes to the log
        self._checked("fmi2ExitInitializationMode", self._fmu.exit_initialization_mode)

    def set_values(self, values: dict[str, object]) -> None:
        """Set variables by name (any type), for parameters and start values."""
        for name, value in values.items():
            var = self.variables[name]
            kind = FMI2_CALL_TYPES.get(var.fmi_type, var.type)
            self._checked(f"setting {name}", self._fmu.set, kind, [var.value_reference], [CASTS[var.type](value)])

    def get_values(self, names: Sequence[str]) -> list:
        out = []
        for name in names:
            var = self.variables[name]
            out.append(self._checked(f"getting {name}", self._fmu.get, FMI2_CALL_TYPES.get(var.fmi_type, var.type),
                                     [var.value_reference])[0])
        return out

    def new_batch(self, kind: str, vrs: Sequence[int], getter: bool) -> Batch:
        """The call that reads (``getter``) or writes the variables of FMI type ``kind`` at ``vrs``."""
        return Batch.fmi2(self._fmu, kind, vrs, getter)

    def batch(self, names: Sequence[str], getter: bool) -> "VariableBatch":
        return VariableBatch(self, names, getter)

    def adapter(self, input_names: list[str], output_names: list[str]) -> "FmuAdapter":
        """This simulator as the algorithm sees it: fixed lists of driven inputs and read outputs
        (as ``RemoteSimulator.adapter`` for one in its own process)."""
        return FmuAdapter(self, input_names, output_names)

    def cpu_seconds(self) -> None:
        """None: its CPU time is the master's process's own."""
        return None

    def step(self, time: float, step_size: float) -> None:
        status = self._do_step(self._fmu.component, time, step_size, 1)
        if status > 1 and not (status == DISCARD and self._asks_to_terminate()):
            raise self.step_failure(time, status)

    def _asks_to_terminate(self) -> bool:
        """After fmi2Discard: does the FMU ask to end the simulation (fmi2GetBooleanStatus(fmi2Terminated),
        FMI 2.0, 4.2.3)? Then the step stands and the run ends after it (``step_loop.StepLoop``)."""
        if self.may_terminate:
            self.terminated = self._fmu.terminated()
        return self.terminated

    def step_failure(self, time: float, status: int) -> RunError:
        """The error of a doStep at ``time`` that returned ``status`` (above warning)."""
        self.fatal = status >= FATAL
        return RunError(f"{self.name}: {self.DO_STEP} at t={time:.9g} s returned "
                        f"{STATUS_NAMES.get(status, status)}{self._last_error()}")

    def c_calls(self) -> tuple[int, int]:
        """(address of the FMU's fmi2DoStep, its component) for a loop in C (``compiled_loop``)."""
        return ctypes.cast(self._do_step, ctypes.c_void_p).value, self._fmu.component

    def close(self) -> None:
        """Terminate and free; after a fatal status no further call is allowed (FMI 2.0, 2.1.3; FMI 3.0, 2.2.3)."""
        if not self._instantiated or self.fatal:
            return
        self._instantiated = False
        try:
            self._fmu.terminate()
        finally:
            self._free()

    def _free(self) -> None:
        self._fmu.free_instance()
        pythonfmu_exit.release(self._fmu.dll)  # while the handle is valid (pythonfmu_exit)
        self._fmu.free_library()


class VariableBatch:
    """Named variables of one simulator, read or written together (one call per type)."""

    def __init__(self, sim: Simulator, names: Sequence[str], getter: bool):
        self.names = list(names)
        self._sim = sim
        self._batches = []
        by_type: dict[str, list[int]] = {}
        for position, name in enumerate(self.names):
            var = sim.variables[name]
            by_type.setdefault(var.fmi_type or var.type, []).append(position)
        self._positions = []
        for kind, positions in by_type.items():
            first = sim.variables[self.names[positions[0]]]
            if first.type not in ("Real", "Integer", "Boolean"):
                raise RunError(f"{sim.name}: {first.type} variables cannot be exchanged ({first.name})")
            vrs = [sim.variables[self.names[p]].value_reference for p in positions]
            self._batches.append(sim.new_batch(kind, vrs, getter))
            self._positions.append(positions)
        self._single = len(self._batches) == 1 and self._batches[0].floats
        # the batches' values one after another, put back in the order of the names
        gathered = [p for positions in self._positions for p in positions]
        self._in_order = itemgetter(*sorted(range(len(gathered)), key=gathered.__getitem__))

    def read(self) -> list[float]:
        if self._single:
            b = self._batches[0]
            status = b.function(*b.args)
            if status > 1:  # (fmi2Warning passes)
                self._refused("getting", status)
            return b.values[:]
        values = []
        for b in self._batches:
            status = b.function(*b.args)
            if status > 1:
                self._refused("getting", status)
            values += b.values
        return list(map(float, self._in_order(values))) if len(values) > 1 else [float(values[0])]

    def _refused(self, what: str, status: int) -> None:
        raise self.failure(what, status)

    def failure(self, what: str, status: int) -> RunError:
        """The error of a get ("getting") or set ("setting") of these variables that returned ``status``."""
        return RunError(f"{self._sim.name}: {what} {', '.join(self.names)} returned "
                        f"{STATUS_NAMES.get(status, status)}{self._sim._last_error()}")

    def c_calls(self) -> list[tuple[str, int, object, list[int]]]:
        """The calls that read or write these variables, for a loop in C (``compiled_loop``): per
        type, (type, address of the fmi2Get/fmi2Set function, its value references, the positions
        of its variables among ``names``)."""
        return [(b.kind, ctypes.cast(b.function, ctypes.c_void_p).value, b.vrs, positions)
                for b, positions in zip(self._batches, self._positions)]

    def write(self, values: Sequence[float]) -> None:
        if self._single:
            b = self._batches[0]
            b.values[:] = values
            status = b.function(*b.args)
        else:
            status = 0
            for b, positions in zip(self._batches, self._positions):
                cast = b.cast
                for i, p in enumerate(positions):
                    b.values[i] = cast(values[p])
                status = max(status, b.function(*b.args))
        if status > 1:
            self._refused("setting", status)


class FmuAdapter(Adapter):
    """A Simulator seen by the algorithm: fixed lists of driven inputs and read outputs."""

    concurrent = False  # steps in the master's process, timed there (``algorithm.Node``)

    def __init__(self, sim: Simulator, input_names: list[str], output_names: list[str]):
        self.name = sim.name
        self.simulator = sim
        self.input_names = input_names
        self.output_names = output_names
        self._in = sim.batch(input_names, getter=False) if input_names else None
        self._out = sim.batch(output_names, getter=True) if output_names else None

    def write_inputs(self, values):
        if self._in is not None:
            self._in.write(values)

    def step(self, time, step_size):
        self.simulator.step(time, step_size)

    def read_outputs(self):
        return self._out.read() if self._out is not None else []

    def c_calls(self) -> CCalls:
        """Its doStep and its batches' calls as C functions (an FMI 3.0 simulator's raise RunError)."""
        do_step, component = self.simulator.c_calls()
        return CCalls(do_step, component, self._in.c_calls() if self._in is not None else [],
                      self._out.c_calls() if self._out is not None else [], self.call_failure)

    def call_failure(self, call: str, status: int, time: float) -> RunError:
        """The error its ``call`` ("setting" its inputs, "doStep" at ``time``, "getting" its outputs)
        raises for ``status`` (above warning), as the loop in C reports a failed call."""
        if call == "doStep":
            return self.simulator.step_failure(time, status)
        return (self._in if call == "setting" else self._out).failure(call, status)


def close_all(simulators: dict) -> list[str]:
    """Terminate and free every simulator (in this process or its own), also when one fails;
    returns the problems met while doing so, one line each."""
    problems = []
    for name, sim in simulators.items():
        try:
            sim.close()
        except Exception as exc:  # keep freeing the others
            problems.append(f"{name}: closing failed: {exc}")
    return problems
