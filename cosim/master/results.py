"""Result files: the CSV table and the metadata beside it.

The CSV's first column is ``time``, the others ``instance.variable``; floats are
written with ``repr`` (shortest exact round trip), so a rerun gives a
byte-identical file and pandas or ``fmpy.util.read_csv`` read it back exactly.

While a run is going, rows are streamed in chunks to ``<name>.csv.part``; the
metadata ``<name>.meta.json`` says ``"status": "running"``. When the run ends
in any controlled way (completed, failed, interrupted, timed out) the rows so
far are flushed, the part file is renamed to ``<name>.csv`` and the metadata
records the status, the time reached and why. A hard kill leaves only the
``.part`` file and a "running" status, which no reader mistakes for a
finished result.
"""
from __future__ import annotations

import array
import os
import platform
import subprocess
import sys
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Optional

from cosim.analysis.csvio import metadata_path
from cosim.master.float_format import format_rows
from cosim.errors import InputError, RunError

CHUNK_ROWS = 1000
PIPE_BYTES = 1 << 20  # the writer's pipe: room for a few chunks, so a write does not wait for it
F_SETPIPE_SZ = 1031  # fcntl command (Linux; elsewhere the pipe keeps its size)


def package_versions() -> dict[str, str]:
    versions = {"python": platform.python_version()}
    for name in ("readhesion-cosim", "fmpy", "pythonfmu", "numpy", "scipy", "pandas", "matplotlib"):
        try:
            versions[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def check_output_target(csv: Path, force: bool) -> None:
    """Refuse to overwrite a file that is not one of our results, unless forced."""
    csv = Path(csv)
    if csv.exists() and not force:
        if csv.is_dir():
            raise InputError(f"{csv}: output path is a folder")
        if not metadata_path(csv).exists():
            raise InputError(f"{csv}: exists and is not a cosim result (no {metadata_path(csv).name} "
                             f"beside it); use --force to overwrite it")


class CsvRecorder:
    """An observer that streams rows to ``<csv>.part`` and renames it when finished.

    Rows are collected as doubles and sent in chunks to a ``csv_sink`` process that
    formats and writes them (the master's core stays on the simulation); with
    ``inline=True``, or where no Python can be started, they are formatted here.
    """

    def __init__(self, csv: Path, columns: list[str], inline: bool = False):
        self.csv = Path(csv)
        self.columns = list(columns)
        self.inline = inline
        self.rows = 0
        self._values = array.array("d")
        self._chunk_size = CHUNK_ROWS * (len(self.columns) + 1)  # doubles sent at once
        self._sink: Optional[subprocess.Popen] = None
        self._stream = None

    @property
    def part(self) -> Path:
        return self.csv.with_name(self.csv.name + ".part")

    def open(self) -> None:
        self.csv.parent.mkdir(parents=True, exist_ok=True)
        header = ",".join(["time", *self.columns]) + "\n"
        if not self.inline:
            try:
                self._sink = subprocess.Popen(
                    [sys.executable, "-m", "cosim.master.csv_sink", str(self.part), str(len(self.columns) + 1)],
                    stdin=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
                _enlarge_pipe(self._sink.stdin)
                self._sink.stdin.write(header.encode("utf-8"))
                return
            except OSError:  # no interpreter to start (an embedded Python): format here
                self._sink = None
        self._stream = open(self.part, "w", newline="\n", encoding="utf-8")
        self._stream.write(header)

    def on_row(self, time: float, values) -> None:
        chunk = self._values
        chunk.append(time)
        chunk.extend(values)  # floats (VariableBatch, signals)
        self.rows += 1
        if len(chunk) >= self._chunk_size:
            self._flush()

    def on_rows(self, block, n_rows: int) -> None:
        """``n_rows`` rows at once, as the bytes of their doubles (time, then the columns; the
        compiled loop's block)."""
        self._values.frombytes(block)
        self.rows += n_rows
        if len(self._values) >= self._chunk_size:
            self._flush()

    def on_progress(self, time: float) -> None:
        pass

    def _flush(self) -> None:
        if not self._values:
            return
        if self._sink is not None:
            try:
                self._sink.stdin.write(self._values)
            except BrokenPipeError:
                pass  # the sink has ended; finish() reports why
        else:
            self._stream.write(format_rows(self._values, len(self.columns) + 1))
        self._values = array.array("d")

    def finish(self) -> None:
        """Write every row so far, close, and move the part file into place.

        Raises RunError, leaving the part file, if the sink could not write them all."""
        if self._sink is None and self._stream is None:
            return
        self._flush()
        if self._sink is not None:
            sink, self._sink = self._sink, None
            try:
                sink.stdin.close()
            except BrokenPipeError:
                pass
            error = sink.stderr.read().decode("utf-8", errors="replace").strip()
            if sink.wait() != 0:
                last = error.splitlines()[-1] if error else f"exit code {sink.returncode}"
                raise RunError(f"{self.part}: writing the CSV failed: {last}")
        else:
            self._stream.close()
            self._stream = None
        os.replace(self.part, self.csv)


def _enlarge_pipe(stream) -> None:
    """Give the pipe to the writer PIPE_BYTES where the system allows it: a 64 KiB pipe
    made each chunk's write wait until the writer had formatted most of it (measured:
    7 % of a paper run's wall time blocked)."""
    try:
        import fcntl

        fcntl.fcntl(stream.fileno(), F_SETPIPE_SZ, PIPE_BYTES)
    except (ImportError, OSError):  # not Linux, or above /proc/sys/fs/pipe-max-size
        pass


class ProgressBar:
    """A tqdm bar over simulated time (silent when stderr is not a terminal)."""

    def __init__(self, start: float, stop: float, label: str, enabled: Optional[bool] = None):
        from tqdm import tqdm

        self._start = start
        # disable=None: tqdm switches itself off when stderr is not a terminal
        self._bar = tqdm(total=stop - start, desc=label, unit="s", file=sys.stderr,
                         disable=None if enabled is None else not enabled,
                         bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s sim [{elapsed}<{remaining}]")

    wants_rows = False  # (the master sends it no rows: Execution._emit)

    def on_row(self, time, values) -> None:
        pass

    def on_rows(self, block, n_rows: int) -> None:
        pass

    def on_progress(self, time: float) -> None:
        self._bar.update(time - self._start - self._bar.n)

    def close(self) -> None:
        self._bar.close()
