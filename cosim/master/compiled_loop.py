"""The step loop in C (``native/master_loop.c``) for the runs it fits: every FMU an FMI 2.0 one
that never asks to end the simulation (PythonFMU's and ours) in this process (at one rate or
several), no scenario events; the others take the Python loop (``unfit_reason``). It does what
``Execution.run``'s loop does with the Gauss-Seidel or Jacobi algorithm, tick by tick,
without the Python work around each FMU call (a native FMU's doStep costs microseconds,
and the Python loop's own work per step was the larger part of an all-native run).

Python keeps what is not per step: the signals' values are computed ahead of each chunk
of ticks (at most ``CHUNK``, and as many as take about ``CHUNK_SECONDS``, so the stop
signal and the wall-clock deadline are looked at every few milliseconds even for slow FMUs), the rows go to the recorders in blocks, progress is reported
per chunk, and a failure becomes the error the Python loop would raise. The FMUs get the
same doubles as from the Python loop, in the same order, so the results are the same to
the bit (tests/test_compiled_loop.py).

The C code is ``native_library``'s, compiled on first use; without a C compiler, or with
``COSIM_LOOP=python``, every run takes the Python loop.
"""
from __future__ import annotations

import ctypes
import time
from ctypes import POINTER, Structure, c_double, c_int, c_longlong, c_size_t, c_uint, c_void_p

from cosim.master.algorithm import NonFiniteOutput

CHUNK = 256  # most ticks per call into C: the stop signal and the deadline are looked at between chunks
CHUNK_SECONDS = 0.005  # and at least this often (slow FMUs get shorter chunks, down to a tick)
#: native/master_loop.h's enums (tests/test_compiled_loop.py holds the two alike)
LOOP_REAL, LOOP_INT = 0, 1  # Batch.type
COLUMN_KINDS = {"output": 0, "input": 1, "constant": 2}  # Columns.kind: COLUMN_OUTPUT, _INPUT, _CONSTANT
FAILED_NOTHING, FAILED_SETTING_INPUTS, FAILED_DO_STEP, FAILED_GETTING_OUTPUTS, FAILED_NON_FINITE_OUTPUT = range(5)


class _Batch(Structure):
    _fields_ = [("type", c_int), ("function", c_void_p), ("vrs", POINTER(c_uint)), ("n", c_size_t),
                ("positions", POINTER(c_int)), ("reals", POINTER(c_double)), ("ints", POINTER(c_int))]


class _Node(Structure):
    _fields_ = [("component", c_void_p), ("do_step", c_void_p), ("step_size", c_double),
                ("n_inputs", c_int), ("n_outputs", c_int), ("inputs", POINTER(c_double)),
                ("outputs", POINTER(c_double)), ("held", POINTER(c_double)),
                ("n_in_batches", c_int), ("n_out_batches", c_int), ("in_batches", _Batch * 3),
                ("out_batches", _Batch * 3), ("n_links", c_int), ("link_slot", POINTER(c_int)),
                ("link_node", POINTER(c_int)), ("link_output", POINTER(c_int)), ("n_signals", c_int),
                ("signal_slot", POINTER(c_int)), ("signal_offset", c_int), ("step_seconds", c_double),
                ("exchange_seconds", c_double), ("ticks", c_int), ("tick_end", c_longlong)]


class _Columns(Structure):
    _fields_ = [("n_columns", c_int), ("node", POINTER(c_int)), ("kind", POINTER(c_int)),
                ("index", POINTER(c_int)), ("constants", POINTER(c_double))]


class _Failure(Structure):
    _fields_ = [("tick", c_longlong), ("node", c_int), ("what", c_int), ("status", c_int)]


