"""What the step loop in C (``compiled_loop``) is given of a run, and what it gives back.

It is given one ``LoopPlan``: the nodes in stepping order, each as plain values (its adapter,
``slave.Adapter``; its step; its state; its inputs' links to other nodes' outputs and its
signals of time), the recorded columns by node position, the algorithm's rule and its time grid.
It gives back a ``NodeState`` a node after each chunk of ticks, which the nodes resume from
(``algorithm.Node.resume``) as the Python loop would have left them. The compiled loop reads no
node and writes none; ``plan_of`` is the one place that reads the nodes for it.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from cosim.master.algorithm import Algorithm, Node
from cosim.master.slave import Adapter


@dataclass(frozen=True)
class NodeSetup:
    """One node as the loop in C takes it over."""

    adapter: Adapter
    step_size: float  # [s]
    ticks: int  # base steps a step
    tick: int  # from which its outputs are valid
    inputs: list[float]  # its last inputs (the constant slots keep their values: no override, no bias)
    outputs: list[float]  # at the end of its last step
    held: list[float]  # at the start of its last step
    links: list[tuple[int, int, int]]  # (input slot, producer's position in the plan, output slot)
    signals: list[tuple[int, Callable]]  # (input slot, signal of time: ``algorithm.InputPlan``)
    manipulated: bool  # an input of it is overridden or biased (a scenario event)


@dataclass(frozen=True)
class NodeState:
    """One node as the loop in C leaves it (``Node.resume``)."""

    outputs: list[float]
    held: list[float]
    inputs: list[float]
    tick: int
    step_seconds: float
    exchange_seconds: float


@dataclass(frozen=True)
class LoopPlan:
    """One run's wiring as a step loop other than the Python one takes it."""

    nodes: list[NodeSetup]  # in stepping order
    columns: list[tuple[int, str, object]]  # per recorded column: (node position, kind, slot or value)
    jacobi: bool  # every input as of tick k (else Gauss-Seidel's newest outputs)
    start_ns: int
    base_ns: int
    time: Callable[[int], float]  # tick k in seconds (``Algorithm.time``)
    has_events: bool  # the scenario has events (applied by the Python loop between ticks)


def plan_of(algorithm: Algorithm, columns: list[tuple[str, Node, object]], has_events: bool) -> LoopPlan:
    """The plan of the algorithm's nodes as they stand; ``columns``: per recorded column (kind:
    "output", "input" or "constant", its node, its slot or value)."""
    position = {id(node): i for i, node in enumerate(algorithm.nodes)}
    nodes = []
    for node in algorithm.nodes:
        inputs = node.plan()
        nodes.append(NodeSetup(
            node.adapter, node.step_size, node.ticks, node.tick, list(node.last_inputs), list(node.current),
            list(node.previous), [(slot, position[id(producer)], out) for slot, producer, out in inputs.links],
            list(inputs.signals), bool(node.override or node.bias)))
    return LoopPlan(nodes, [(position[id(node)], kind, value) for kind, node, value in columns],
                    not algorithm.newest_outputs, algorithm.start_ns, algorithm.base_ns, algorithm.time, has_events)
