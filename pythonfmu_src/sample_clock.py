"""The sample instants of a discrete controller (the motor's current loop, the controllers'
speed loops), counted rather than summed; native/fmu_shell.h's ``tp_sample_due`` is its C twin.
Bundled into each FMU beside ``fmu_support``, as ``sample_clock_<hash>`` (docs/fmus.md)."""
from __future__ import annotations


class SampleClock:
    """The sample instants t0 + k T_s of a discrete controller, k an integer count.

    Instants are computed, never accumulated, so they do not drift; an instant
    within 1e-6 T_s of a step's end belongs to the next step.
    """

    def __init__(self, start_time: float, period: float):
        self.start_time = start_time
        self.period = period
        self.next_index = 0

    def next_due(self, t_end: float):
        """The next sample instant if it falls before t_end, else None."""
        instant = self.start_time + self.next_index * self.period
        return instant if instant < t_end - 1e-6 * self.period else None

    def advance(self) -> None:
        self.next_index += 1
