"""The CSV recorder: rows streamed in chunks to a writer process (or inline), exact, never half-finished."""
from __future__ import annotations

import math
import random

import pandas as pd
import pytest

from cosim.errors import RunError
from cosim.master.results import CHUNK_ROWS, CsvRecorder

COLUMNS = ["a.x", "a.y", "b.z"]


def _rows(n: int, seed: int = 1):
    rng = random.Random(seed)
    # values whose shortest repr is long, tiny and huge ones, a negative zero
    specials = [0.1, -0.0, 1e-300, 6.02214076e23, math.pi, -2.5]
    for k in range(n):
        yield k * 1e-4, [rng.uniform(-1e3, 1e3), specials[k % len(specials)], float(k)]


def _record(path, inline: bool, n: int) -> CsvRecorder:
    recorder = CsvRecorder(path, COLUMNS, inline=inline)
    recorder.open()
    for t, values in _rows(n):
        recorder.on_row(t, values)
        # memory: at most one chunk of rows is held in the master
        assert len(recorder._values) < CHUNK_ROWS * (len(COLUMNS) + 1)
    return recorder


@pytest.mark.parametrize("inline", [False, True], ids=["writer-process", "inline"])
def test_rows_over_several_chunks_read_back_bit_for_bit(tmp_path, inline):
    n = 2 * CHUNK_ROWS + 123
    recorder = _record(tmp_path / "r.csv", inline, n)
    assert not (tmp_path / "r.csv").exists()  # nothing that looks complete before finish
    recorder.finish()
    assert not recorder.part.exists()
    frame = pd.read_csv(tmp_path / "r.csv")
    assert list(frame.columns) == ["time", *COLUMNS]
    expected = [[t, *values] for t, values in _rows(n)]
    assert frame.to_numpy().tolist() == expected


def test_the_writer_process_and_inline_write_the_same_bytes(tmp_path):
    for inline in (False, True):
        _record(tmp_path / f"{inline}.csv", inline, CHUNK_ROWS + 7).finish()
    assert (tmp_path / "False.csv").read_bytes() == (tmp_path / "True.csv").read_bytes()


def test_a_writer_that_cannot_write_fails_finish_and_names_the_file(tmp_path):
    target = tmp_path / "r.csv"
    recorder = CsvRecorder(target, COLUMNS)
    recorder.part.mkdir()  # the writer process cannot open its part file
    recorder.open()
    for t, values in _rows(CHUNK_ROWS + 1):
        recorder.on_row(t, values)
    with pytest.raises(RunError, match=r"r\.csv\.part: writing the CSV failed"):
        recorder.finish()
    assert not target.exists()
