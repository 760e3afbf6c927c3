"""The input of tests/c_host/closed_loop.c, the small C master, written from a loaded scenario, and
its output read back (the file's format is told at the top of closed_loop.c).

``loop_spec``: the scenario as our master runs it: its FMUs (each from a folder named after its
instance, which holds the unpacked FMU), parameters, stepping order, the order of leaving
initialisation (cosim.master.execution's rule), connections, and each input signal as the
table of its values tick by tick (the signal evaluated at every tick's time as the master does,
kept where it changes: a step table's breakpoints as ticks). ``replay_spec``: one FMU alone,
every input it is given in the scenario replayed from our master's CSV of the run (a row at tick
k holds, for an input, the value it held over the step that ended at k: docs/master-algorithm.md).
"""
from __future__ import annotations

import csv
import struct
from pathlib import Path

from cosim.master.execution import initial_dependencies
from cosim.scenario.model import Scenario

TYPE_LETTER = {"Real": "R", "Integer": "I", "Boolean": "B"}


def bits(value: float) -> str:
    """A double as the 16 hex digits of its IEEE 754 bits (what closed_loop.c reads and writes)."""
    return struct.pack(">d", value).hex()


def _value(variable, value) -> str:
    return bits(float(value)) if variable.type == "Real" else str(int(value))


def _header(scenario: Scenario, names: list[str], ticks: int, resources: dict[str, str]) -> list[str]:
    if scenario.events:
        raise ValueError(f"{scenario.path}: closed_loop.c has no events")
    lines = [f"time {scenario.start_ns} {scenario.base_ns} {ticks}"]
    for name in names:
        fmu = scenario.fmus[name]
        if fmu.step_ns != scenario.base_ns:
            raise ValueError(f"{scenario.path}: fmus.{name}: closed_loop.c has one communication step for all")
        md = fmu.model_description
        lines.append(f"fmu {name} {name} {md.coSimulation.modelIdentifier} {md.guid} {resources[name]}")
    for name in names:
        fmu = scenario.fmus[name]
        for parameter, value in fmu.parameters.items():
            variable = fmu.variables[parameter]
            lines.append(f"set {name} {TYPE_LETTER[variable.type]} {variable.value_reference} {_value(variable, value)}")
    return lines


def _records(scenario: Scenario, names: list[str]) -> list[str]:
    """Every output of the FMUs named: the columns of closed_loop.c's output, in ``columns``' order."""
    return [f"record {name} {TYPE_LETTER[v.type]} {v.value_reference}" for name, v in _outputs(scenario, names)]


def _outputs(scenario: Scenario, names: list[str]):
    return [(name, v) for name in names for v in scenario.fmus[name].variables.values() if v.causality == "output"]


def _table(name: str, variable, init: float, per_tick) -> str:
    """A table line: INIT, then the value at each tick, kept where it changes (by its bits)."""
    entries, last = [], None
    for k, value in enumerate(per_tick):
        if bits(value) != last:
            last = bits(value)
            entries.append(f"{k} {last}")
    return f"table {name} {variable.value_reference} {bits(init)} {len(entries)} " + " ".join(entries)


def initialisation_order(scenario: Scenario) -> list[str]:
    """As cosim.master.execution.Execution._initialisation_order: each FMU after those whose outputs
    its initial outputs depend on, else in the stepping order (a loop: the stepping order)."""
    needs = {name: {c.source[0] for c in scenario.connections if c.target[0] == name and c.source[0] != name
                    and c.target[1] in initial_dependencies(scenario.fmus[name].model_description)}
             for name in scenario.order}
    order = []
    while len(order) < len(scenario.order):
        ready = [n for n in scenario.order if n not in order and needs[n] <= set(order)]
        if not ready:
            return list(scenario.order)
        order.append(ready[0])
    return order


def tick_time(scenario: Scenario, k: int) -> float:
    return (scenario.start_ns + k * scenario.base_ns) / 1e9  # as cosim.master.algorithm.Algorithm.time


def loop_spec(scenario: Scenario, ticks: int, resources: dict[str, str]) -> str:
    """The whole scenario, closed loop, for ``ticks`` ticks."""
    names = list(scenario.fmus)
    lines = _header(scenario, names, ticks, resources)
    lines.append(f"order {len(scenario.order)} {' '.join(scenario.order)}")
    init = initialisation_order(scenario)
    lines.append(f"init {len(init)} {' '.join(init)}")
    for c in scenario.connections:
        source = scenario.fmus[c.source[0]].variables[c.source[1]]
        target = scenario.fmus[c.target[0]].variables[c.target[1]]
        lines.append(f"link {c.target[0]} {target.value_reference} {c.source[0]} {source.value_reference}")
    for s in scenario.inputs:
        variable = scenario.fmus[s.target[0]].variables[s.target[1]]
        values = (s.signal(tick_time(scenario, k)) for k in range(ticks))
        lines.append(_table(s.target[0], variable, s.signal(scenario.start_time), values))
    return "\n".join(lines + _records(scenario, names)) + "\n"


def replay_spec(scenario: Scenario, name: str, rows: dict[str, list[float]], ticks: int,
                resources: dict[str, str]) -> str:
    """FMU ``name`` alone, each input it is given in the scenario (connected or a signal) from our
    master's CSV ``rows`` (column -> values): row 0 in initialisation, row k + 1 over tick k."""
    lines = _header(scenario, [name], ticks, resources)
    lines += [f"order 1 {name}", f"init 1 {name}"]
    targets = [c.target for c in scenario.connections] + [s.target for s in scenario.inputs]
    for instance, input_name in targets:
        if instance == name:
            column = rows[f"{name}.{input_name}"]
            lines.append(_table(name, scenario.fmus[name].variables[input_name], column[0], column[1:ticks + 1]))
    return "\n".join(lines + _records(scenario, [name])) + "\n"


def read_csv(path: Path) -> dict[str, list[float]]:
    """Our master's CSV as column -> values."""
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        values = [[float(x) for x in row] for row in reader]
    return {column: [row[j] for row in values] for j, column in enumerate(header)}


def as_written(scenario: Scenario, names: list[str], rows: dict[str, list[float]], ticks: int) -> list[str]:
    """Our master's CSV ``rows`` of the outputs of the FMUs named, as closed_loop.c writes them: a
    line a tick, the tick, then each value (a Real as its bits; an Integer or a Boolean, which the
    CSV holds as a double, as an integer)."""
    outputs = [(v.type, rows[f"{name}.{v.name}"]) for name, v in _outputs(scenario, names)]
    return [" ".join([str(k)] + [bits(col[k]) if kind == "Real" else str(int(col[k])) for kind, col in outputs])
            for k in range(ticks + 1)]
