"""A resolved scenario: what the master runs (the instances, connections, input signals,
events and output), and the overrides a command line gives. Data only: reading and checking a
scenario file is ``cosim.scenario.document`` and ``cosim.scenario.resolve``.

Times are held as integer nanoseconds, as libcosim does, so that step ratios and the output grid
are exact.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional

from cosim.fmu.fmu_info import Variable
from cosim.errors import InputError

NS = 1_000_000_000  # nanoseconds per second


@dataclass(frozen=True)
class FmuInstance:
    name: str
    path: Path
    step_ns: int
    parameters: dict
    variables: dict[str, Variable]
    model_description: Any = field(repr=False)
    own_process: bool = False  # process: own (cosim.master.remote)


@dataclass(frozen=True)
class Connection:
    source: tuple[str, str]
    target: tuple[str, str]


@dataclass(frozen=True)
class InputSignal:
    target: tuple[str, str]
    signal: Callable[[float], float]
    where: str


@dataclass(frozen=True)
class Event:
    time: float
    target: tuple[str, str]
    action: str
    value: float


@dataclass(frozen=True)
class Output:
    csv: Path
    interval_ns: int
    columns: list[tuple[str, str]]
    figures: list[dict]


@dataclass(frozen=True)
class Scenario:
    path: Path
    name: str
    description: str
    start_ns: int
    stop_ns: int
    base_ns: int
    algorithm: str
    order: list[str]
    fmus: dict[str, FmuInstance]
    connections: list[Connection]
    inputs: list[InputSignal]
    events: list[Event]
    output: Output
    warnings: list[str]
    document: dict = field(repr=False)
    roles: dict[str, str] = field(default_factory=dict)  # {role: instance}, cosim.analysis.roles
    built: list[Path] = field(default_factory=list)  # project FMUs (re)built when it was loaded

    @property
    def start_time(self) -> float:
        return self.start_ns / NS

    @property
    def stop_time(self) -> float:
        return self.stop_ns / NS


#: The folder name that makes a project FMU's path choose its native (C) build
NATIVE_FOLDER = "native"


@dataclass
class Overrides:
    """What the command line changes: --set, --stop-time, --step, --out; and, for a sweep's
    ``fmus`` and ``--fmu``, FMU files that replace instances' own (not built)."""

    set: dict[str, str] = field(default_factory=dict)
    stop_time: Optional[float] = None
    steps: dict[str, float] = field(default_factory=dict)
    out: Optional[Path] = None
    fmus: dict[str, Path] = field(default_factory=dict)
    native_plant: bool = False  # --native-plant: the motor and the rig from fmus/native/ (docs/native.md)
    native: bool = False  # --native: every FMU with a native build (motor, rig, controller) from fmus/native/
    algorithm: Optional[str] = None  # --algorithm: the master algorithm instead of the scenario's

    @property
    def build_suffix(self) -> str:
        """What a result's name gains for the builds it ran on: -native, -native-plant or nothing."""
        return "-native" if self.native else "-native-plant" if self.native_plant else ""

    @classmethod
    def from_options(cls, set_values=(), stop_time=None, steps=(), out=None, native_plant=False,
                     algorithm=None, native=False) -> "Overrides":
        """From the command line's texts: ``--set NAME=VALUE`` and ``--step INSTANCE=SECONDS`` lists."""
        step_values = {}
        for name, value in parse_assignments(steps, "--step").items():
            try:
                step_values[name] = float(value)
            except ValueError:
                raise InputError(f"--step {name}={value}: expected a number of seconds") from None
        return cls(set=parse_assignments(set_values, "--set"), stop_time=stop_time, steps=step_values, out=out,
                   native_plant=native_plant, algorithm=algorithm, native=native)


def parse_assignments(values, option: str) -> dict[str, str]:
    """{NAME: VALUE} of ``option``'s NAME=VALUE texts; InputError naming the option otherwise."""
    result = {}
    for text in values:
        name, eq, value = text.partition("=")
        if not eq or not name or not value:
            raise InputError(f"{option} {text!r}: expected NAME=VALUE")
        result[name.strip()] = value.strip()
    return result


def to_ns(seconds: float) -> Optional[int]:
    """Seconds as integer nanoseconds, or None if not a whole number of nanoseconds."""
    if not math.isfinite(seconds):
        return None
    ns = round(seconds * NS)
    return ns if abs(ns - seconds * NS) <= 1e-6 * max(1.0, abs(seconds * NS)) else None


def derive_order(names: list[str], connections: list[Connection]) -> list[str]:
    """A Gauss-Seidel order: producers before consumers where the graph allows (Kahn);
    a cycle is broken at the instance declared first."""
    consumers = {n: set() for n in names}
    producers = {n: set() for n in names}
    for c in connections:
        if c.source[0] != c.target[0]:
            consumers[c.source[0]].add(c.target[0])
            producers[c.target[0]].add(c.source[0])
    order, remaining = [], list(names)
    while remaining:
        ready = [n for n in remaining if not (producers[n] & set(remaining))]
        chosen = ready[0] if ready else remaining[0]
        order.append(chosen)
        remaining.remove(chosen)
    return order
