"""How far a run is, while it runs: a tqdm bar on a terminal; where stderr is not a terminal (a log,
CI), a line at every tenth of the simulated time, so a log shows the run moving and how fast."""
from __future__ import annotations

import sys
import time as wallclock
from typing import Optional

#: A progress line at every this share of the simulated time when stderr is not a terminal
LINE_EVERY = 0.1


class Progress:
    """An observer of the run's time only (``step_loop.Observer``)."""

    wants_rows = False  # (the master sends it no rows: step_loop.Rows)

    def on_row(self, time, values) -> None:
        pass

    def on_rows(self, block, n_rows: int) -> None:
        pass


class NoProgress(Progress):
    """--quiet: nothing (and no tqdm imported)."""

    def on_progress(self, time: float) -> None:
        pass

    def close(self) -> None:
        pass


class ProgressBar(Progress):
    """A tqdm bar over simulated time."""

    def __init__(self, start: float, stop: float, label: str):
        from tqdm import tqdm

        self._start = start
        self._bar = tqdm(total=stop - start, desc=label, unit="s", file=sys.stderr,
                         bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s sim [{elapsed}<{remaining}]")

    def on_progress(self, time: float) -> None:
        self._bar.update(time - self._start - self._bar.n)

    def close(self) -> None:
        self._bar.close()


class ProgressLines(Progress):
    """``label: 30 % (t=1.05 of 3.5 s, 0.4 s wall)`` on stderr at every ``LINE_EVERY`` of the run."""

    def __init__(self, start: float, stop: float, label: str, stream=None):
        self._start, self._span, self._label = start, stop - start, label
        self._stream = stream or sys.stderr
        self._began = wallclock.perf_counter()
        self._next = 1  # the next tenth to report

    def on_progress(self, time: float) -> None:
        share = (time - self._start) / self._span if self._span > 0 else 1.0
        if share + 1e-12 < self._next * LINE_EVERY:
            return
        self._next = int(share / LINE_EVERY + 1e-9) + 1
        print(f"{self._label}: {share:.0%} (t={time:.6g} of {self._start + self._span:.6g} s, "
              f"{wallclock.perf_counter() - self._began:.1f} s wall)", file=self._stream, flush=True)

    def close(self) -> None:
        pass


def progress_for(start: float, stop: float, label: str, enabled: Optional[bool] = None) -> Progress:
    """The bar (``enabled`` True, or None on a terminal), lines (None elsewhere), or nothing (False)."""
    if enabled is False:
        return NoProgress()
    if enabled is None and not _is_terminal(sys.stderr):
        return ProgressLines(start, stop, label)
    return ProgressBar(start, stop, label)


def _is_terminal(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False
