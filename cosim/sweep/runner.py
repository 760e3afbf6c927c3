"""Running a sweep's cases in parallel, in processes apart from the sweep's, locally or on Dask workers.

On Dask every case runs as ``python -m cosim.sweep.case CASE_FOLDER``: a fresh interpreter per
case, so no case sees another's FMU modules or state (pythonfmu's module clash), and a crash
ends only that case's process; each task starts it on its worker (``run_case_on_dask``), so the
case folders and FMUs must be on a filesystem the workers share. Locally, each of ``workers``
threads hands its cases to one process of its own that it reuses from case to case
(``cosim.sweep.case_worker``: the interpreter's start and the imports paid once, not per case);
the process runs each case with the very same function as ``cosim.sweep.case``, retires after a
case that loaded pythonfmu (so Python FMUs still get a fresh interpreter per case), and is
started again after a crash, which fails only the case it ran. Local and Dask results are
byte-identical.

A case whose metadata says completed, for the inputs it has now (the recorded
input hash), is skipped. A case run that does not complete leaves the case's
earlier complete result as it was and its own rows in ``case.partial.csv``. On Ctrl-C or SIGTERM no further case starts; the
running ones are sent SIGTERM, which ends their run cleanly at a step boundary
(rows kept, status ``interrupted``); and the outcome of every case is returned.
"""
from __future__ import annotations

import json
import math
import select
import subprocess
import sys
import threading
import time
import uuid
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from cosim.errors import InputError, install_hint
from cosim.master.interrupts import StopSignals
from cosim.analysis.csvio import metadata_path, partial_path
from cosim.sweep.cases import CASE_CSV, Case, prepare_cases
from cosim.sweep.sweep_file import Sweep

POLL_SECONDS = 0.2
CASE_LOG = "case.log"
NOT_RUN = "not run"


@dataclass(frozen=True)
class Outcome:
    status: str  # completed, failed, timeout, interrupted (as a run's metadata), or "not run"
    message: str
    wall_time: float  # [s] of the run; nan when the case did not run
    figures: dict = field(default_factory=dict)


def recorded_outcome(folder: Path, input_hash: str, csv: str = CASE_CSV) -> Optional[Outcome]:
    """What a case's metadata (of ``csv``: the complete result's by default) records of a run with
    these inputs; None without such a record."""
    try:
        metadata = json.loads(metadata_path(Path(folder) / csv).read_text())
    except (OSError, ValueError):
        return None
    record = metadata.get("sweep") or {}
    if record.get("input_hash") != input_hash:
        return None
    return Outcome(metadata["status"], metadata.get("message", ""), metadata.get("wall_time", math.nan),
                   record.get("figures", {}))


def _done(case: Case) -> Optional[Outcome]:
    recorded = recorded_outcome(case.folder, case.input_hash)
    return recorded if recorded and recorded.status == "completed" and case.csv.is_file() else None


# ---- one case --------------------------------------------------------------------

def run_case(folder: str, input_hash: str, timeout: Optional[float], stop: Callable[[], bool]) -> Outcome:
    """Run the case in ``folder`` in a fresh process; ``stop()`` turning true ends it cleanly."""
    folder = Path(folder)
    earlier = _before_run(folder)
    command = [sys.executable, "-m", "cosim.sweep.case", str(folder)]
    if timeout is not None:
        command += ["--timeout", repr(timeout)]
    started = time.perf_counter()
    with open(folder / CASE_LOG, "w", encoding="utf-8") as log:
        process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT)
        # a Ctrl-C at the terminal reaches the case process too, and may end it before stop() is seen
        stopped = _wait(process, stop) or stop()
    return _outcome(folder, input_hash, process.returncode, stopped, started, earlier)


#: the metadata of a case run that did not complete (cosim.master.results)
PARTIAL = partial_path(CASE_CSV)


def _before_run(folder: Path) -> Optional[str]:
    """Ready ``folder`` for a run: the earlier complete result stays until this run completes
    (cosim.master.results), an earlier partial one goes; the complete metadata's text as it was."""
    metadata_path(folder / PARTIAL).unlink(missing_ok=True)
    return _text(metadata_path(folder / CASE_CSV))


