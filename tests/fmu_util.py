"""Loading the project's FMUs through fmpy in a test, with their log captured."""
from __future__ import annotations

import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException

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
