"""The loop of one run (``Execution.run``): tick by tick in Python, or the ticks handed to the
loop in C (``compiled_loop``) where it fits, with the same work around the steps either way.

One tick (docs/master-algorithm.md, "One tick"): the scenario events due are applied (the
manipulator, ``events.ScenarioEvents``); every ``CHECK_EVERY`` ticks the stop signal and the
wall-clock deadline are looked at (``Watch``); the algorithm steps the due nodes, the row of the
output grid going to the observers meanwhile (``Rows``); a step in which an FMU asked to end the
simulation is the last; progress goes to the observers every ``progress_every`` ticks. Every row
up to the end is recorded however the run ends; ``StepLoop.run`` says how it ended.
"""
from __future__ import annotations

import time as wallclock
from typing import Callable, Optional, Protocol

from cosim.errors import RunError
from cosim.master.algorithm import Algorithm, NonFiniteOutput
from cosim.master.events import ScenarioEvents
from cosim.master.loop_plan import NodeState
from cosim.master.slave import Slave

#: Ticks between two looks at the stop signal and the wall-clock deadline
CHECK_EVERY = 16


class StopRequested(Exception):
    """The run was asked to stop (SIGINT or SIGTERM, see ``interrupts``); raised between steps."""


class WallClockTimeout(RunError):
    """The run took longer than the wall-clock time it was given."""


class Observer(Protocol):
    wants_rows: bool  # False: it is told the progress only (``progress.Progress``)

    def on_row(self, time: float, values: list[float]) -> None: ...

    def on_rows(self, block, n_rows: int) -> None: ...  # rows as the bytes of their doubles (compiled loop)

    def on_progress(self, time: float) -> None: ...


class Rows:
    """The rows of a run to the observers that want them, counted."""

    def __init__(self, observers: list[Observer], row_of: Callable[[int], tuple], time_of: Callable[[int], float]):
        self.recorders = [o for o in observers if o.wants_rows]
        self._row_of, self._time_of = row_of, time_of
        self.count = 0

    def record(self, k: int) -> None:
        """The row of tick k, from the outputs as of k."""
        values = self._row_of(k)
        t = self._time_of(k)
        for o in self.recorders:
            o.on_row(t, values)
        self.count += 1

    def on_rows(self, block, n_rows: int) -> None:
        """Rows from the compiled loop, in one block."""
        for o in self.recorders:
            o.on_rows(block, n_rows)
        self.count += n_rows


class Watch:
    """The stop signal (``stop.received``: an ``interrupts.StopSignals``) and the wall-clock deadline."""

    def __init__(self, stop, timeout: Optional[float], started: float, time_of: Callable[[int], float]):
        self.stop, self.timeout, self._time_of = stop, timeout, time_of
        self.deadline = None if timeout is None else started + timeout
        self.active = stop is not None or self.deadline is not None

    def end(self, k: int) -> Optional[Exception]:
        """The exception that ends the run before tick k's step (a signal, the timeout), or None."""
        if self.stop is not None and self.stop.received:
            return StopRequested(self.stop.received)
        if self.deadline is not None and wallclock.perf_counter() > self.deadline:
            return WallClockTimeout(f"wall-clock timeout of {self.timeout:g} s exceeded at "
                                    f"t={self._time_of(k):.9g} s")
        return None


class StepLoop:
    """Steps a run from tick 0 to ``n_ticks``; ``k`` is the tick reached, however it ends."""

    def __init__(self, algorithm: Algorithm, events: ScenarioEvents, rows: Rows, watch: Watch,
                 observers: list[Observer], may_end: list[Slave], n_ticks: int, out_every: int,
                 progress_every: int):
        self.algorithm, self.events, self.rows, self.watch = algorithm, events, rows, watch
        self.observers, self.may_end = observers, may_end
        self.n_ticks, self.out_every, self.progress_every = n_ticks, out_every, progress_every
        self.k = 0
        self._reported = -1  # the last multiple of progress_every reported (the compiled loop)

    def run(self, compiled=None) -> tuple[str, str]:
        """(status, message): completed, failed (an FMU error, a non-finite output), timeout or
        interrupted. ``compiled``: a ``compiled_loop.CompiledLoop`` to take the ticks, or None."""
        status, message = "completed", ""
        try:
            if compiled is not None:
                try:
                    compiled.run(self.n_ticks, self.out_every, self)
                finally:
                    self.k = compiled.tick
            message = self._python(self.n_ticks if compiled is not None else 0)
        except WallClockTimeout as exc:
            status, message = "timeout", str(exc)
        except (RunError, NonFiniteOutput) as exc:
            status, message = "failed", str(exc)
        except (KeyboardInterrupt, StopRequested) as exc:
            reason = str(exc) if isinstance(exc, StopRequested) else "KeyboardInterrupt"
            status, message = "interrupted", f"interrupted ({reason}) at t={self.algorithm.time(self.k):.9g} s"
        self._progress(self.k)
        return status, message

    def _python(self, first: int) -> str:
        """The ticks from ``first`` (none left after the compiled loop: then only the last row);
        the message of an FMU's request to end the simulation, or ""."""
        step, record, events, may_end = self.algorithm.step, self.rows.record, self.events, self.may_end
        n_ticks, out_every, progress_every = self.n_ticks, self.out_every, self.progress_every
        k = self.k
        try:
            for k in range(first, n_ticks):
                if events.due(k):
                    events.apply(k)
                if k % CHECK_EVERY == 0:
                    self._end_if_requested(k)
                # the row is recorded while FMUs in their own processes step (cosim.master.remote)
                step(k, record if k % out_every == 0 else None)
                if may_end and any(sim.terminated for sim in may_end):  # the run ends after this step
                    k += 1
                    record(k)
                    return self._termination(k)
                if k % progress_every == 0:
                    self._progress(k)
            k = n_ticks
            record(k)
            return ""
        finally:
            self.k = k

    def _end_if_requested(self, k: int) -> None:
        if self.watch.active:
            end = self.watch.end(k)
            if end is not None:  # the row of this tick still goes out
                if k % self.out_every == 0:
                    self.rows.record(k)
                raise end

    def _progress(self, k: int) -> None:
        t = self.algorithm.time(k)
        for o in self.observers:
            o.on_progress(t)

    def _termination(self, k: int) -> str:
        """The run's message when an FMU asked to end the simulation in the step to tick k."""
        names = ", ".join(sim.name for sim in self.may_end if sim.terminated)
        return f"{names} asked to end the simulation at t={self.algorithm.time(k):.9g} s (FMI terminateSimulation)"

    # ---- the compiled loop's side (``compiled_loop.Chunks``) ------------------------
    def before_chunk(self, k: int) -> None:
        """Before the compiled loop's chunk from tick k: the stop and deadline checks, progress
        every progress_every ticks (as the Python loop)."""
        self._end_if_requested(k)
        if k // self.progress_every > self._reported:
            self._reported = k // self.progress_every
            self._progress(k)

    def on_rows(self, block, n_rows: int) -> None:
        self.rows.on_rows(block, n_rows)

    def after_chunk(self, states: list[NodeState]) -> None:
        """The nodes take the state the compiled loop left them in."""
        for node, state in zip(self.algorithm.nodes, states):
            node.resume(state)
