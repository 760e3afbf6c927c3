"""Where a run's rows become CSV text, beside the step loop: each writer takes rows of doubles
(time, then the columns) and writes them, as ``repr`` writes each value, to the run's part file.

- ``ThreadWriter``: the C writer thread (``native/csv_writer.c``) of the master's compiled
  helpers: a ring of rows that the loop fills without waiting and a thread that formats and
  writes them, in this process, with no Python and no pipe in between;
- ``ProcessWriter``: without the compiled helpers, a ``csv_sink`` process that the rows reach
  through a pipe, formatted there by ``repr`` on the machine's other core;
- ``InlineWriter``: formatted in the master itself (``inline``, or no interpreter to start).

``open_writer`` picks the first that can run here (or the one named). All three write the same bytes
(tests/master/test_csv_recorder.py). A writer that cannot write says so in one line naming the file
(``RunError``): the thread when the file is opened, the others when they are closed.
"""
from __future__ import annotations

import array
import ctypes
import os
import subprocess
import sys
from pathlib import Path

from cosim.errors import RunError
from cosim.master.float_format import format_rows

PIPE_BYTES = 1 << 20  # the writer's pipe: room for a few chunks, so a write does not wait for it
F_SETPIPE_SZ = 1031  # fcntl command (Linux; elsewhere the pipe keeps its size)


def _failed(part: Path, why: str) -> RunError:
    return RunError(f"{part}: writing the CSV failed: {why}")


class ThreadWriter:
    """The rows to ``native/csv_writer.c``'s ring, formatted and written by its thread."""

    kind = "thread"

    def __init__(self, lib: ctypes.CDLL, part: Path, header: str, width: int):
        self.part, self.width, self._lib = part, width, lib
        self._handle = lib.cosim_writer_open(os.fsencode(part), header.encode("utf-8"), width)
        if not self._handle:
            raise _failed(part, os.strerror(ctypes.get_errno()))
        self.wait_seconds = 0.0  # the loop's time waiting for room in the ring (known at close)

    def write(self, values) -> None:
        """Rows as an ``array('d')``."""
        address, length = values.buffer_info()
        self._lib.cosim_writer_push(self._handle, address, length // self.width)

    def write_block(self, block: memoryview, n_rows: int) -> None:
        """Rows as the bytes of their doubles (the compiled loop's block), copied into the ring."""
        kind = ctypes.c_char * len(block)
        buffer = kind.from_buffer(block) if not block.readonly else kind.from_buffer_copy(block)
        self._lib.cosim_writer_push(self._handle, ctypes.addressof(buffer), n_rows)

    def close(self) -> None:
        handle, self._handle = self._handle, None
        self.wait_seconds = self._lib.cosim_writer_wait_seconds(handle)
        error = self._lib.cosim_writer_close(handle)
        if error:
            raise _failed(self.part, os.strerror(error))


class ProcessWriter:
    """The rows down a pipe to ``python -m cosim.master.csv_sink PART WIDTH``."""

    kind = "process"
    wait_seconds = 0.0

    def __init__(self, part: Path, header: str, width: int):
        self.part = part
        self._sink = subprocess.Popen([sys.executable, "-m", "cosim.master.csv_sink", str(part), str(width)],
                                      stdin=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True)
        _enlarge_pipe(self._sink.stdin)
        self._sink.stdin.write(header.encode("utf-8"))

    def write(self, values) -> None:
        self.write_block(values, 0)

    def write_block(self, block, n_rows: int) -> None:
        try:
            self._sink.stdin.write(block)
        except BrokenPipeError:
            pass  # the sink has ended; close() reports why

    def close(self) -> None:
        sink, self._sink = self._sink, None
        try:
            sink.stdin.close()
        except BrokenPipeError:
            pass
        error = sink.stderr.read().decode("utf-8", errors="replace").strip()
        if sink.wait() != 0:
            raise _failed(self.part, error.splitlines()[-1] if error else f"exit code {sink.returncode}")


class InlineWriter:
    """The rows formatted here, between the loop's steps."""

    kind = "inline"
    wait_seconds = 0.0

    def __init__(self, part: Path, header: str, width: int):
        self.part, self.width = part, width
        self._stream = open(part, "w", newline="\n", encoding="utf-8")
        self._stream.write(header)

    def write(self, values) -> None:
        self._stream.write(format_rows(values, self.width))

    def write_block(self, block: memoryview, n_rows: int) -> None:
        values = array.array("d")
        values.frombytes(block)
        self.write(values)

    def close(self) -> None:
        self._stream.close()


WRITERS = {"thread": ThreadWriter, "process": ProcessWriter, "inline": InlineWriter}


def open_writer(part: Path, header: str, width: int, kind: str = "auto"):
    """The writer of rows ``width`` doubles wide into ``part``, its header line written: the
    first of thread, process and inline that can run here, or the one of WRITERS named."""
    from cosim.master.native_library import library

    if kind == "auto":
        lib = library()
        if lib is not None:
            return ThreadWriter(lib, part, header, width)
        try:
            return ProcessWriter(part, header, width)
        except OSError:  # no interpreter to start (an embedded Python): format here
            return InlineWriter(part, header, width)
    if kind == "thread":
        lib = library()
        if lib is None:
            raise RunError(f"{part}: the C writer thread needs the master's compiled helpers, which are not built")
        return ThreadWriter(lib, part, header, width)
    return WRITERS[kind](part, header, width)


def _enlarge_pipe(stream) -> None:
    """Give the pipe to the writer PIPE_BYTES where the system allows it: a 64 KiB pipe
    made each chunk's write wait until the writer had formatted most of it (measured:
    7 % of a paper run's wall time blocked)."""
    try:
        import fcntl

        fcntl.fcntl(stream.fileno(), F_SETPIPE_SZ, PIPE_BYTES)
    except (ImportError, OSError):  # not Linux, or above /proc/sys/fs/pipe-max-size
        pass