def _outcome(folder: Path, input_hash: str, exit_code, stopped: bool, started: float,
             earlier: Optional[str]) -> Outcome:
    """What became of a case run in ``folder``: its recorded outcome (its partial record, or a
    complete one that is not ``earlier``'s), else why there is none."""
    if metadata_path(folder / PARTIAL).exists():  # this run did not complete
        recorded = recorded_outcome(folder, input_hash, PARTIAL)
    else:  # this run's complete record, if it wrote one
        unchanged = _text(metadata_path(folder / CASE_CSV)) == earlier
        recorded = None if unchanged else recorded_outcome(folder, input_hash)
    if recorded is not None:
        return recorded
    last = _last_line(folder / CASE_LOG)
    wall = time.perf_counter() - started
    if stopped:
        return Outcome("interrupted", f"stopped before it recorded a result (exit code {exit_code})", wall)
    return Outcome("failed", f"the case process ended with exit code {exit_code}"
                   + (f": {last}" if last else ""), wall)


class CaseProcess:
    """A case process reused from case to case (``cosim.sweep.case_worker``): one per local worker
    thread, started when first needed and again after it retired or died."""

    def __init__(self):
        self._process: Optional[subprocess.Popen] = None

    def run(self, folder: str, input_hash: str, timeout: Optional[float], stop: Callable[[], bool]) -> Outcome:
        """As ``run_case``, in this reused process."""
        folder = Path(folder)
        earlier = _before_run(folder)
        started = time.perf_counter()
        process = self._started()
        process.stdin.write(json.dumps({"folder": str(folder), "timeout": timeout}) + "\n")
        process.stdin.flush()
        reply, stopped = _reply(process, stop)
        if reply is None or reply.get("retire"):
            self.close()
        code = reply["exit"] if reply is not None else process.returncode
        return _outcome(folder, input_hash, code, stopped or stop(), started, earlier)

    def _started(self) -> subprocess.Popen:
        if self._process is None or self._process.poll() is not None:
            self._process = subprocess.Popen([sys.executable, "-m", "cosim.sweep.case_worker"],
                                             stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                             stderr=subprocess.DEVNULL, text=True)
        return self._process

    def close(self) -> None:
        """End the process: the end of its requests, then waiting for it."""
        process, self._process = self._process, None
        if process is None:
            return
        try:
            process.stdin.close()
            process.wait(timeout=30)
        except (OSError, subprocess.TimeoutExpired):
            process.kill()
            process.wait()


def _reply(process: subprocess.Popen, stop: Callable[[], bool]) -> tuple[Optional[dict], bool]:
    """The reused process's reply to its case (None if it died first), and whether a stop request
    was passed on to it (once, as SIGTERM, which ends the case's run cleanly)."""
    stopped = False
    while True:
        ready, _, _ = select.select([process.stdout], [], [], POLL_SECONDS)
        if ready:
            line = process.stdout.readline()
            if not line:  # the process ended without replying: a crash, or a signal between cases
                process.wait()
                return None, stopped
            return json.loads(line), stopped
        if not stopped and stop():
            process.terminate()
            stopped = True


def _text(path: Path) -> Optional[str]:
    try:
        return path.read_text()
    except OSError:
        return None


def _wait(process: subprocess.Popen, stop: Callable[[], bool]) -> bool:
    """Wait for ``process``; pass a stop request on to it once, as SIGTERM. True if stopped."""
    stopped = False
    while True:
        try:
            process.wait(timeout=POLL_SECONDS)
            return stopped
        except subprocess.TimeoutExpired:
            if not stopped and stop():
                process.terminate()
                stopped = True


def _last_line(log: Path) -> str:
    lines = [line for line in log.read_text(encoding="utf-8", errors="replace").splitlines() if line.strip()]
    return lines[-1].removeprefix("cosim: error: ") if lines else ""


def run_case_on_dask(folder: str, input_hash: str, timeout: Optional[float], stop_event: str) -> Outcome:
    """A Dask task: ``run_case`` on the worker, stopped by the named ``distributed.Event``."""
    from distributed import Event

    return run_case(folder, input_hash, timeout, Event(stop_event).is_set)


# ---- where cases run -------------------------------------------------------------

class LocalWorkers:
    """Cases on this machine: ``workers`` threads, each handing its cases to a case process of its
    own that is reused from case to case (``CaseProcess``)."""

    def __init__(self, workers: int):
        self.slots = workers
        self.description = f"{workers} local worker{'s' if workers > 1 else ''}"
        self._pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="cosim-case")
        self._stop = threading.Event()
        self._thread = threading.local()
        self._processes: list[CaseProcess] = []

    def submit(self, case: Case, timeout: Optional[float]):
        return self._pool.submit(self._run, str(case.folder), case.input_hash, timeout)

    def _run(self, folder: str, input_hash: str, timeout: Optional[float]) -> Outcome:
        process = getattr(self._thread, "process", None)
        if process is None:
            process = self._thread.process = CaseProcess()
            self._processes.append(process)
        return process.run(folder, input_hash, timeout, self._stop.is_set)

    def request_stop(self) -> None:
        self._stop.set()

    def __enter__(self) -> "LocalWorkers":
        return self

    def __exit__(self, *exc) -> None:
        self._pool.shutdown(wait=True)
        for process in self._processes:
            process.close()