def unfit_reason(execution) -> str:
    """Why the compiled loop cannot run this execution, or "" if it can."""
    nodes = execution.algorithm.nodes
    for node in nodes:
        sim = getattr(node.sim, "sim", None)
        if getattr(sim, "fmi_version", "2.0") != "2.0":
            return f"{node.sim.name} is an FMI {sim.fmi_version} FMU; the compiled loop calls FMI 2.0 only"
        if getattr(sim, "may_terminate", False):
            return f"{node.sim.name} may ask to end the simulation (fmi2Terminated), which the Python loop handles"
    if execution.scenario.events:
        return "the scenario has events"
    for node in nodes:
        if node.concurrent or not hasattr(node.sim, "input_batch"):
            return f"{node.sim.name} runs in a process of its own"
        if node.override or node.bias:
            return "an input is overridden"
    return ""


def _next_chunk(chunk: int, seconds: float) -> int:
    """The ticks of the next chunk: as many as take about CHUNK_SECONDS at this chunk's pace."""
    if seconds <= 0.0:
        return CHUNK
    return max(1, min(CHUNK, int(chunk * CHUNK_SECONDS / seconds)))


def _ints(values) -> ctypes.Array:
    return (c_int * max(len(values), 1))(*values)


def _doubles(values) -> ctypes.Array:
    return (c_double * max(len(values), 1))(*values)


