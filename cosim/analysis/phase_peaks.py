"""The run summary's key figures per friction phase (peak |creepage|, peak |creep force|, peak
|T_e| while rig.mu0 holds a value), from arrays, in one pass over the rows as they come.

Plain Python over sequences (lists, columns of a memoryview, numpy arrays), so a run computes
them from its rows as it records them (``PhasePeaks``, an observer of the run) importing neither
pandas nor numpy (together half of a short all-native run's time); the same functions compute
them from a result file (``key_figures.phase_lines_of_file``), so both give the same lines.
"""
from __future__ import annotations

PHASE_COLUMNS = ("time", "rig.mu0", "rig.creepage", "rig.creep_force", "motor.T_e")
#: Friction phases a summary lists one by one; a run with more (mu0 a ramp or a table) gets one line
MAX_PHASE_LINES = 8


def phase_peaks_of(time, mu0, creepage, force, torque) -> list[list[float]]:
    """[t_start, t_end, mu0, peak |creepage|, peak |creep force|, peak |T_e|] per run of constant mu0."""
    n = len(mu0)
    if not n:
        return []
    starts = [0, *(k for k in range(1, n) if mu0[k] != mu0[k - 1])]
    ends = [*starts[1:], n]
    return [[float(time[a]), float(time[b - 1]), float(mu0[a]), _peak(creepage[a:b]), _peak(force[a:b]),
             _peak(torque[a:b])] for a, b in zip(starts, ends)]


def _peak(values) -> float:
    return float(max(map(abs, values)))


def merge_phases(phases: list[list[float]], more: list[list[float]]) -> None:
    """Append the phases of the next rows, joining a phase that the boundary between them split."""
    for phase in more:
        if phases and phases[-1][2] == phase[2]:
            last = phases[-1]
            last[1] = phase[1]
            last[3:] = [max(a, b) for a, b in zip(last[3:], phase[3:])]
        else:
            phases.append(phase)


def lines_of(phases: list[list[float]]) -> list[str]:
    """One line per friction phase (one for the whole run beyond MAX_PHASE_LINES phases)."""
    if len(phases) <= MAX_PHASE_LINES:
        return [_line(*phase) for phase in phases]
    low, high = min(p[2] for p in phases), max(p[2] for p in phases)
    peaks = [max(p[k] for p in phases) for k in (3, 4, 5)]
    return [f"mu0 varying, {len(phases)} values from {low:.3g} to {high:.3g} ({phases[0][0]:.3g}-{phases[-1][1]:.3g} s): "
            f"peak |creepage| {100 * peaks[0]:.2f} %, peak creep force {peaks[1]:.0f} N, peak |T_e| {peaks[2]:.0f} N.m"]


def _line(t0: float, t1: float, mu0: float, creepage: float, force: float, torque: float) -> str:
    return (f"mu0 = {mu0:.3g} ({t0:.3g}-{t1:.3g} s): peak |creepage| {100 * creepage:.2f} %, "
            f"peak creep force {force:.0f} N, peak |T_e| {torque:.0f} N.m")


class PhasePeaks:
    """An observer of a run's rows (time, then the recorded columns) that keeps the phase peaks;
    ``positions``: where PHASE_COLUMNS are in a row (time is 0)."""

    BATCH = 4096  # rows given one by one (the Python loop) are gathered and taken this many at a time
    wants_rows = True  # (the master's observer interface, cosim.master.step_loop.Observer)

    def __init__(self, positions: list[int], width: int):
        self.positions, self.width = positions, width
        self.phases: list[list[float]] = []
        self._pending: list[float] = []

    def on_row(self, time: float, values) -> None:
        self._pending.append(time)
        self._pending.extend(values)
        if len(self._pending) >= self.BATCH * self.width:
            self._take_pending()

    def on_rows(self, block, n_rows: int) -> None:
        self._take(memoryview(block).cast("d")[:n_rows * self.width], n_rows)

    def on_progress(self, time: float) -> None:
        pass

    def lines(self) -> list[str]:
        self._take_pending()
        return lines_of(self.phases)

    def _take_pending(self) -> None:
        if self._pending:
            rows, self._pending = self._pending, []
            self._take(rows, len(rows) // self.width)

    def _take(self, values, n_rows: int) -> None:
        """``n_rows`` rows, one after another in ``values``: each column every ``width``-th value."""
        columns = [values[p:n_rows * self.width:self.width] for p in self.positions]
        merge_phases(self.phases, phase_peaks_of(*columns))
