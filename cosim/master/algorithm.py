"""Fixed-step, multi-rate co-simulation algorithms: Gauss-Seidel and Jacobi.

Time is an integer count of base steps (ticks). Node n steps every ``ticks``
base steps; at tick k it is *due* if k is a multiple of its ticks. Exchange
rules (docs/master-algorithm.md):

- Hold: an input keeps the value it was given at the start of the receiving
  node's step for that whole step (zero-order hold); there is no extrapolation.
- Jacobi: every due node takes its inputs before any node steps, from the
  outputs as they were at tick k: a producer that is in the middle of a longer
  step gives the value from the start of that step.
- Gauss-Seidel: due nodes step one after another in the given order, and each
  takes the newest outputs, including those just computed at this tick by a
  node earlier in the order.

A node whose adapter is ``concurrent`` (an FMU in a process of its own,
cosim.master.remote) is started first, with its inputs as of tick k, and collected last,
so it steps while the master steps the others; the others see its new outputs
from the next tick on. Under Jacobi that is Jacobi's own rule, so the results are
those of a run in one process; under Gauss-Seidel the node is exchanged as under
Jacobi and the others keep the Gauss-Seidel order among themselves.

A node keeps its outputs at the end of its last step (``current``, valid from
tick ``tick``) and at its start (``previous``), which is all both rules need.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from time import perf_counter
from typing import Callable, Optional

from cosim.errors import RunError
from cosim.master.slave import Adapter


class NonFiniteOutput(ArithmeticError):
    """An FMU gave a NaN or infinite output; the message names instance, variable, time."""

    def __init__(self, adapter: Adapter, values, time):
        names = adapter.output_names
        bad = next(n for n, v in zip(names, values) if not math.isfinite(v))
        value = values[names.index(bad)]
        super().__init__(f"{adapter.name}: output {bad} is {value!r} at t={time:.9g} s (after a step "
                         f"that reported ok)")


@dataclass
class FromOutput:
    """An input fed by output ``slot`` of another node."""

    node: "Node"
    slot: int


@dataclass
class FromSignal:
    """An input fed by a function of time."""

    signal: Callable[[float], float]


@dataclass
class Node:
    """One FMU instance in the algorithm: its adapter (``slave.Adapter``), its inputs' sources,
    the scenario events' overrides and biases of them, and its outputs at both ends of its step."""

    adapter: Adapter
    ticks: int
    sources: list = field(default_factory=list)  # one FromOutput / FromSignal per input slot
    override: dict[int, float] = field(default_factory=dict)
    bias: dict[int, float] = field(default_factory=dict)
    current: list[float] = field(default_factory=list)
    previous: list[float] = field(default_factory=list)
    tick: int = 0
    last_inputs: list[float] = field(default_factory=list)
    step_size: float = 0.0  # [s] its communication step (ticks base steps), set by the Algorithm
    step_seconds: float = 0.0  # wall-clock time inside the adapter's step
    exchange_seconds: float = 0.0  # and inside its input writes and output reads
    wait_seconds: float = 0.0  # a concurrent node: the master's time starting and awaiting it
    _plan: Optional[list] = None

    @property
    def concurrent(self) -> bool:
        """Does its FMU step in a process of its own (begin_step / end_step)?"""
        return self.adapter.concurrent

    def plan(self) -> "InputPlan":
        """The sources resolved once for the loop (``InputPlan``)."""
        if self._plan is None:
            self._plan = InputPlan(self.sources)
        return self._plan

    def start(self, outputs: list[float], inputs: list[float]) -> None:
        self.current = list(outputs)
        self.previous = list(outputs)
        self.tick = 0
        self.last_inputs = list(inputs)
        self._plan = None  # the sources are complete now

    def resume(self, state) -> None:
        """Take the state another loop left it in (``loop_plan.NodeState``: the loop in C)."""
        self.current, self.previous, self.last_inputs = state.outputs, state.held, state.inputs
        self.tick = state.tick
        self.step_seconds, self.exchange_seconds = state.step_seconds, state.exchange_seconds

    def outputs_as_of(self, k: int) -> list[float]:
        """The hold rule: this node's outputs at tick k. A node that has stepped past k (its step
        in progress began at or before k) still shows the outputs it had when that step began."""
        return self.current if self.tick <= k else self.previous


class _HeldSignal:
    """A signal that is constant over intervals (``interval(t)``: value, from, to), evaluated
    again only when t leaves the interval of its last value."""

    def __init__(self, signal):
        self._interval = signal.interval
        self._low = self._high = math.nan

    def __call__(self, t: float) -> float:
        if not self._low <= t < self._high:
            self._value, self._low, self._high = self._interval(t)
        return self._value

    def values_at(self, times: list[float]) -> list[float]:
        """The signal at each of ``times`` (a chunk of ticks, ascending: ``compiled_loop``)."""
        out = []
        for t in times:
            if not self._low <= t < self._high:
                self._value, self._low, self._high = self._interval(t)
            out.append(self._value)
        return out


class InputPlan:
    """A node's input slots by kind, for the loop: constant signals baked into a template
    list, signals of time (piecewise constant ones held over their intervals), and links
    (slot, producer node, output slot)."""

    def __init__(self, sources: list):
        self.template = [0.0] * len(sources)
        self.signals, self.links = [], []
        for slot, source in enumerate(sources):
            if isinstance(source, FromOutput):
                self.links.append((slot, source.node, source.slot))
            elif getattr(source.signal, "is_constant", False) is True:
                self.template[slot] = source.signal(0.0)
            else:
                held = _HeldSignal(source.signal) if hasattr(source.signal, "interval") else source.signal
                self.signals.append((slot, held))


