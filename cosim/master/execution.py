"""One co-simulation run of a resolved scenario: wire, initialise, step, record.

``Execution`` wires the scenario's FMUs (``slave.Slave``, in this process or their own) into the
algorithm's nodes, initialises them, and runs them (``Execution.run``): the loop is
``step_loop.StepLoop``'s, in Python or handed to the loop in C (``compiled_loop``, given one
``loop_plan.LoopPlan``); recording and progress are observers, the scenario events a manipulator
(``events.ScenarioEvents``). Closing the FMUs, on every path out, errors and interrupts included,
is ``master.run``'s (``master.simulator.close_all``).
"""
from __future__ import annotations

import time as wallclock
from dataclasses import dataclass
from operator import itemgetter
from typing import Callable, Optional

from cosim.master.algorithm import ALGORITHMS, FromOutput, FromSignal, Node
from cosim.errors import RunError
from cosim.master.events import ScenarioEvents
from cosim.master.slave import Slave
from cosim.master.step_loop import Observer, Rows, StepLoop, Watch
from cosim.scenario.model import Scenario
from cosim.scenario.signals import Constant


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


def initial_dependencies(model_description) -> set[str]:
    """The inputs an FMU's outputs at the end of initialisation are computed from."""
    return {d.name for u in model_description.initialUnknowns for d in (u.dependencies or ())
            if d.causality == "input"}


class Execution:
    def __init__(self, scenario: Scenario, simulators: dict[str, Slave]):
        self.scenario = scenario
        self.simulators = simulators
        self._build_nodes()
        self.events = ScenarioEvents(scenario.events, self.nodes, self.algorithm.time)
        self.loop_note = ""
        # the FMUs that may ask to end the simulation (FMI 3.0 terminateSimulation, FMI 2.0 fmi2Terminated)
        self._may_end = [sim for sim in simulators.values() if sim.may_terminate]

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
        self.events.apply(0)
        for name in self._initialisation_order():  # each FMU's inputs from the started ones it needs
            node, adapter = self.nodes[name], self.adapters[name]
            values = self._initial_inputs(node)
            if adapter.input_names:
                self.simulators[name].set_values(dict(zip(adapter.input_names, values)))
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
                producer = source.node.adapter
                value = producer.simulator.get_values([producer.output_names[source.slot]])[0]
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
        sc, time_of = self.scenario, self.algorithm.time
        rows = Rows(observers, self._row_reader(), time_of)
        remote_cpu = self._remote_cpu_seconds()
        started, cpu_started = wallclock.perf_counter(), wallclock.process_time()
        loop = StepLoop(self.algorithm, self.events, rows, Watch(stop, timeout, started, time_of), observers,
                        self._may_end, n_ticks=(sc.stop_ns - sc.start_ns) // sc.base_ns,
                        out_every=sc.output.interval_ns // sc.base_ns, progress_every=progress_every)
        compiled = self._compiled_loop()
        status, message = loop.run(compiled)
        remote_cpu_end = self._remote_cpu_seconds()  # a process that is gone counts nothing
        remote_cpu_time = sum(remote_cpu_end.get(name, seconds) - seconds for name, seconds in remote_cpu.items())
        return RunStatus(completed=status == "completed", status=status, message=message,
                         time_reached=time_of(loop.k), rows=rows.count,
                         wall_time=wallclock.perf_counter() - started, fmu_seconds=self.fmu_seconds(),
                         cpu_time=wallclock.process_time() - cpu_started + remote_cpu_time,
                         loop="python" if compiled is None else "compiled", loop_note=self.loop_note)

    def _compiled_loop(self):
        """The C loop for this run (``compiled_loop``) if it fits and is built, else None."""
        from cosim.master import compiled_loop
        from cosim.master.native_library import library

        lib = library()
        if lib is None:
            return None
        plan = self.loop_plan()
        self.loop_note = compiled_loop.unfit_reason(plan)
        return None if self.loop_note else compiled_loop.CompiledLoop(plan, lib)

    def loop_plan(self):
        """The initialised run as a loop other than the Python one takes it (``loop_plan.LoopPlan``)."""
        from cosim.master.loop_plan import plan_of

        columns = [(kind, self.nodes[instance], value) for kind, instance, value in self.column_sources()]
        return plan_of(self.algorithm, columns, has_events=bool(self.events))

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

    def _remote_cpu_seconds(self) -> dict[str, float]:
        """{name: CPU seconds so far} of the FMUs in their own processes (cosim.master.remote) that answer."""
        seconds = {}
        for name, sim in self.simulators.items():
            try:
                cpu = sim.cpu_seconds()  # (None in this process: its own process_time counts it)
            except RunError:
                continue
            if cpu is not None:
                seconds[name] = cpu
        return seconds

    def fmu_seconds(self) -> dict:
        """Wall seconds spent in each FMU's doStep and in its get/set calls so far; for an FMU
        in its own process, measured there, with the master's time waiting for it."""
        seconds = {}
        for name, node in self.nodes.items():
            if node.adapter.worker_seconds is not None:  # measured in its own process
                do_step, exchange = node.adapter.worker_seconds
                seconds[name] = {"doStep": do_step, "exchange": exchange, "wait": node.wait_seconds}
            else:
                seconds[name] = {"doStep": node.step_seconds, "exchange": node.exchange_seconds}
        return seconds
