"""The step loop in C (``native/master_loop.c``) for the runs it fits: every FMU an FMI 2.0 one
that never asks to end the simulation (PythonFMU's and ours) in this process (at one rate or
several), no scenario events; the others take the Python loop (``unfit_reason``). It does what
the Python loop (``step_loop.StepLoop``) does with the Gauss-Seidel or Jacobi algorithm, tick by tick,
without the Python work around each FMU call (a native FMU's doStep costs microseconds,
and the Python loop's own work per step was the larger part of an all-native run).

Python keeps what is not per step: the signals' values are computed ahead of each chunk
of ticks (at most ``CHUNK``, and as many as take about ``CHUNK_SECONDS``, so the stop
signal and the wall-clock deadline are looked at every few milliseconds even for slow FMUs), the rows go to the recorders in blocks, progress is reported
per chunk, and a failure becomes the error the Python loop would raise. The FMUs get the
same doubles as from the Python loop, in the same order, so the results are the same to
the bit (tests/master/test_compiled_loop.py).

The loop is handed one ``loop_plan.LoopPlan`` (the nodes' adapters, state, links and signals in
plain values) and hands back the nodes' states after each chunk (``Chunks.after_chunk``): it
reads no node and writes none.

The C code is ``native_library``'s, compiled on first use; without a C compiler, or with
``COSIM_LOOP=python``, every run takes the Python loop.
"""
from __future__ import annotations

import ctypes
import time
from ctypes import POINTER, Structure, c_double, c_int, c_longlong, c_size_t, c_uint, c_void_p
from typing import Protocol

from cosim.master.algorithm import NonFiniteOutput
from cosim.master.loop_plan import LoopPlan, NodeSetup, NodeState
from cosim.master.slave import CCalls

CHUNK = 256  # most ticks per call into C: the stop signal and the deadline are looked at between chunks
CHUNK_SECONDS = 0.005  # and at least this often (slow FMUs get shorter chunks, down to a tick)
#: native/master_loop.h's enums (tests/master/test_compiled_loop.py holds the two alike)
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


def unfit_reason(plan: LoopPlan) -> str:
    """Why the compiled loop cannot run this plan, or "" if it can: it calls FMI 2.0 FMUs of the
    master's process that never ask to end the simulation, with no scenario events (their capabilities,
    ``slave.Slave`` and ``slave.Adapter``)."""
    for node in plan.nodes:
        name, sim = node.adapter.name, node.adapter.simulator
        if sim.fmi_version != "2.0":
            return f"{name} is an FMI {sim.fmi_version} FMU; the compiled loop calls FMI 2.0 only"
        if sim.may_terminate:
            return f"{name} may ask to end the simulation (fmi2Terminated), which the Python loop handles"
    if plan.has_events:
        return "the scenario has events"
    for node in plan.nodes:
        if node.adapter.concurrent:
            return f"{node.adapter.name} runs in a process of its own"
        if node.manipulated:
            return "an input is overridden"
    return ""