class CompiledLoop:
    """One execution's wiring in the C loop's terms; ``run`` steps it to the stop time."""

    def __init__(self, execution, lib: ctypes.CDLL):
        lib.cosim_run_ticks.argtypes = [POINTER(_Node), c_int, c_int, c_longlong, c_longlong, c_longlong, c_longlong,
                                        POINTER(c_double), c_int, c_longlong, POINTER(_Columns), POINTER(c_double),
                                        POINTER(_Failure)]
        self.execution, self.lib = execution, lib
        self.tick = 0  # the tick reached
        self.order = execution.algorithm.nodes
        self.jacobi = not execution.algorithm.newest_outputs
        self._keep: list = []  # every array the structures point into
        self.nodes = (_Node * len(self.order))()
        self.signals: list = []  # the signal of each column of the signal table
        position = {id(node): i for i, node in enumerate(self.order)}
        for i, node in enumerate(self.order):
            self._describe(self.nodes[i], node, position)
        self.columns = self._columns(position)

    def _keep_all(self, *arrays):
        self._keep.extend(arrays)
        return arrays

    def _describe(self, s: _Node, node, position: dict) -> None:
        adapter, plan = node.sim, node.plan()
        inputs = list(node.last_inputs)  # (its constant slots keep their values: no override, no bias)
        s.do_step, s.component = adapter.sim.c_calls()
        s.step_size = node.step_size
        s.n_inputs, s.n_outputs = len(inputs), len(node.current)
        values = self._keep_all(_doubles(inputs), _doubles(node.current), _doubles(node.previous))
        s.inputs, s.outputs, s.held = values
        s.ticks, s.tick_end = node.ticks, node.tick
        for field, count, batch in (("in_batches", "n_in_batches", adapter.input_batch),
                                    ("out_batches", "n_out_batches", adapter.output_batch)):
            calls = batch.c_calls() if batch is not None else []
            setattr(s, count, len(calls))
            for b, (kind, function, vrs, positions) in zip(getattr(s, field), calls):
                scratch = self._keep_all(_ints(positions), _doubles([0.0] * len(positions)),
                                         _ints([0] * len(positions)), vrs)
                b.type, b.function, b.n = (LOOP_REAL if kind == "Real" else LOOP_INT), function, len(positions)
                b.vrs, b.positions, b.reals, b.ints = ctypes.cast(vrs, POINTER(c_uint)), *scratch[:3]
        s.n_links = len(plan.links)
        s.link_slot, s.link_node, s.link_output = self._keep_all(
            _ints([slot for slot, _, _ in plan.links]), _ints([position[id(p)] for _, p, _ in plan.links]),
            _ints([out for _, _, out in plan.links]))
        s.n_signals, s.signal_offset = len(plan.signals), len(self.signals)
        (s.signal_slot,) = self._keep_all(_ints([slot for slot, _ in plan.signals]))
        self.signals += [signal for _, signal in plan.signals]

    def _columns(self, position: dict) -> _Columns:
        nodes, kinds, index, constants = [], [], [], []
        for kind, instance, value in self.execution.column_sources():
            nodes.append(position[id(self.execution.nodes[instance])])
            kinds.append(COLUMN_KINDS[kind])
            if kind == "constant":
                index.append(len(constants))
                constants.append(value)
            else:
                index.append(value)
        c = _Columns()
        c.n_columns = len(kinds)
        c.node, c.kind, c.index, c.constants = self._keep_all(_ints(nodes), _ints(kinds), _ints(index),
                                                              _doubles(constants))
        return c

    def run(self, n_ticks: int, out_every: int, emit_rows, between_chunks) -> int:
        """Ticks 0 .. n_ticks - 1 in chunks: ``emit_rows(block, n_rows)`` gets each chunk's rows,
        ``between_chunks(k)`` runs before the chunk from tick k (the stop and deadline checks,
        progress). Returns n_ticks; raises what the Python loop would at a failed call."""
        algorithm = self.execution.algorithm
        width = 1 + self.columns.n_columns
        rows = (c_double * ((CHUNK // out_every + 2) * width))()
        table = (c_double * max(CHUNK * len(self.signals), 1))()
        failure = _Failure()
        start_ns, base_ns = algorithm.start_ns, algorithm.base_ns
        k0, chunk = 0, 1  # the first chunk a tick: its time sizes the next (``_next_chunk``)
        while k0 < n_ticks:
            self.tick = k0
            between_chunks(k0)
            k1 = min(k0 + chunk, n_ticks)
            if self.signals:
                times = [algorithm.time(k) for k in range(k0, k1)]
                columns = [s.values_at(times) if hasattr(s, "values_at") else [s(t) for t in times]
                           for s in self.signals]  # (a held signal by its intervals, any other at each tick)
                table[:(k1 - k0) * len(self.signals)] = [v for row in zip(*columns) for v in row]
            started = time.perf_counter()
            n_rows = self.lib.cosim_run_ticks(self.nodes, len(self.order), int(self.jacobi), k0, k1, start_ns,
                                              base_ns, table, len(self.signals), out_every, ctypes.byref(self.columns),
                                              rows, ctypes.byref(failure))
            chunk = _next_chunk(chunk, time.perf_counter() - started)
            if n_rows:
                emit_rows(memoryview(rows).cast("B")[:n_rows * width * 8], n_rows)
            failed = failure.what != FAILED_NOTHING
            self._update_nodes(failure.tick if failed else k1)
            if failed:
                raise self._error(failure)
            k0 = k1
        return n_ticks

    def _update_nodes(self, tick: int) -> None:
        """The nodes as the Python loop leaves them (outputs, last inputs, timings)."""
        for s, node in zip(self.nodes, self.order):
            node.current, node.previous = s.outputs[:s.n_outputs], s.held[:s.n_outputs]
            node.last_inputs = s.inputs[:s.n_inputs]
            node.tick = s.tick_end
            node.step_seconds, node.exchange_seconds = s.step_seconds, s.exchange_seconds
        self.tick = tick

    def _error(self, failure: _Failure) -> Exception:
        node = self.order[failure.node]
        adapter, time = node.sim, self.execution.algorithm.time
        if failure.what == FAILED_SETTING_INPUTS:
            return adapter.input_batch.failure("setting", failure.status)
        if failure.what == FAILED_DO_STEP:
            return adapter.sim.step_failure(time(failure.tick), failure.status)
        if failure.what == FAILED_GETTING_OUTPUTS:
            return adapter.output_batch.failure("getting", failure.status)
        # FAILED_NON_FINITE_OUTPUT
        return NonFiniteOutput(adapter, node.current, time(failure.tick + node.ticks))
