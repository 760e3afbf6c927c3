"""Piecewise-constant schedules of time, and the paper's two (eq. 3-10 and 3-11).

A schedule holds ``values[k]`` on ``[times[k], times[k+1])``: left-closed, so a
system stepped from a breakpoint sees the new value over that whole step. The
paper writes eq. 3-11 with right-closed intervals (mu0 = 0.55 for t <= 1.2 s);
the two differ only at the breakpoint instants themselves, which have no
effect on a continuous-time plant.

Sample times computed as ``k * T_s`` carry rounding error, so a time within
``TIME_TOLERANCE`` of a breakpoint counts as that breakpoint.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import Any


#: Times closer than this to a breakpoint count as the breakpoint [s] (1 ns, as libcosim's clock).
TIME_TOLERANCE = 1e-9


def _refuse(message: str):
    """Raise the physics' ParameterError (imported here: a run on native FMUs needs no physics)."""
    from traction_physics.parameters import ParameterError

    raise ParameterError(message)


@dataclass(frozen=True)
class PiecewiseConstant:
    """A value that changes at given times: values[k] holds on [times[k], times[k+1])."""

    times: tuple[float, ...]
    values: tuple[Any, ...]

    def __post_init__(self):
        if len(self.times) != len(self.values) or not self.times:
            _refuse(
                f"PiecewiseConstant needs as many times as values (at least one), "
                f"got {len(self.times)} times and {len(self.values)} values"
            )
        for t0, t1 in zip(self.times, self.times[1:]):
            if not t1 > t0:
                _refuse(
                    f"PiecewiseConstant times must be strictly increasing, got {t0!r} then {t1!r}"
                )
        if not all(math.isfinite(t) for t in self.times):
            _refuse(f"PiecewiseConstant times must be finite, got {self.times!r}")

    @classmethod
    def constant(cls, value: Any) -> "PiecewiseConstant":
        return cls((0.0,), (value,))

    def _segment(self, t: float) -> int:
        """The index of the last change at or before t (-1 before the first)."""
        return bisect.bisect_right(self.times, t + TIME_TOLERANCE) - 1

    def __call__(self, t: float) -> Any:
        return self.values[max(self._segment(t), 0)]

    def interval(self, t: float) -> tuple[Any, float, float]:
        """(value at t, first t with that value, first t after with another): the interval
        of times over which ``self(t)`` is this value (left-closed, as ``__call__``)."""
        k = self._segment(t)
        low = self.times[k] - TIME_TOLERANCE if k >= 0 else -math.inf
        high = self.times[k + 1] - TIME_TOLERANCE if k + 1 < len(self.times) else math.inf
        return self.values[max(k, 0)], low, high

    def breakpoints(self, t_start: float, t_stop: float) -> list[float]:
        """The change times strictly inside (t_start, t_stop)."""
        return [t for t in self.times[1:]
                if t_start + TIME_TOLERANCE < t < t_stop - TIME_TOLERANCE]


def paper_speed_command() -> PiecewiseConstant:
    """Motor speed command of eq. 3-10 [rad/s]: 2 pi, stepping to 3 pi and back every 0.5 s."""
    two_pi, three_pi = 2.0 * math.pi, 3.0 * math.pi
    times = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)
    values = (two_pi, three_pi, two_pi, three_pi, two_pi, three_pi, two_pi)
    return PiecewiseConstant(times, values)


def paper_friction(reading: str = "polach") -> PiecewiseConstant:
    """Friction of eq. 3-11 with the Table 1 parameters switching with it: dry, wet, low."""
    from traction_physics.polach import table1

    return PiecewiseConstant((0.0, 1.2, 2.2),
                             tuple(table1(name, reading) for name in ("dry", "wet", "low")))
