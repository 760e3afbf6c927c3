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

import json
import os
import platform
import sys
import tempfile
from dataclasses import dataclass, field
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Optional

from .errors import InputError

CHUNK_ROWS = 2000


def metadata_path(csv: Path) -> Path:
    return Path(csv).with_suffix(".meta.json")


def write_json_atomically(data: dict, path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    with os.fdopen(fd, "w") as stream:
        json.dump(data, stream, indent=2, sort_keys=False, default=str)
        stream.write("\n")
    os.replace(tmp, path)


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


@dataclass
class CsvRecorder:
    """An observer that streams rows to ``<csv>.part`` and renames it when finished."""

    csv: Path
    columns: list[str]
    _buffer: list[str] = field(default_factory=list)
    _stream: Optional[object] = None
    rows: int = 0

    @property
    def part(self) -> Path:
        return self.csv.with_name(self.csv.name + ".part")

    def open(self) -> None:
        self.csv.parent.mkdir(parents=True, exist_ok=True)
        self._stream = open(self.part, "w", newline="\n", encoding="utf-8")
        self._stream.write(",".join(["time", *self.columns]) + "\n")

    def on_row(self, time: float, values) -> None:
        self._buffer.append(",".join(map(repr, (time, *(float(v) for v in values)))))
        self.rows += 1
        if len(self._buffer) >= CHUNK_ROWS:
            self._flush()

    def on_progress(self, time: float) -> None:
        pass

    def _flush(self) -> None:
        if self._buffer:
            self._stream.write("\n".join(self._buffer) + "\n")
            self._stream.flush()
            self._buffer.clear()

    def finish(self) -> None:
        """Flush every row so far, close, and move the part file into place."""
        if self._stream is None:
            return
        self._flush()
        self._stream.close()
        self._stream = None
        os.replace(self.part, self.csv)


class ProgressBar:
    """A tqdm bar over simulated time (silent when stderr is not a terminal)."""

    def __init__(self, start: float, stop: float, label: str, enabled: Optional[bool] = None):
        from tqdm import tqdm

        self._start = start
        # disable=None: tqdm switches itself off when stderr is not a terminal
        self._bar = tqdm(total=stop - start, desc=label, unit="s", file=sys.stderr,
                         disable=None if enabled is None else not enabled,
                         bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s sim [{elapsed}<{remaining}]")

    def on_row(self, time, values) -> None:
        pass

    def on_progress(self, time: float) -> None:
        self._bar.update(time - self._start - self._bar.n)

    def close(self) -> None:
        self._bar.close()