class DaskWorkers:
    """Cases on a Dask cluster: the one at ``scheduler``, or a local one of ``workers`` processes."""

    def __init__(self, scheduler: Optional[str], workers: Optional[int]):
        try:
            import distributed
        except ImportError:
            raise InputError("--dask and --scheduler need the distributed package: "
                             + install_hint("dask", "distributed>=2024.1")) from None
        self._cluster = None
        if scheduler is None:
            self._cluster = distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                                     dashboard_address=None)
        try:
            self._client = distributed.Client(scheduler or self._cluster)
        except (OSError, TimeoutError) as exc:
            raise InputError(f"--scheduler {scheduler}: cannot connect to a Dask scheduler there ({exc})") from None
        self.slots = workers or max(1, sum(self._client.nthreads().values()))
        where = f"the Dask cluster at {scheduler}" if scheduler else "a local Dask cluster"
        self.description = f"{where} ({self.slots} at a time)"
        self._event = f"cosim-sweep-stop-{uuid.uuid4().hex}"
        self._stop = distributed.Event(self._event, client=self._client)

    def submit(self, case: Case, timeout: Optional[float]):
        return self._client.submit(run_case_on_dask, str(case.folder), case.input_hash, timeout, self._event,
                                   pure=False, key=f"cosim-case-{case.id}-{uuid.uuid4().hex[:8]}")

    def request_stop(self) -> None:
        self._stop.set()

    def __enter__(self) -> "DaskWorkers":
        return self

    def __exit__(self, *exc) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


# ---- the sweep -------------------------------------------------------------------

@dataclass
class SweepRun:
    outcomes: dict[str, Outcome]  # case id -> outcome; every case once the run is over
    skipped: list[str]  # complete and unchanged: not run again
    pending: list[Case]  # to run
    stopped: bool = False  # Ctrl-C or SIGTERM ended the sweep early


def plan_sweep(sweep: Sweep, rerun: bool = False) -> SweepRun:
    """Write and check every case; those invalid fail, those done are skipped (unless ``rerun``)."""
    outcomes = {case_id: Outcome("failed", f"invalid value: {why}", math.nan)
                for case_id, why in prepare_cases(sweep.cases).items()}
    skipped, pending = [], []
    for case in sweep.cases:
        if case.id in outcomes:
            continue
        done = None if rerun else _done(case)
        if done is not None:
            outcomes[case.id] = done
            skipped.append(case.id)
        else:
            pending.append(case)
    return SweepRun(outcomes, skipped, pending)


def run_pending(plan: SweepRun, sweep: Sweep, workers: LocalWorkers | DaskWorkers,
                timeout: Optional[float] = None, progress: Optional[bool] = None) -> None:
    """Run the plan's pending cases on ``workers``, ``workers.slots`` at a time, with a progress bar
    over cases; a signal stops the sweep (``plan.stopped``), the cases not started are "not run"."""
    from tqdm import tqdm

    bar = tqdm(total=len(sweep.cases), initial=len(plan.outcomes), desc=sweep.name, unit="case",
               file=sys.stderr, disable=None if progress is None else not progress)
    queue, running = list(plan.pending), {}
    with StopSignals() as signals:
        while running or (queue and not plan.stopped):
            try:
                if signals.received and not plan.stopped:
                    plan.stopped = True
                    workers.request_stop()
                while queue and not plan.stopped and len(running) < workers.slots:
                    case = queue.pop(0)
                    running[workers.submit(case, timeout)] = case
                for future in [f for f in running if f.done()]:
                    plan.outcomes[running.pop(future).id] = _result(future)
                    bar.update()
                time.sleep(POLL_SECONDS)
            except KeyboardInterrupt:  # a second Ctrl-C: stopping already; the running cases end soon
                plan.stopped = True
                workers.request_stop()
    bar.close()
    for case in queue:
        plan.outcomes[case.id] = Outcome(NOT_RUN, "the sweep was stopped before this case started", math.nan)


def _result(future) -> Outcome:
    try:
        return future.result()
    except Exception as exc:  # the task itself failed (a Dask worker lost, say), not the case's run
        return Outcome("failed", f"the case's task failed: {type(exc).__name__}: {exc}", math.nan)
