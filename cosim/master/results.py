"""Result files: the CSV table and the metadata beside it.

The CSV's first column is ``time``, the others ``instance.variable``; floats are
written with ``repr`` (shortest exact round trip), so a rerun gives a
byte-identical file and pandas or ``fmpy.util.read_csv`` read it back exactly.

While a run is going, rows are streamed in chunks to ``<name>.csv.part`` in the
CSV's folder, and ``<name>.partial.meta.json`` says ``"status": "running"``; the
last complete result, ``<name>.csv`` with its ``<name>.meta.json`` and figures,
is not touched. When the run ends in any controlled way the rows so far are
flushed and the part file is renamed (atomically): to ``<name>.csv`` if the run
completed, its metadata then replacing ``<name>.meta.json``; to
``<name>.partial.csv`` if it failed, was interrupted or timed out, its metadata
(status, time reached, why) in ``<name>.partial.meta.json``. A hard kill leaves
the ``.part`` file and a "running" status beside the earlier result, which no
reader mistakes for a finished one.
"""
from __future__ import annotations

import array
import hashlib
import json
import os
import platform
import sys
from pathlib import Path
from typing import Optional

from cosim.analysis.csvio import metadata_path
from cosim.cache import read_entry, write_entry
from cosim.master.csv_writers import open_writer
from cosim.errors import InputError, RunError

CHUNK_ROWS = 1000


VERSIONED = ("readhesion-cosim", "fmpy", "pythonfmu", "numpy", "scipy", "pandas", "matplotlib")
VERSIONS_KIND = "package-versions"  # the cache's folder of package_versions' answers


def package_versions() -> dict[str, str]:
    """The Python version and the installed version of each of VERSIONED ("not installed" if
    absent), for a run's metadata. Asking importlib.metadata takes a tenth of a short run, so the
    answer is kept in the cache folder under the digest of what it is read from (``_environment_key``)
    and asked again only when that changed."""
    key = _environment_key()
    kept = read_entry(VERSIONS_KIND, key)
    if kept is not None:
        try:
            versions = json.loads(kept)
            if isinstance(versions, dict) and set(versions) == {"python", *VERSIONED}:
                return versions
        except ValueError:
            pass
    from importlib import metadata as importlib_metadata

    versions = {"python": platform.python_version()}
    for name in VERSIONED:
        try:
            versions[name] = importlib_metadata.version(name)
        except importlib_metadata.PackageNotFoundError:
            versions[name] = "not installed"
    write_entry(VERSIONS_KIND, key, json.dumps(versions).encode("utf-8"))
    return versions


def _environment_key() -> str:
    """The interpreter and, folder by folder of its import path in order, the distributions'
    metadata folders there: a *.dist-info folder's name carries its version (installing, removing
    or upgrading a package changes the names), an *.egg-info's modification time stands for its."""
    parts = [sys.executable, sys.version, *VERSIONED]
    for folder in sys.path:
        parts.append(f"\0{folder}")
        try:
            with os.scandir(folder or ".") as entries:
                parts += sorted(entry.name if entry.name.endswith(".dist-info") else
                                f"{entry.name}\0{entry.stat().st_mtime_ns}"
                                for entry in entries if entry.name.endswith((".dist-info", ".egg-info")))
        except OSError:  # gone, or a zip archive
            pass
    return hashlib.sha256("\n".join(parts).encode("utf-8")).hexdigest()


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

    Rows are collected as doubles and handed over in chunks to a writer that formats and writes
    them beside the loop (``csv_writers``: the C writer thread, else a ``csv_sink`` process);
    ``writer`` names one of ``csv_writers.WRITERS`` instead ("inline": formatted here).
    """

    wants_rows = True  # an observer of the rows (``step_loop.Observer``)

    def __init__(self, csv: Path, columns: list[str], writer: str = "auto"):
        self.csv = Path(csv)
        self.columns = list(columns)
        self.writer = writer
        self.rows = 0
        self._values = array.array("d")
        self._chunk_size = CHUNK_ROWS * (len(self.columns) + 1)  # doubles handed over at once
        self._writer = None
        self.writer_kind, self.wait_seconds = "", 0.0  # which writer wrote, and how long the loop waited for it

    @property
    def part(self) -> Path:
        return self.csv.with_name(self.csv.name + ".part")

    def open(self) -> None:
        """Create the part file with its header; RunError naming it if it cannot be written."""
        self.csv.parent.mkdir(parents=True, exist_ok=True)
        header = ",".join(["time", *self.columns]) + "\n"
        self._writer = open_writer(self.part, header, len(self.columns) + 1, self.writer)
        self.writer_kind = self._writer.kind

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
        self._flush()
        self._writer.write_block(block, n_rows)
        self.rows += n_rows

    def on_progress(self, time: float) -> None:
        pass

    def _flush(self) -> None:
        if self._values:
            self._writer.write(self._values)
            self._values = array.array("d")

    def finish(self, target: Optional[Path] = None) -> None:
        """Write every row so far, close, and move the part file to ``target`` (default: the CSV).

        Raises RunError, leaving the part file, if the writer could not write them all."""
        if self._writer is None:
            return
        self._flush()
        writer, self._writer = self._writer, None
        try:
            writer.close()
        finally:
            self.wait_seconds = writer.wait_seconds
        os.replace(self.part, target or self.csv)


