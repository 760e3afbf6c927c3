"""One co-simulation run of a resolved scenario: set up, initialise, step, record.

The loop itself is short (``Execution.run``): apply the scenario events due at
this tick, record a row when the output grid says so, let the algorithm step.
Recording and progress are observers; events are a manipulator. Closing the FMUs,
on every path out, errors and interrupts included, is ``master.run``'s
(``master.simulator.close_all``).
"""
from __future__ import annotations

import time as wallclock
from dataclasses import dataclass
from operator import itemgetter
from typing import Callable, Optional, Protocol

from cosim.master.algorithm import ALGORITHMS, FromOutput, FromSignal, Node, NonFiniteOutput
from cosim.errors import RunError
from cosim.scenario.model import Scenario
from cosim.scenario.signals import Constant
from cosim.master.simulator import Simulator


class Observer(Protocol):
    def on_row(self, time: float, values: list[float]) -> None: ...

    def on_rows(self, block, n_rows: int) -> None: ...  # rows as the bytes of their doubles (compiled loop)

    def on_progress(self, time: float) -> None: ...


@dataclass
class RunStatus:
    completed: bool
    status: str  # completed, failed, interrupted, timeout
    message: str
    time_reached: float
    rows: int
    wall_time: float  # [s] of the loop (initialisation excluded)
    fmu_seconds: dict  # {instance: {"doStep": s, "exchange": s}}: wall time inside its calls
    cpu_time: float = 0.0  # [s] of CPU in the loop: this process and the FMUs' own (the CSV writer's apart)
    loop: str = "python"  # the step loop that ran: "python", or "compiled" (cosim.master.compiled_loop)
    loop_note: str = ""  # why the Python loop ran where the compiled one is built (compiled_loop.unfit_reason)


def time_shares(wall_time: float, fmu_seconds: dict) -> tuple[dict, float, float]:
    """Of a run's wall time: ({instance: share in its doStep}, share in get/set calls,
    share left to the master itself).

    An FMU in a process of its own (a "wait" entry: the master's time starting and
    awaiting its steps) spends its doStep and get/set time beside the master's, so
    the master's share is what its own process did not spend in FMU calls or waits.
    """
    do_step = {name: t["doStep"] / wall_time for name, t in fmu_seconds.items()}
    exchange = sum(t["exchange"] for t in fmu_seconds.values()) / wall_time
    in_master = sum(t.get("wait", t["doStep"] + t["exchange"]) for t in fmu_seconds.values())
    return do_step, exchange, 1 - in_master / wall_time


#: Ticks between two looks at the stop signal and the wall-clock deadline
CHECK_EVERY = 16


class StopRequested(Exception):
    """The run was asked to stop (SIGINT or SIGTERM, see ``interrupts``); raised between steps."""


class WallClockTimeout(RunError):
    """The run took longer than the wall-clock time it was given."""


def initial_dependencies(model_description) -> set[str]:
    """The inputs an FMU's outputs at the end of initialisation are computed from."""
    return {d.name for u in model_description.initialUnknowns for d in (u.dependencies or ())
            if d.causality == "input"}


