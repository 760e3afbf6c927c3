"""The CSV recorder: rows streamed in chunks to a writer (the C thread, a process, or inline), exact, the same
bytes from each, never half-finished; a writer that cannot write names the file."""
from __future__ import annotations

import math
import random
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from cosim.errors import RunError
from cosim.master import native_library
from cosim.master.csv_writers import WRITERS
from cosim.master.results import CHUNK_ROWS, CsvRecorder

COLUMNS = ["a.x", "a.y", "b.z"]


def _rows(n: int, seed: int = 1):
    rng = random.Random(seed)
    # values whose shortest repr is long, tiny and huge ones, a negative zero
    specials = [0.1, -0.0, 1e-300, 6.02214076e23, math.pi, -2.5]
    for k in range(n):
        yield k * 1e-4, [rng.uniform(-1e3, 1e3), specials[k % len(specials)], float(k)]


def _writer(kind: str) -> str:
    if kind == "thread" and native_library.library() is None:
        pytest.skip("no compiled helpers here (no C compiler): no writer thread")
    return kind


def _record(path, writer: str, n: int) -> CsvRecorder:
    recorder = CsvRecorder(path, COLUMNS, writer=_writer(writer))
    recorder.open()
    for t, values in _rows(n):
        recorder.on_row(t, values)
        # memory: at most one chunk of rows is held in the master
        assert len(recorder._values) < CHUNK_ROWS * (len(COLUMNS) + 1)
    return recorder


@pytest.mark.parametrize("writer", list(WRITERS))
def test_rows_over_several_chunks_read_back_bit_for_bit(tmp_path, writer):
    n = 2 * CHUNK_ROWS + 123
    recorder = _record(tmp_path / "r.csv", writer, n)
    assert not (tmp_path / "r.csv").exists()  # nothing that looks complete before finish
    recorder.finish()
    assert not recorder.part.exists()
    assert recorder.writer_kind == writer
    frame = pd.read_csv(tmp_path / "r.csv")
    assert list(frame.columns) == ["time", *COLUMNS]
    expected = [[t, *values] for t, values in _rows(n)]
    assert frame.to_numpy().tolist() == expected


def test_every_writer_writes_the_same_bytes_rows_one_by_one_or_in_blocks(tmp_path):
    """Rows one by one (the Python loop) and blocks of rows (the compiled loop) give the same file from
    every writer."""
    import array

    n = 30_000
    texts = {}
    for writer in WRITERS:
        recorder = CsvRecorder(tmp_path / f"{writer}.csv", COLUMNS, writer=_writer(writer))
        recorder.open()
        rows = list(_rows(n))
        for t, values in rows[:CHUNK_ROWS + 7]:
            recorder.on_row(t, values)
        block = array.array("d", [v for t, values in rows[CHUNK_ROWS + 7:] for v in (t, *values)])
        for start in range(0, len(block), 256 * 4):  # as the compiled loop hands them over: 256 rows a chunk
            piece = block[start:start + 256 * 4]
            recorder.on_rows(memoryview(piece).cast("B"), len(piece) // 4)
        recorder.finish()
        assert recorder.rows == n
        texts[writer] = (tmp_path / f"{writer}.csv").read_bytes()
    assert texts["thread"] == texts["process"] == texts["inline"]
    assert texts["inline"].count(b"\n") == n + 1


def test_the_writer_thread_refuses_a_file_it_cannot_open_at_once_naming_it(tmp_path):
    target = tmp_path / "r.csv"
    recorder = CsvRecorder(target, COLUMNS, writer=_writer("thread"))
    recorder.part.mkdir()  # the part file cannot be opened
    with pytest.raises(RunError, match=r"r\.csv\.part: writing the CSV failed: Is a directory"):
        recorder.open()
    recorder.finish()  # (nothing to finish: run_scenario calls it on every path)
    assert not target.exists()


def test_a_writer_process_that_cannot_write_fails_finish_and_names_the_file(tmp_path):
    target = tmp_path / "r.csv"
    recorder = CsvRecorder(target, COLUMNS, writer="process")
    recorder.part.mkdir()  # the writer process cannot open its part file
    recorder.open()
    for t, values in _rows(CHUNK_ROWS + 1):
        recorder.on_row(t, values)
    with pytest.raises(RunError, match=r"r\.csv\.part: writing the CSV failed"):
        recorder.finish()
    assert not target.exists()


def test_the_writer_thread_wraps_round_its_ring_and_writes_what_inline_writes(tmp_path):
    """Rows 201 doubles wide: the ring holds 5,216 of them (8 MiB), so 7,000 rows go round it."""
    import array

    columns = [f"m.c{k}" for k in range(200)]
    block = array.array("d", [(i * 0.6180339887498949) % 1.0 * 10.0 ** (i % 13 - 6) for i in range(7_000 * 201)])
    texts = []
    for writer in ("thread", "inline"):
        recorder = CsvRecorder(tmp_path / f"{writer}.csv", columns, writer=_writer(writer))
        recorder.open()
        for start in range(0, len(block), 256 * 201):
            piece = block[start:start + 256 * 201]
            recorder.on_rows(memoryview(piece).cast("B"), len(piece) // 201)
        recorder.finish()
        texts.append((tmp_path / f"{writer}.csv").read_bytes())
    assert texts[0] == texts[1]


def test_a_write_the_thread_cannot_make_fails_finish_naming_the_file_and_leaves_the_part(tmp_path):
    """A file-size limit (RLIMIT_FSIZE, as a full disk) that the header fits under and the rows do
    not: the thread's write fails, finish says why and the part file stays."""
    _writer("thread")
    script = f"""
import resource, signal, sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
from test_csv_recorder import COLUMNS, _rows
from cosim.errors import RunError
from cosim.master.results import CsvRecorder
signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG instead
resource.setrlimit(resource.RLIMIT_FSIZE, (4096, 4096))
recorder = CsvRecorder({str(tmp_path / "r.csv")!r}, COLUMNS, writer="thread")
recorder.open()
for t, values in _rows(5000):
    recorder.on_row(t, values)
try:
    recorder.finish()
except RunError as exc:
    print(exc)
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"{tmp_path / 'r.csv.part'}: writing the CSV failed: File too large"
    assert (tmp_path / "r.csv.part").exists() and not (tmp_path / "r.csv").exists()
