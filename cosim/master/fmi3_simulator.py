"""One FMI 3.0 co-simulation FMU instance, as ``simulator.Simulator`` is one of FMI 2.0: the
same calls for the master (set, step and get by name, batches of variables for the loop).

The lifecycle goes through fmpy's ``FMU3Slave`` (``fmpy.fmi3``): fmi3InstantiateCoSimulation
(no event mode, no early return: the master steps on a fixed grid), fmi3EnterInitializationMode
(start time, no stop time) and fmi3ExitInitializationMode, fmi3Terminate, fmi3FreeInstance
(FMI 3.0, 2.3 and 4.2). The per-step calls (fmi3Set<Type>, fmi3DoStep, fmi3Get<Type>) are the
library's own C functions bound once with their FMI 3.0 signatures, as the FMI 2.0 simulator
binds its own: fmi3DoStep(instance, currentCommunicationPoint, communicationStepSize,
noSetFMUStatePriorToCurrentPoint, &eventHandlingNeeded, &terminateSimulation, &earlyReturn,
&lastSuccessfulTime), and fmi3Get/SetX(instance, valueReferences, nValueReferences, values,
nValues). fmpy (and numpy with it) is imported only by a run with an FMI 3.0 FMU.

The FMI 3.0 types are exchanged as the master's kinds (``fmu_info.KINDS``): Float64 and Float32
as Real, the integer types and enumerations (read and written as Int64, FMI 3.0, 2.4.7.5) as
Integer, Boolean as Boolean. A terminateSimulation from fmi3DoStep ends the run after that step
(``step_loop.StepLoop``).
"""
from __future__ import annotations

from ctypes import (POINTER, byref, c_bool, c_double, c_float, c_int8, c_int16, c_int32, c_int64, c_size_t,
                    c_uint, c_uint8, c_uint16, c_uint32, c_uint64, c_void_p)
from typing import Sequence

from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave

from cosim.errors import RunError
from cosim.master.simulator import CASTS, Simulator, Batch
from cosim.fmu.fmu_info import variables_of

#: the C type of each FMI 3.0 type the master exchanges (FMI 3.0, 2.2.2, fmi3PlatformTypes.h)
CTYPES = {"Float64": c_double, "Float32": c_float, "Int8": c_int8, "UInt8": c_uint8, "Int16": c_int16,
          "UInt16": c_uint16, "Int32": c_int32, "UInt32": c_uint32, "Int64": c_int64, "UInt64": c_uint64,
          "Boolean": c_bool}
#: the Get/Set functions of a type that has none of its own
CALL_TYPES = {"Enumeration": "Int64"}


class Fmi3Simulator(Simulator):
    """An instantiated FMI 3.0 co-simulation FMU: set, step and get by name; lifecycle errors
    become RunError naming the FMI 3.0 function."""

    fmi_version = "3.0"
    CALL_ERRORS = (FMICallException,)  # (fmpy's, with the status as ours has it)
    DO_STEP = "fmi3DoStep"

    def __init__(self, instance_name: str, model_description, unzip_dir: str):  # noqa: super().__init__ is FMI 2.0's
        self.name = instance_name
        self.model_description = model_description
        self.variables = variables_of(model_description)
        self.messages: list[tuple[int, str]] = []
        self.fatal = False
        self.terminated = False  # terminateSimulation came back from fmi3DoStep
        self.may_terminate = True
        self._instantiated = False
        try:
            self._fmu = FMU3Slave(guid=model_description.guid, unzipDirectory=unzip_dir,
                                  modelIdentifier=model_description.coSimulation.modelIdentifier,
                                  instanceName=instance_name)
        except Exception as exc:  # fmpy: no binary for this platform, or a library that does not load
            raise RunError(f"{instance_name}: cannot load the FMI 3.0 library: {exc}") from exc
        self._do_step = self._bound("fmi3DoStep", [c_void_p, c_double, c_double, c_bool, POINTER(c_bool),
                                                   POINTER(c_bool), POINTER(c_bool), POINTER(c_double)])
        self._flags = (c_bool(), c_bool(), c_bool(), c_double())  # event, terminate, early return, last time
        self._flag_refs = tuple(byref(flag) for flag in self._flags)
        try:
            self._fmu.instantiate(loggingOn=True, logMessage=self._on_log3)
        except Exception as exc:
            raise RunError(f"{instance_name}: fmi3InstantiateCoSimulation failed{self._last_error()}") from exc
        self._instantiated = True

    def _bound(self, name: str, argtypes: list):
        function = self._fmu.dll[name]  # (a function object of our own: fmpy's bindings stay as they are)
        function.argtypes, function.restype = argtypes, c_int32
        return function

    def _on_log3(self, env, status, category, message):
        self._on_log(env, None, status, category, message)

    # ---- lifecycle -------------------------------------------------------------
    def setup(self, start_time: float) -> None:
        """FMI 3.0 has no fmi2SetupExperiment: the start time goes with fmi3EnterInitializationMode."""
        self._checked("fmi3EnterInitializationMode", self._fmu.enterInitializationMode, None, start_time)

    def exit_initialization(self) -> None:
        self._checked("fmi3ExitInitializationMode", self._fmu.exitInitializationMode)

    def _call_type(self, name: str) -> str:
        var = self.variables[name]
        return CALL_TYPES.get(var.fmi_type, var.fmi_type)

    def set_values(self, values: dict[str, object]) -> None:
        """Set variables by name (any type), for parameters and start values."""
        for name, value in values.items():
            var, kind = self.variables[name], self._call_type(name)
            self._checked(f"setting {name}", getattr(self._fmu, f"set{kind}"), [var.value_reference],
                          [CASTS[var.type](value)])

    def get_values(self, names: Sequence[str]) -> list:
        return [self._checked(f"getting {name}", getattr(self._fmu, f"get{self._call_type(name)}"),
                              [self.variables[name].value_reference])[0] for name in names]

    def new_batch(self, kind: str, vrs: Sequence[int], getter: bool) -> Batch:
        kind = CALL_TYPES.get(kind, kind)
        if kind not in CTYPES:
            raise RunError(f"{self.name}: {kind} variables cannot be exchanged")
        ctype = CTYPES[kind]
        function = self._bound(f"fmi3{'Get' if getter else 'Set'}{kind}",
                               [c_void_p, POINTER(c_uint), c_size_t, POINTER(ctype), c_size_t])
        return Batch(function, ctype, self._fmu.component, kind, vrs, counted=True)

    def step(self, time: float, step_size: float) -> None:
        status = self._do_step(self._fmu.component, time, step_size, True, *self._flag_refs)
        if status > 1:
            raise self.step_failure(time, status)
        if self._flags[1].value:  # terminateSimulation: the step stands, the run ends after it
            self.terminated = True

    def c_calls(self) -> tuple[int, int]:
        raise RunError(f"{self.name}: the compiled loop calls FMI 2.0 FMUs only")  # (compiled_loop.unfit_reason)

    def _free(self) -> None:
        self._fmu.freeInstance()  # (fmpy's: fmi3FreeInstance, then the library is unloaded)