class Chunks(Protocol):
    """What the compiled loop hands back between its chunks of ticks (``Execution``'s side)."""

    def before_chunk(self, k: int) -> None: ...  # the stop and deadline checks, progress

    def on_rows(self, block, n_rows: int) -> None: ...  # a chunk's rows, as the bytes of their doubles

    def after_chunk(self, states: list[NodeState]) -> None: ...  # the nodes as the Python loop leaves them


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
    """One run's plan (``loop_plan.LoopPlan``) in the C loop's terms; ``run`` steps it to the stop time."""

    def __init__(self, plan: LoopPlan, lib: ctypes.CDLL):
        lib.cosim_run_ticks.argtypes = [POINTER(_Node), c_int, c_int, c_longlong, c_longlong, c_longlong, c_longlong,
                                        POINTER(c_double), c_int, c_longlong, POINTER(_Columns), POINTER(c_double),
                                        POINTER(_Failure)]
        self.plan, self.lib = plan, lib
        self.tick = 0  # the tick reached
        self._keep: list = []  # every array the structures point into
        self.nodes = (_Node * len(plan.nodes))()
        self.signals: list = []  # the signal of each column of the signal table
        self.calls = [node.adapter.c_calls() for node in plan.nodes]  # (``slave.CCalls``)
        for s, node, calls in zip(self.nodes, plan.nodes, self.calls):
            self._describe(s, node, calls)
        self.columns = self._columns()

    def _keep_all(self, *arrays):
        self._keep.extend(arrays)
        return arrays

    def _describe(self, s: _Node, node: NodeSetup, calls: CCalls) -> None:
        s.do_step, s.component = calls.do_step, calls.component
        s.step_size = node.step_size
        s.n_inputs, s.n_outputs = len(node.inputs), len(node.outputs)
        s.inputs, s.outputs, s.held = self._keep_all(_doubles(node.inputs), _doubles(node.outputs),
                                                     _doubles(node.held))
        s.ticks, s.tick_end = node.ticks, node.tick
        for field, count, batches in (("in_batches", "n_in_batches", calls.inputs),
                                      ("out_batches", "n_out_batches", calls.outputs)):
            setattr(s, count, len(batches))
            for b, (kind, function, vrs, positions) in zip(getattr(s, field), batches):
                scratch = self._keep_all(_ints(positions), _doubles([0.0] * len(positions)),
                                         _ints([0] * len(positions)), vrs)
                b.type, b.function, b.n = (LOOP_REAL if kind == "Real" else LOOP_INT), function, len(positions)
                b.vrs, b.positions, b.reals, b.ints = ctypes.cast(vrs, POINTER(c_uint)), *scratch[:3]
        s.n_links = len(node.links)
        s.link_slot, s.link_node, s.link_output = self._keep_all(
            _ints([slot for slot, _, _ in node.links]), _ints([p for _, p, _ in node.links]),
            _ints([out for _, _, out in node.links]))
        s.n_signals, s.signal_offset = len(node.signals), len(self.signals)
        (s.signal_slot,) = self._keep_all(_ints([slot for slot, _ in node.signals]))
        self.signals += [signal for _, signal in node.signals]

    def _columns(self) -> _Columns:
        nodes, kinds, index, constants = [], [], [], []
        for position, kind, value in self.plan.columns:
            nodes.append(position)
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

    def run(self, n_ticks: int, out_every: int, chunks: Chunks) -> int:
        """Ticks 0 .. n_ticks - 1 in chunks, telling ``chunks`` before each, its rows and the nodes'
        states after it. Returns n_ticks; raises what the Python loop would at a failed call."""
        plan = self.plan
        width = 1 + self.columns.n_columns
        rows = (c_double * ((CHUNK // out_every + 2) * width))()
        table = (c_double * max(CHUNK * len(self.signals), 1))()
        failure = _Failure()
        k0, chunk = 0, 1  # the first chunk a tick: its time sizes the next (``_next_chunk``)
        while k0 < n_ticks:
            self.tick = k0
            chunks.before_chunk(k0)
            k1 = min(k0 + chunk, n_ticks)
            if self.signals:
                times = [plan.time(k) for k in range(k0, k1)]
                columns = [s.values_at(times) if hasattr(s, "values_at") else [s(t) for t in times]
                           for s in self.signals]  # (a held signal by its intervals, any other at each tick)
                table[:(k1 - k0) * len(self.signals)] = [v for row in zip(*columns) for v in row]
            started = time.perf_counter()
            n_rows = self.lib.cosim_run_ticks(self.nodes, len(plan.nodes), int(plan.jacobi), k0, k1, plan.start_ns,
                                              plan.base_ns, table, len(self.signals), out_every,
                                              ctypes.byref(self.columns), rows, ctypes.byref(failure))
            chunk = _next_chunk(chunk, time.perf_counter() - started)
            if n_rows:
                chunks.on_rows(memoryview(rows).cast("B")[:n_rows * width * 8], n_rows)
            failed = failure.what != FAILED_NOTHING
            states = self.states()
            chunks.after_chunk(states)
            self.tick = failure.tick if failed else k1
            if failed:
                raise self._error(failure, states)
            k0 = k1
        return n_ticks

    def states(self) -> list[NodeState]:
        """The nodes as the C loop leaves them (outputs, held outputs, last inputs, timings)."""
        return [NodeState(s.outputs[:s.n_outputs], s.held[:s.n_outputs], s.inputs[:s.n_inputs], s.tick_end,
                          s.step_seconds, s.exchange_seconds) for s in self.nodes]

    def _error(self, failure: _Failure, states: list[NodeState]) -> Exception:
        node, time = self.plan.nodes[failure.node], self.plan.time
        if failure.what == FAILED_NON_FINITE_OUTPUT:
            return NonFiniteOutput(node.adapter, states[failure.node].outputs, time(failure.tick + node.ticks))
        call = {FAILED_SETTING_INPUTS: "setting", FAILED_DO_STEP: "doStep", FAILED_GETTING_OUTPUTS: "getting"}
        return self.calls[failure.node].failure(call[failure.what], failure.status, time(failure.tick))
