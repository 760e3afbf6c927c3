"""The FMI 2.0 co-simulation calls of one FMU's shared library, through ctypes (FMI 2.0.x
standard, chapters 2.1 and 4.2): load it from an extracted FMU, instantiate, set up,
initialise, get and set values, step, terminate, free.

It stands where fmpy's ``FMU2Slave`` stood, with fmpy's conventions (the library from
``binaries/<platform>/``, loaded from its own folder; the resources as a ``file:`` URI;
a status above fmi2Warning raises), so that a run does not import fmpy, whose package
imports numpy and its simulation and plotting helpers (a third of a short run's time).
"""
from __future__ import annotations

import ctypes
import os
import pathlib
import sys
import zipfile
from ctypes import CFUNCTYPE, POINTER, Structure, byref, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p
from typing import Sequence

from cosim.fmu.platforms import platform_folder, platform_tuple

fmi2Component = c_void_p
fmi2Real, fmi2Integer, fmi2Boolean, fmi2String = c_double, c_int, c_int, c_char_p
fmi2ValueReference = c_uint
fmi2Status = c_int
WARNING = 1
CO_SIMULATION = 1
TERMINATED = 3  # fmi2StatusKind fmi2Terminated

fmi2CallbackLoggerTYPE = CFUNCTYPE(None, c_void_p, c_char_p, c_int, c_char_p, c_char_p)
fmi2CallbackAllocateMemoryTYPE = CFUNCTYPE(c_void_p, c_size_t, c_size_t)
fmi2CallbackFreeMemoryTYPE = CFUNCTYPE(None, c_void_p)
fmi2StepFinishedTYPE = CFUNCTYPE(None, c_void_p, c_int)


class fmi2CallbackFunctions(Structure):
    _fields_ = [("logger", fmi2CallbackLoggerTYPE), ("allocateMemory", fmi2CallbackAllocateMemoryTYPE),
                ("freeMemory", fmi2CallbackFreeMemoryTYPE), ("stepFinished", fmi2StepFinishedTYPE),
                ("componentEnvironment", c_void_p)]


_LIBC = ctypes.cdll.msvcrt if sys.platform.startswith("win") else ctypes.CDLL(None)
calloc, free = _LIBC.calloc, _LIBC.free  # the FMU's memory callbacks (the C library's own)
calloc.argtypes, calloc.restype = [c_size_t, c_size_t], c_void_p
free.argtypes, free.restype = [c_void_p], None
_unload = ctypes.windll.kernel32.FreeLibrary if sys.platform.startswith("win") else _LIBC.dlclose
_unload.argtypes = [c_void_p]

_TYPES = {"Real": fmi2Real, "Integer": fmi2Integer, "Boolean": fmi2Boolean, "String": fmi2String}
_VALUES = POINTER(fmi2ValueReference), c_size_t
#: name: (restype, the arguments after the component)
_SIGNATURES = {
    "fmi2Instantiate": (c_void_p, None),
    "fmi2SetupExperiment": (fmi2Status, [c_int, c_double, c_double, c_int, c_double]),
    "fmi2EnterInitializationMode": (fmi2Status, []),
    "fmi2ExitInitializationMode": (fmi2Status, []),
    "fmi2DoStep": (fmi2Status, [c_double, c_double, c_int]),
    "fmi2Terminate": (fmi2Status, []),
    "fmi2Reset": (fmi2Status, []),
    "fmi2FreeInstance": (None, []),
    **{f"fmi2{way}{kind}": (fmi2Status, [*_VALUES, POINTER(ctype)])
       for kind, ctype in _TYPES.items() for way in ("Get", "Set")},
}


class FmiCallError(Exception):
    """An FMI call returned a status above fmi2Warning (in fmpy's words)."""

    def __init__(self, function: str, status: int):
        label = ("ok", "warning", "discard", "error", "fatal", "pending")[status] if status in range(6) else \
            "illegal return code"
        super().__init__(f"{function} failed with status {status} ({label}).")
        self.function, self.status = function, status


#: What an instance needs of an FMU archive: its description, this platform's binaries (FMI 2.0's
#: folder and FMI 3.0's), its resources (the sources and documentation stay in the archive)
NEEDED = ("modelDescription.xml", "binaries/{platform}/", "binaries/{platform3}/", "resources/")