class Algorithm:
    """Advances every node from tick k to k + 1 (of the base step)."""

    newest_outputs = False  # Gauss-Seidel reads outputs computed at this very tick

    def __init__(self, nodes: list[Node], base_ns: int, start_ns: int = 0):
        self.nodes = nodes
        self.base_ns = base_ns
        self.start_ns = start_ns
        self._period: Optional[int] = None  # _due's cache, made at the first step
        self._due_at: dict = {}
        for node in nodes:
            node.step_size = node.ticks * base_ns / 1e9  # [s] its communication step

    def time(self, k: int) -> float:
        """Tick k in seconds, computed from integer nanoseconds: the grid never drifts."""
        return (self.start_ns + k * self.base_ns) / 1e9

    def inputs(self, node: Node, k: int, t: float) -> list[float]:
        plan = node.plan()
        values = plan.template.copy()
        if self.newest_outputs:
            for slot, producer, output in plan.links:
                values[slot] = producer.current[output]
        else:
            for slot, producer, output in plan.links:
                values[slot] = producer.outputs_as_of(k)[output]
        for slot, signal in plan.signals:
            values[slot] = signal(t)
        if node.override:
            for slot, value in node.override.items():
                values[slot] = value
        if node.bias:
            for slot, value in node.bias.items():
                values[slot] += value
        return values

    def _advance(self, node: Node, values: list[float], k: int, t: float) -> None:
        clock = perf_counter
        adapter = node.adapter
        started = clock()
        adapter.write_inputs(values)
        stepping = clock()
        adapter.step(t, node.step_size)
        stepped = clock()
        outputs = adapter.read_outputs()
        done = clock()
        node.step_seconds += stepped - stepping
        node.exchange_seconds += (stepping - started) + (done - stepped)
        self._stepped(node, outputs, values, k)

    def _begin(self, node: Node, values: list[float], t: float) -> None:
        """Start a concurrent node's step (it returns at once)."""
        started = perf_counter()
        node.adapter.begin_step(values, t, node.ticks * self.base_ns / 1e9)
        node.wait_seconds += perf_counter() - started

    def _end(self, node: Node, values: list[float], k: int) -> None:
        """Await a concurrent node's step begun at tick k."""
        started = perf_counter()
        outputs = node.adapter.end_step()
        node.wait_seconds += perf_counter() - started
        self._stepped(node, outputs, values, k)

    def _stepped(self, node: Node, outputs: list[float], values: list[float], k: int) -> None:
        node.previous = node.current
        node.current = outputs
        node.last_inputs = values
        node.tick = k + node.ticks
        if not math.isfinite(sum(node.current)):  # one check for all: NaN and inf propagate
            if not all(math.isfinite(v) for v in node.current):  # (huge finite values can sum to inf)
                raise NonFiniteOutput(node.adapter, node.current, self.time(node.tick))

    def step(self, k: int, meanwhile: Optional[Callable[[int], None]] = None) -> None:
        """Advance the due nodes from tick k; call ``meanwhile`` (the master's work on the
        outputs as of tick k, such as recording a row) before any output changes.

        Concurrent nodes (FMUs in their own processes) are started first, with their
        inputs as of tick k, and collected last: they step while the master calls
        ``meanwhile`` and steps the others in order, each taking its inputs just before
        it steps, by the algorithm's rule (``newest_outputs``: under Jacobi those are the
        outputs as of tick k whether or not their producer has stepped since); a
        concurrent node's new outputs reach the others from the next tick on."""
        t = self.time(k)
        remote, local = self._due(k)
        if not remote:  # the common case: every node in this process
            if meanwhile is not None:  # no output has changed yet
                meanwhile(k)
            for node in local:
                self._advance(node, self.inputs(node, k, t), k, t)
            return
        concurrent = [(node, self.inputs(node, k, t)) for node in remote]
        for node, inputs in concurrent:
            self._begin(node, inputs, t)
        try:
            if meanwhile is not None:  # no output has changed yet
                meanwhile(k)
            for node in local:
                self._advance(node, self.inputs(node, k, t), k, t)
        except BaseException:  # the started steps end before the first error is reported
            for node, _ in concurrent:
                try:
                    node.adapter.end_step()
                except RunError:
                    pass
            raise
        for node, inputs in concurrent:
            self._end(node, inputs, k)

    def _due(self, k: int) -> tuple[list[Node], list[Node]]:
        """(concurrent, other) nodes due at tick k, in the stepping order; the same for every
        k of one residue modulo the steps' least common multiple, so kept per residue."""
        if self._period is None:
            self._period = math.lcm(*(node.ticks for node in self.nodes)) if self.nodes else 1
        residue = k % self._period
        due = self._due_at.get(residue)
        if due is None:
            nodes = [node for node in self.nodes if k % node.ticks == 0]
            due = ([n for n in nodes if n.concurrent], [n for n in nodes if not n.concurrent])
            if len(self._due_at) < 10_000:  # (a bound for uncommon step ratios)
                self._due_at[residue] = due
        return due



class GaussSeidel(Algorithm):
    newest_outputs = True


class Jacobi(Algorithm):
    newest_outputs = False  # every input as of tick k


ALGORITHMS = {"gauss-seidel": GaussSeidel, "jacobi": Jacobi}
