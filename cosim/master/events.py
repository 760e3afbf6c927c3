"""The scenario's events (docs/scenario-format.md, "events"): at its time an event overrides an
input with a value, adds a bias to it, or resets it to its source.

A manipulator of the run, as libcosim's scenario manager is one: it acts between steps on the
nodes' overrides and biases (``algorithm.Node``), which the algorithm applies as it takes each
node's inputs (``Algorithm.inputs``); the loop asks it at each tick whether one is due.
"""
from __future__ import annotations

from typing import Callable

from cosim.master.algorithm import Node
from cosim.scenario.model import Event

#: [s] an event is due at the first tick whose time is at most this much before it
DUE_TOLERANCE = 1e-9


class ScenarioEvents:
    """The scenario's events in time order, each on its node's input slot."""

    def __init__(self, events: list[Event], nodes: dict[str, Node], time_of: Callable[[int], float]):
        self._events = sorted(events, key=lambda e: e.time)
        self._nodes = nodes
        self._time_of = time_of
        self._next = 0

    def __bool__(self) -> bool:
        """Has the scenario any event at all?"""
        return bool(self._events)

    def due(self, k: int) -> bool:
        """Is an event due at tick k (one comparison when none is)?"""
        return self._next < len(self._events) and \
            self._events[self._next].time <= self._time_of(k) + DUE_TOLERANCE

    def apply(self, k: int) -> None:
        """Apply every event due at tick k."""
        while self.due(k):
            e = self._events[self._next]
            node = self._nodes[e.target[0]]
            slot = node.adapter.input_names.index(e.target[1])
            if e.action == "override":
                node.override[slot] = e.value
            elif e.action == "bias":
                node.bias[slot] = e.value
            else:
                node.override.pop(slot, None)
                node.bias.pop(slot, None)
            self._next += 1