def extract(fmu: str, folder: str) -> str:
    """Unzip of an FMU what NEEDED names into ``folder`` (its entries were checked before,
    ``cosim.scenario.fmu_files``: none escapes it); returns the folder."""
    needed = tuple(entry.format(platform=platform_folder()[0], platform3=platform_tuple()) for entry in NEEDED)
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder, members=[name for name in archive.namelist() if name.startswith(needed)])
    return str(folder)


class Fmi2Slave:
    """One FMU library and one co-simulation instance of it."""

    def __init__(self, guid: str, unzip_dir: str, model_identifier: str, instance_name: str):
        self.guid, self.instance_name = guid, instance_name
        self.unzip_dir = unzip_dir
        folder, extension = platform_folder()
        library_dir = os.path.abspath(os.path.join(unzip_dir, "binaries", folder))
        library = os.path.join(library_dir, model_identifier + extension)
        if not os.path.isfile(library):
            raise FileNotFoundError(f"Cannot find shared library {library}.")
        work_dir = os.getcwd()
        os.chdir(library_dir)  # (as fmpy: a library may look for its dependencies beside it)
        try:
            self.dll = ctypes.CDLL(library)
        finally:
            os.chdir(work_dir)
        self.component = None
        self._functions = {}
        for name, (restype, argtypes) in _SIGNATURES.items():
            function = getattr(self.dll, name)
            function.restype = restype
            if argtypes is not None:
                function.argtypes = [fmi2Component, *argtypes]
            self._functions[name] = function

    def _call(self, name: str, *args) -> int:
        status = self._functions[name](self.component, *args)
        if status is not None and status > WARNING:
            raise FmiCallError(name, status)
        return status

    def instantiate(self, callbacks: fmi2CallbackFunctions, logging_on: bool) -> None:
        resources = pathlib.Path(self.unzip_dir, "resources").as_uri()
        self._callbacks = callbacks
        self.component = self._functions["fmi2Instantiate"](
            self.instance_name.encode("utf-8"), CO_SIMULATION, self.guid.encode("utf-8"), resources.encode("utf-8"),
            byref(callbacks), 0, int(logging_on))
        if not self.component:
            raise RuntimeError("Failed to instantiate model")

    def setup_experiment(self, start_time: float) -> None:
        self._call("fmi2SetupExperiment", 0, 0.0, start_time, 0, 0.0)

    def enter_initialization_mode(self) -> None:
        self._call("fmi2EnterInitializationMode")

    def exit_initialization_mode(self) -> None:
        self._call("fmi2ExitInitializationMode")

    def set(self, kind: str, references: Sequence[int], values: Sequence) -> None:
        """fmi2Set<kind> (Real, Integer, Boolean, String) of ``values`` at ``references``."""
        if kind == "String":
            values = [None if v is None else str(v).encode("utf-8") for v in values]
        n = len(references)
        self._call(f"fmi2Set{kind}", (fmi2ValueReference * n)(*references), n, (_TYPES[kind] * n)(*values))

    def get(self, kind: str, references: Sequence[int]) -> list:
        n = len(references)
        values = (_TYPES[kind] * n)()
        self._call(f"fmi2Get{kind}", (fmi2ValueReference * n)(*references), n, values)
        return list(values)

    def terminate(self) -> None:
        self._call("fmi2Terminate")

    def terminated(self) -> bool:
        """Does the slave ask to end the simulation (after an fmi2Discard from fmi2DoStep: FMI 2.0, 4.2.3,
        fmi2Terminated)? False where it cannot say."""
        function = getattr(self.dll, "fmi2GetBooleanStatus", None)  # (bound only when asked)
        if function is None:
            return False
        function.argtypes, function.restype = [fmi2Component, c_int, POINTER(fmi2Boolean)], fmi2Status
        value = fmi2Boolean(0)
        return function(self.component, TERMINATED, byref(value)) <= WARNING and bool(value.value)

    def reset(self) -> None:
        self._call("fmi2Reset")

    def free_instance(self) -> None:
        self._functions["fmi2FreeInstance"](self.component)
        self.component = None

    def free_library(self) -> None:
        _unload(self.dll._handle)
