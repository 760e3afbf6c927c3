"""The project's FMUs driven in a test: ``LoadedFmu``, a built FMU loaded through fmpy with its log
captured; ``Shell``, an FMU's Python class (pythonfmu_src) run in this process through pythonfmu's
Python slave API, as its C layer calls it."""
from __future__ import annotations

import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from pythonfmu import Boolean, Integer, Real
from pythonfmu.enums import Fmi2Status

from cosim.fmu import pythonfmu_exit
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)


class LoadedFmu:
    """An instantiated, initialised FMU with variable names resolved once."""

    def __init__(self, path, instance_name="instance", parameters=None, inputs=None,
                 start_time=0.0, unzip_dir=None):
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.types = {v.name: v.type for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self._unzip = unzip_dir or extract(path)
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self._unzip,
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self._callbacks = callbacks  # keep the ctypes callbacks alive
        self.fmu.instantiate(loggingOn=True, callbacks=callbacks)
        self.initialise(parameters, inputs, start_time)

    def _log(self, env, instance, status, category, message):
        self.messages.append((status, (message or b"").decode(errors="replace")))

    def initialise(self, parameters=None, inputs=None, start_time=0.0):
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.set(**(parameters or {}), **(inputs or {}))
        self.fmu.exitInitializationMode()
        self.time = start_time

    def set(self, **values):
        for name, value in values.items():
            if self.types[name] == "Real":
                self.fmu.setReal([self.vr[name]], [float(value)])
            elif self.types[name] == "Integer":
                self.fmu.setInteger([self.vr[name]], [int(value)])
            else:
                self.fmu.setBoolean([self.vr[name]], [bool(value)])

    def get(self, *names):
        getters = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger, "Boolean": self.fmu.getBoolean}
        return [getters[self.types[n]]([self.vr[n]])[0] for n in names]

    def step(self, h):
        """One doStep; returns the fmi2Status (0 ok) instead of raising."""
        try:
            status = self.fmu.fmi2DoStep(self.fmu.component, self.time, h, 1)
        except FMICallException as exc:
            status = exc.status
        if status == 0:
            self.time += h
        return status

    def outputs(self):
        return [v.name for v in self.md.modelVariables if v.causality == "output"]

    def close(self):
        try:
            self.fmu.terminate()
        finally:
            self.fmu.fmi2FreeInstance(self.fmu.component)
            pythonfmu_exit.release(self.fmu.dll)  # before the handle closes (cosim/fmu/pythonfmu_exit.py)
            self.fmu.freeLibrary()


H = 1e-4  # [s] the paper scenario's communication step: a Shell's default step


class Shell:
    """One shell instance, set and read by variable name through its value references."""

    def __init__(self, cls, name="inst", start_time=0.0, **values):
        self.slave = cls(instance_name=name)
        self.vr = {v.name: v.value_reference for v in self.slave.vars.values()}
        self.kind = {v.name: type(v) for v in self.slave.vars.values()}
        self.time = start_time
        self.slave.setup_experiment(start_time)
        self.slave.enter_initialization_mode()
        self.set(**values)
        self.slave.exit_initialization_mode()

    def set(self, **values):
        s = self.slave
        for name, value in values.items():
            setter = {Real: s.set_real, Integer: s.set_integer, Boolean: s.set_boolean}[self.kind[name]]
            setter([self.vr[name]], [value])

    def get(self, *names):
        return self.slave.get_real([self.vr[n] for n in names])

    def step(self, h=H):
        ok = self.slave.do_step(self.time, h)
        self.time += h
        return ok

    def save(self, serialise=True):
        """The FMU state (through its JSON bytes, as fmi2SerializeFMUstate) and the time."""
        state = self.slave._get_fmu_state()
        if serialise:
            state = self.slave._fmu_state_from_bytes(self.slave._fmu_state_to_bytes(state))
        return state, self.time

    def restore(self, saved):
        state, self.time = saved
        self.slave._set_fmu_state(state)

    def errors(self):
        return [m.msg for m in self.slave.log_queue if m.status == Fmi2Status.error]
