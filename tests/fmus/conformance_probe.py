"""Drive one FMU through the FMI 2.0 state machine with wrong calls and bad arguments, each in a
fresh instance, and print what each call returned, what was logged and whether an output changed,
as JSON (run as a process of its own by tests/fmus/test_conformance.py, so a crash is a result too).

usage: python conformance_probe.py FMU [CASE ...]

A case answered by fmi2Fatal ends the process: FMI 2.0 (section 2.1.3) lets a host call nothing
more on any instance after it, so its outputs are not read again ("outputs_unchanged": null), the
results so far are printed, and the process ends with os._exit (no library destructor runs; so it
ends after the last case too: pythonfmu 0.7's teardown frees its state twice). The caller runs the
remaining cases in a new process (tests/fmus/test_conformance.py).
"""
from __future__ import annotations

import ctypes
import json
import math
import os
import sys
from ctypes import byref, c_char, c_double, c_int, c_size_t, c_uint, c_void_p, POINTER

import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                       fmi2CallbackLoggerTYPE)

H = 1e-4
FATAL = 4
UNKNOWN_VR = 999_999


class Instance:
    def __init__(self, path, unzip, md, guid=None):
        self.md = md
        self.messages = []
        self.fmu = FMU2Slave(guid=guid or md.guid, unzipDirectory=unzip,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="dut")
        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(self._log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self._callbacks = callbacks
        self.fmu.fmi2Instantiate  # bound
        self.fmu.instantiate(loggingOn=True, callbacks=callbacks)
        self.lib = self.fmu.dll
        self.c = self.fmu.component
        self.time = 0.0

    def _log(self, env, instance, status, category, message):
        self.messages.append((int(status), (message or b"").decode(errors="replace")))

    def raw(self, name, *args, argtypes=None):
        f = getattr(self.lib, name)
        f.restype = c_int
        if argtypes:
            f.argtypes = [c_void_p, *argtypes]
        return int(f(self.c, *args))

    def initialise(self):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def step(self, t=None, h=H):
        t = self.time if t is None else t
        status = self.raw("fmi2DoStep", c_double(t), c_double(h), c_int(1),
                          argtypes=[c_double, c_double, c_int])
        if status <= 1:
            self.time = t + h
        return status

    def outputs(self):
        refs = [v.valueReference for v in self.md.modelVariables if v.causality == "output" and v.type == "Real"]
        values = (c_double * len(refs))()
        status = self.raw("fmi2GetReal", (c_uint * len(refs))(*refs), c_size_t(len(refs)), values,
                          argtypes=[POINTER(c_uint), c_size_t, POINTER(c_double)])
        return status, [float(v) for v in values]


def _vr(md, causality=None, type_=None, variability=None):
    for v in md.modelVariables:
        if (causality is None or v.causality == causality) and (type_ is None or v.type == type_) and \
                (variability is None or v.variability == variability):
            return v.valueReference
    return None


def _array(ctype, values):
    return (ctype * len(values))(*values)


def cases(md):
    """name -> (state before, call(instance) -> status); state "step" (initialised) or "instantiated"."""
    real_in = _vr(md, "input", "Real")
    real_out = _vr(md, "output", "Real")
    fixed = _vr(md, "parameter", "Real", "fixed")
    other_type = _vr(md, None, "Integer") or _vr(md, None, "Boolean")
    R, I, B = c_double, c_int, c_int
    V = POINTER(c_uint)

    def get(kind, ctype, vr):
        return lambda d: d.raw(f"fmi2Get{kind}", _array(c_uint, [vr]), c_size_t(1), (ctype * 1)(),
                               argtypes=[V, c_size_t, POINTER(ctype)])

    def set_(kind, ctype, vr, value):
        return lambda d: d.raw(f"fmi2Set{kind}", _array(c_uint, [vr]), c_size_t(1), _array(ctype, [value]),
                               argtypes=[V, c_size_t, POINTER(ctype)])

    def get_string(vr):
        return lambda d: d.raw("fmi2GetString", _array(c_uint, [vr]), c_size_t(1), (ctypes.c_char_p * 1)(),
                               argtypes=[V, c_size_t, POINTER(ctypes.c_char_p)])

    def stepped(t_of, h):
        return lambda d: d.step(t_of(d), h)

    found = {
        "get Real, unknown reference": ("step", get("Real", R, UNKNOWN_VR)),
        "set Real, unknown reference": ("step", set_("Real", R, UNKNOWN_VR, 1.0)),
        "get Integer, unknown reference": ("step", get("Integer", I, UNKNOWN_VR)),
        "set Integer, unknown reference": ("step", set_("Integer", I, UNKNOWN_VR, 1)),
        "get Boolean, unknown reference": ("step", get("Boolean", B, UNKNOWN_VR)),
        "set Boolean, unknown reference": ("step", set_("Boolean", B, UNKNOWN_VR, 1)),
        "get String, unknown reference": ("step", get_string(UNKNOWN_VR)),
        "set Real on an output": ("step", set_("Real", R, real_out, 1.0)),
        "do step, negative step size": ("step", stepped(lambda d: d.time, -H)),
        "do step, zero step size": ("step", stepped(lambda d: d.time, 0.0)),
        "do step, NaN step size": ("step", stepped(lambda d: d.time, math.nan)),
        "do step, a gap in the communication points": ("step", stepped(lambda d: d.time + 5 * H, H)),
        "do step, back in time": ("step", stepped(lambda d: d.time - 2 * H, H)),
        "do step before initialisation": ("instantiated", stepped(lambda d: 0.0, H)),
        "do step in initialisation mode": ("init", stepped(lambda d: 0.0, H)),
        "do step after terminate": ("terminated", stepped(lambda d: d.time, H)),
        "setup experiment in step mode": ("step", lambda d: d.raw("fmi2SetupExperiment", c_int(0), c_double(0),
                                                                   c_double(0.0), c_int(0), c_double(0),
                                                                   argtypes=[c_int, c_double, c_double, c_int,
                                                                             c_double])),
        "enter initialisation in step mode": ("step", lambda d: d.raw("fmi2EnterInitializationMode")),
        "exit initialisation in step mode": ("step", lambda d: d.raw("fmi2ExitInitializationMode")),
        "exit initialisation before entering it": ("instantiated", lambda d: d.raw("fmi2ExitInitializationMode")),
        "get output derivatives": ("step", lambda d: d.raw("fmi2GetRealOutputDerivatives", _array(c_uint, [real_out]),
                                                            c_size_t(1), _array(c_int, [1]), (c_double * 1)(),
                                                            argtypes=[V, c_size_t, POINTER(c_int),
                                                                      POINTER(c_double)])),
        "set input derivatives": ("step", lambda d: d.raw("fmi2SetRealInputDerivatives", _array(c_uint, [real_in]),
                                                           c_size_t(1), _array(c_int, [1]), _array(c_double, [1.0]),
                                                           argtypes=[V, c_size_t, POINTER(c_int), POINTER(c_double)])),
        "cancel step without an asynchronous step": ("step", lambda d: d.raw("fmi2CancelStep")),
        "get status of an asynchronous step": ("step", lambda d: d.raw("fmi2GetStatus", c_int(0), byref(c_int()),
                                                                        argtypes=[c_int, POINTER(c_int)])),
        "set FMU state to null": ("step", lambda d: d.raw("fmi2SetFMUstate", c_void_p(None), argtypes=[c_void_p])),
        "deserialise garbage as FMU state": ("step", lambda d: d.raw("fmi2DeSerializeFMUstate",
                                                                      (c_char * 16)(*b"not a state at 1"),
                                                                      c_size_t(16), byref(c_void_p()),
                                                                      argtypes=[POINTER(c_char), c_size_t,
                                                                                POINTER(c_void_p)])),
    }
    if real_in is not None:
        found["set Real NaN on an input"] = ("step", set_("Real", R, real_in, math.nan))
        found["set Real infinity on an input"] = ("step", set_("Real", R, real_in, math.inf))
    if fixed is not None:
        found["set a fixed parameter in step mode"] = ("step", set_("Real", R, fixed, 1.0))
    if other_type is not None:
        found["get Real of a non-Real variable"] = ("step", get("Real", R, other_type))
        found["set Real of a non-Real variable"] = ("step", set_("Real", R, other_type, 1.0))
    return found


def run_case(path, unzip, md, state, call):
    d = Instance(path, unzip, md)
    if state in ("step", "terminated"):
        d.initialise()
        d.step()
    elif state == "init":
        d.fmu.setupExperiment(startTime=0.0)
        d.fmu.enterInitializationMode()
    if state == "terminated":
        d.raw("fmi2Terminate")
    before = d.outputs()[1] if state != "instantiated" else None
    logged = len(d.messages)
    status = call(d)
    messages = [m for s, m in d.messages[logged:] if s >= 3]
    if status == FATAL:  # no further call to any instance (FMI 2.0, 2.1.3)
        return {"status": status, "errors_logged": messages, "outputs_unchanged": None,
                "next_step": None, "next_step_errors": []}
    after = d.outputs()[1] if state != "instantiated" else None
    logged = len(d.messages)
    next_step = d.step() if state == "step" else None
    next_messages = [m for s, m in d.messages[logged:] if s >= 3]
    unchanged = before == after or (before is not None and all(
        (a == b) or (math.isnan(a) and math.isnan(b)) for a, b in zip(before, after)))
    return {"status": status, "errors_logged": messages, "outputs_unchanged": bool(unchanged),
            "next_step": next_step, "next_step_errors": next_messages}


def main():
    path = sys.argv[1]
    md = read_model_description(path)
    unzip = extract(path)
    found = cases(md)
    results = {}
    for name in sys.argv[2:] or list(found):
        results[name] = run_case(path, unzip, md, *found[name])
        if results[name]["status"] == FATAL:
            break
    # the verdicts printed, the process ends without the interpreter's teardown: after fmi2Fatal a
    # host may call nothing more, and otherwise the teardown is where pythonfmu 0.7 frees its global
    # state twice (docs/fmus.md), which corrupted the heap once in some hundred runs under load
    print(json.dumps(results), flush=True)
    os._exit(0)


if __name__ == "__main__":
    main()