class Execution:
    def __init__(self, scenario: Scenario, simulators: dict[str, Simulator]):
        self.scenario = scenario
        self.simulators = simulators
        self._build_nodes()
        self._events = sorted(scenario.events, key=lambda e: e.time)
        self._next_event = 0
        self.loop_note = ""
        # the FMUs that may ask to end the simulation (FMI 3.0 terminateSimulation, FMI 2.0 fmi2Terminated)
        self._may_end = [sim for sim in simulators.values() if getattr(sim, "may_terminate", False)]

    # ---- wiring -----------------------------------------------------------------
    def _build_nodes(self) -> None:
        sc = self.scenario
        driven: dict[str, dict[str, object]] = {name: {} for name in sc.fmus}
        for c in sc.connections:
            driven[c.target[0]][c.target[1]] = c.source
        for s in sc.inputs:
            driven[s.target[0]][s.target[1]] = s.signal
        for e in sc.events:  # an event target without a source holds its start value
            var = sc.fmus[e.target[0]].variables[e.target[1]]
            start = var.start if var.start is not None else 0.0
            driven[e.target[0]].setdefault(e.target[1], Constant(float(start)))
        needed: dict[str, list[str]] = {name: [] for name in sc.fmus}
        for c in sc.connections:
            if c.source[1] not in needed[c.source[0]]:
                needed[c.source[0]].append(c.source[1])
        for inst, var in sc.output.columns:
            if sc.fmus[inst].variables[var].causality == "output" and var not in needed[inst]:
                needed[inst].append(var)
        self.adapters = {name: self.simulators[name].adapter(list(driven[name]), needed[name])
                         for name in sc.fmus}
        self.nodes = {name: Node(self.adapters[name], sc.fmus[name].step_ns // sc.base_ns)
                      for name in sc.fmus}
        for name, node in self.nodes.items():
            for var, source in driven[name].items():
                if isinstance(source, tuple):
                    producer = self.nodes[source[0]]
                    node.sources.append(FromOutput(producer, self.adapters[source[0]].output_names.index(source[1])))
                else:
                    node.sources.append(FromSignal(source))
        order = [self.nodes[n] for n in sc.order]
        self.algorithm = ALGORITHMS[sc.algorithm](order, sc.base_ns, sc.start_ns)


    # ---- initialisation ---------------------------------------------------------
    def initialise(self) -> None:
        """Parameters and start values in initialisation mode, connected inputs propagated in
        dependency order, then exit; the first step takes the outputs computed at exit."""
        sc = self.scenario
        for name in sc.order:
            sim = self.simulators[name]
            sim.setup(sc.start_time)
            sim.set_values(sc.fmus[name].parameters)
        self._apply_events(0)
        for name in self._initialisation_order():  # each FMU's inputs from the started ones it needs
            node, adapter = self.nodes[name], self.adapters[name]
            values = self._initial_inputs(node)
            if adapter.input_names:
                adapter.sim.set_values(dict(zip(adapter.input_names, values)))
            self.simulators[name].exit_initialization()
        for name in sc.order:
            node = self.nodes[name]
            node.start(self.adapters[name].read_outputs(), self._initial_inputs(node))
        self._constants = self._read_constants()

    def _initialisation_order(self) -> list[str]:
        """The FMUs in an order in which every FMU leaves initialisation after the FMUs whose
        outputs its initial outputs depend on (its InitialUnknowns' input dependencies): the
        motor's start flux in field weakening needs the rig's start speed. The scenario's order
        where it has no say, and where the dependencies form a loop."""
        sc = self.scenario
        name_of = {id(node): name for name, node in self.nodes.items()}
        needs = {}
        for name in sc.order:
            wanted = initial_dependencies(sc.fmus[name].model_description)
            node, names = self.nodes[name], self.adapters[name].input_names
            needs[name] = {name_of[id(source.node)] for slot, source in enumerate(node.sources)
                           if isinstance(source, FromOutput) and names[slot] in wanted} - {name}
        order, done = [], set()
        while len(order) < len(sc.order):
            ready = [n for n in sc.order if n not in done and needs[n] <= done]
            if not ready:
                return list(sc.order)
            order.append(ready[0])
            done.add(ready[0])
        return order

    def _initial_inputs(self, node: Node) -> list[float]:
        values = []
        for slot, source in enumerate(node.sources):
            if isinstance(source, FromOutput):
                p = source.node.sim
                value = p.sim.get_values([p.output_names[source.slot]])[0]
            else:
                value = source.signal(self.scenario.start_time)
            value = node.override.get(slot, value) + node.bias.get(slot, 0.0)
            values.append(value)
        return values

    def _read_constants(self) -> dict[tuple[str, str], float]:
        """Recorded variables that are neither driven inputs nor read outputs (parameters)."""
        constants = {}
        for inst, var in self.scenario.output.columns:
            a = self.adapters[inst]
            if var not in a.output_names and var not in a.input_names:
                constants[(inst, var)] = float(self.simulators[inst].get_values([var])[0])
        return constants

    # ---- manipulator: scenario events --------------------------------------------
    def _events_due(self, k: int) -> bool:
        """Is a scenario event due at tick k (one comparison when none is)?"""
        return self._next_event < len(self._events) and \
            self._events[self._next_event].time <= self.algorithm.time(k) + 1e-9

    def _apply_events(self, k: int) -> None:
        while self._events_due(k):
            e = self._events[self._next_event]
            node = self.nodes[e.target[0]]
            slot = self.adapters[e.target[0]].input_names.index(e.target[1])
            if e.action == "override":
                node.override[slot] = e.value
            elif e.action == "bias":
                node.bias[slot] = e.value
            else:
                node.override.pop(slot, None)
                node.bias.pop(slot, None)
            self._next_event += 1

    # ---- recording --------------------------------------------------------------
    def _row_reader(self) -> Callable[[int], tuple]:
        """A function of tick k giving the recorded columns: per node one itemgetter on its
        outputs (as of k) and one on its last inputs, then one to put the columns in order."""
        columns = self.scenario.output.columns
        pieces, gathered = [], []  # gathered: the columns in the order the pieces give them
        for inst, node in self.nodes.items():
            a = self.adapters[inst]
            for from_inputs, names in ((False, a.output_names), (True, a.input_names)):
                picked = [(i, v) for i, v in columns if i == inst and v in names]
                if picked:
                    get = itemgetter(*[names.index(v) for _, v in picked])
                    pieces.append((from_inputs, node, get, len(picked) == 1))
                    gathered += picked
        constant = [c for c in columns if c not in gathered]
        constant_values = [self._constants[c] for c in constant]
        gathered += constant
        order = itemgetter(*[gathered.index(c) for c in columns])

        def row(k: int) -> tuple:
            values = []
            for from_inputs, node, get, single in pieces:
                source = node.last_inputs if from_inputs else node.outputs_as_of(k)
                if single:
                    values.append(get(source))
                else:
                    values.extend(get(source))
            values.extend(constant_values)
            return order(values) if len(columns) > 1 else tuple(values)
        return row

    # ---- the loop ---------------------------------------------------------------
    def run(self, observers: list[Observer], timeout: Optional[float] = None,
            progress_every: int = 1000, stop=None) -> RunStatus:
        """Step to the stop time, emitting rows on the output grid; end early on an FMU error,
        a non-finite output, the wall-clock ``timeout`` or a signal recorded in ``stop.received``
        (an ``interrupts.StopSignals``). Every row up to the end is emitted either way."""
        sc = self.scenario
        n_ticks = (sc.stop_ns - sc.start_ns) // sc.base_ns
        out_every = sc.output.interval_ns // sc.base_ns
        row = self._row_reader()
        remote_cpu = self._remote_cpu_seconds()
        started, cpu_started = wallclock.perf_counter(), wallclock.process_time()
        rows, k = 0, 0
        status, message = "completed", ""
        deadline = None if timeout is None else started + timeout

        recorders = [o for o in observers if getattr(o, "wants_rows", True)]

        def record(k: int) -> None:  # the row of tick k, from the outputs as of k
            nonlocal rows
            self._emit(recorders, k, row(k))
            rows += 1
        step, time_of = self.algorithm.step, self.algorithm.time
        may_end = self._may_end
        # the stop signal and the deadline are looked at every CHECK_EVERY ticks (a few ms)
        watch = stop is not None or deadline is not None

        def emit_block(block, n_rows: int) -> None:  # rows from the compiled loop, in one block
            nonlocal rows
            for o in recorders:
                o.on_rows(block, n_rows)
            rows += n_rows

        def end_if_requested(k: int) -> None:
            if watch:
                end = self._end_requested(stop, deadline, timeout, k)
                if end is not None:  # the row of this tick still goes out
                    if k % out_every == 0:
                        record(k)
                    raise end
        reported = -1  # the last multiple of progress_every reported (the compiled loop)

        def between_chunks(k: int) -> None:  # before the compiled loop's chunk from tick k
            nonlocal reported
            end_if_requested(k)
            if k // progress_every > reported:  # (as the Python loop: every progress_every ticks)
                reported = k // progress_every
                for o in observers:
                    o.on_progress(time_of(k))
        compiled = self._compiled_loop()
        try:
            if compiled is not None:
                try:
                    compiled.run(n_ticks, out_every, emit_block, between_chunks)
                finally:
                    k = compiled.tick
            # the Python loop: every tick, or none left after the compiled loop (then only the last row)
            for k in range(0 if compiled is None else n_ticks, n_ticks):
                if self._events_due(k):
                    self._apply_events(k)
                if k % CHECK_EVERY == 0:
                    end_if_requested(k)
                # the row is recorded while FMUs in their own processes step (cosim.master.remote)
                step(k, record if k % out_every == 0 else None)
                if may_end and any(sim.terminated for sim in may_end):  # the run ends after this step
                    k += 1
                    record(k)
                    message = self._termination(k)
                    break
                if k % progress_every == 0:
                    for o in observers:
                        o.on_progress(time_of(k))
            else:
                k = n_ticks
                record(k)
        except WallClockTimeout as exc:
            status, message = "timeout", str(exc)
        except (RunError, NonFiniteOutput) as exc:
            status, message = "failed", str(exc)
        except (KeyboardInterrupt, StopRequested) as exc:
            reason = str(exc) if isinstance(exc, StopRequested) else "KeyboardInterrupt"
            status, message = "interrupted", f"interrupted ({reason}) at t={self.algorithm.time(k):.9g} s"
        for o in observers:
            o.on_progress(self.algorithm.time(k))
        remote_cpu_end = self._remote_cpu_seconds()  # a process that is gone counts nothing
        remote_cpu_time = sum(remote_cpu_end.get(name, seconds) - seconds for name, seconds in remote_cpu.items())
        return RunStatus(completed=status == "completed", status=status, message=message,
                         time_reached=self.algorithm.time(k), rows=rows,
                         wall_time=wallclock.perf_counter() - started, fmu_seconds=self.fmu_seconds(),
                         cpu_time=wallclock.process_time() - cpu_started + remote_cpu_time,
                         loop="python" if compiled is None else "compiled", loop_note=self.loop_note)

    def _termination(self, k: int) -> str:
        """The run's message when an FMU asked to end the simulation in the step to tick k."""
        names = ", ".join(sim.name for sim in self._may_end if sim.terminated)
        return f"{names} asked to end the simulation at t={self.algorithm.time(k):.9g} s (FMI terminateSimulation)"

    def _compiled_loop(self):
        """The C loop for this run (``compiled_loop``) if it fits and is built, else None."""
        from cosim.master import compiled_loop
        from cosim.master.native_library import library

        lib = library()
        if lib is None:
            return None
        self.loop_note = compiled_loop.unfit_reason(self)
        return None if self.loop_note else compiled_loop.CompiledLoop(self, lib)

    def column_sources(self) -> list[tuple[str, str, object]]:
        """Where each recorded column comes from: ("output" or "input", instance, slot) or
        ("constant", instance, value)."""
        sources = []
        for inst, var in self.scenario.output.columns:
            a = self.adapters[inst]
            if var in a.output_names:
                sources.append(("output", inst, a.output_names.index(var)))
            elif var in a.input_names:
                sources.append(("input", inst, a.input_names.index(var)))
            else:
                sources.append(("constant", inst, self._constants[(inst, var)]))
        return sources

    def _end_requested(self, stop, deadline: Optional[float], timeout: Optional[float], k: int):
        """The exception that ends the run before tick k's step (a signal, the timeout), or None."""
        if stop is not None and stop.received:
            return StopRequested(stop.received)
        if deadline is not None and wallclock.perf_counter() > deadline:
            return WallClockTimeout(f"wall-clock timeout of {timeout:g} s exceeded at "
                                    f"t={self.algorithm.time(k):.9g} s")
        return None

    def _remote_cpu_seconds(self) -> dict[str, float]:
        """{name: CPU seconds so far} of the FMUs in their own processes (cosim.master.remote) that answer."""
        seconds = {}
        for name, sim in self.simulators.items():
            if hasattr(sim, "cpu_seconds"):
                try:
                    seconds[name] = sim.cpu_seconds()
                except RunError:
                    pass
        return seconds

    def fmu_seconds(self) -> dict:
        """Wall seconds spent in each FMU's doStep and in its get/set calls so far; for an FMU
        in its own process, measured there, with the master's time waiting for it."""
        seconds = {}
        for name, node in self.nodes.items():
            if node.concurrent:
                do_step, exchange = node.sim.worker_seconds
                seconds[name] = {"doStep": do_step, "exchange": exchange, "wait": node.wait_seconds}
            else:
                seconds[name] = {"doStep": node.step_seconds, "exchange": node.exchange_seconds}
        return seconds

    def _emit(self, observers, k: int, values: list[float]) -> None:
        t = self.algorithm.time(k)
        for o in observers:
            o.on_row(t, values)
