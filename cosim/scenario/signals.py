"""Time-varying values a scenario feeds to FMU inputs and tunable parameters.

Kinds: Constant, Steps (``schedules.PiecewiseConstant``), Ramp, Table (also read
from a CSV file). Every signal is a function of time. The master evaluates it at the start of
each step of the receiving FMU and holds the value over that step, as it does
for connections. Steps are left-closed: a step at t applies from t on.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from cosim.scenario.schedules import TIME_TOLERANCE, PiecewiseConstant as Steps  # noqa: F401 (a signal kind)


class SignalError(ValueError):
    """A signal definition is inconsistent; the message says what is wrong."""


def _check_increasing(times: Sequence[float], what: str, strictly: bool = True) -> None:
    for k, (a, b) in enumerate(zip(times, times[1:]), start=1):
        if not (b > a if strictly else b >= a):
            raise SignalError(f"{what}: time must be {'strictly ' if strictly else ''}increasing, "
                              f"but entry {k} ({b!r}) follows {a!r}")
    if not all(math.isfinite(t) for t in times):
        raise SignalError(f"{what}: times must be finite")


@dataclass(frozen=True)
class Constant:
    value: float
    is_constant = True  # (the master sets it once: cosim.master.algorithm.InputPlan)

    def __post_init__(self):
        object.__setattr__(self, "value", float(self.value))  # a float, as the CSV needs

    def __call__(self, t: float) -> float:
        return self.value


@dataclass(frozen=True)
class Ramp:
    """from_value until start, linear to to_value over duration, then to_value."""

    start: float
    duration: float
    from_value: float
    to_value: float

    def __post_init__(self):
        for name in ("start", "duration", "from_value", "to_value"):  # floats, as the CSV needs
            object.__setattr__(self, name, float(getattr(self, name)))
        if not self.duration > 0:
            raise SignalError(f"ramp: duration must be > 0 s, got {self.duration!r}")

    def __call__(self, t: float) -> float:
        if t <= self.start:
            return self.from_value
        if t >= self.start + self.duration:
            return self.to_value
        return self.from_value + (self.to_value - self.from_value) * (t - self.start) / self.duration


@dataclass(frozen=True)
class Table:
    """Tabulated values, interpolated linearly or held; constant outside the table."""

    times: tuple[float, ...]
    values: tuple[float, ...]
    interpolation: str = "linear"

    def __post_init__(self):
        object.__setattr__(self, "times", tuple(map(float, self.times)))
        object.__setattr__(self, "values", tuple(map(float, self.values)))  # floats, as the CSV needs
        if len(self.times) != len(self.values) or not self.times:
            raise SignalError(f"table: needs as many times as values (at least one), got "
                              f"{len(self.times)} and {len(self.values)}")
        _check_increasing(self.times, "table")
        if self.interpolation not in ("linear", "hold"):
            raise SignalError(f"table: interpolation must be 'linear' or 'hold', got {self.interpolation!r}")

    def __call__(self, t: float) -> float:
        times, values = self.times, self.values
        k = bisect.bisect_right(times, t + TIME_TOLERANCE) - 1
        if k < 0:
            return values[0]
        if k >= len(times) - 1 or self.interpolation == "hold":
            return values[k]
        t0, t1 = times[k], times[k + 1]
        return values[k] + (values[k + 1] - values[k]) * (t - t0) / (t1 - t0)


def table_from_csv(path: Path, column: str, time_column: str = "time",
                   interpolation: str = "linear") -> Table:
    """A Table read from two columns of a CSV file (header row, comma separated)."""
    from cosim.analysis.csvio import TableError, read_table

    try:
        frame = read_table(path)
    except TableError as exc:
        raise SignalError(f"csv: {exc}") from None
    for name in (time_column, column):
        if name not in frame.columns:
            raise SignalError(f"csv: {path} has no column {name!r} (columns: {', '.join(map(str, frame.columns))})")
    try:
        times = tuple(float(v) for v in frame[time_column])
        values = tuple(float(v) for v in frame[column])
    except (TypeError, ValueError):
        raise SignalError(f"csv: columns {time_column!r} and {column!r} of {path} must be numbers") from None
    return Table(times, values, interpolation)
