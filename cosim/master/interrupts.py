"""Stopping a run at a step boundary when the user presses Ctrl-C or the system sends SIGTERM.

A Python signal handler that raises runs at the next bytecode boundary, which may
be inside an FMU: pythonfmu FMUs execute their Python in this interpreter, so a
``KeyboardInterrupt`` raised there becomes an fmi2Fatal of that FMU and the run
could no longer free it (FMI 2.0, section 2.1.3). While a ``StopSignals`` is
active the handlers only record the signal; the master loop looks at
``received`` between steps and ends the run there, writing every row so far. A
second Ctrl-C raises ``KeyboardInterrupt`` at once, for an FMU that never returns.
"""
from __future__ import annotations

import signal
import threading
from typing import Optional

HANDLED = (signal.SIGINT, signal.SIGTERM)


class StopSignals:
    """Context manager: SIGINT and SIGTERM set ``received`` (the signal's name) instead of raising."""

    def __init__(self) -> None:
        self.received: Optional[str] = None
        self._previous: dict = {}

    def _handle(self, signum, frame) -> None:
        if self.received is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt  # the second Ctrl-C: stop now, wherever we are
        self.received = signal.Signals(signum).name

    def __enter__(self) -> "StopSignals":
        if threading.current_thread() is threading.main_thread():  # handlers live in the main thread only
            for signum in HANDLED:
                self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()
