"""Result files: reading tables with clear errors, and writing tables and metadata so that a
reader never sees a half-written file."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import TYPE_CHECKING, Callable, TextIO

from cosim.files import temporary_beside

if TYPE_CHECKING:  # pandas is imported where a table is read: a run records without it
    import pandas as pd


def metadata_path(csv: Path) -> Path:
    """Where a result CSV's metadata is (``<name>.meta.json``: status, scenario, roles, versions)."""
    return Path(csv).with_suffix(".meta.json")


def partial_path(csv: Path) -> Path:
    """Where a run that did not complete keeps its rows (``<name>.partial.csv``, its metadata
    ``<name>.partial.meta.json``), so that the last complete ``<name>.csv`` stays as it was."""
    return Path(csv).with_suffix(".partial.csv")


def write_atomically(path: Path, write: Callable[[TextIO], None]) -> Path:
    """Call ``write`` on a temporary file in ``path``'s folder, then rename it to ``path``.

    The rename is atomic on POSIX and Windows, so ``path`` holds either its old content or the
    complete new one; on any error the temporary file is removed and ``path`` is left as it was.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = temporary_beside(path)
    try:
        with os.fdopen(fd, "w", newline="") as stream:
            write(stream)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_csv_atomically(frame: pd.DataFrame, path: Path) -> Path:
    """``frame`` to ``path`` atomically (``write_atomically``). Floats keep full precision (repr),
    so the file reads back bit-identically."""
    return write_atomically(path, lambda stream: frame.to_csv(stream, index=False, float_format="%.17g"))


def write_json_atomically(data: dict, path: Path) -> Path:
    """``data`` as indented JSON to ``path`` atomically (``write_atomically``)."""
    def write(stream):
        json.dump(data, stream, indent=2, sort_keys=False, default=str)
        stream.write("\n")

    return write_atomically(path, write)


class TableError(ValueError):
    """A CSV file is missing or unreadable; the message names the file."""


def read_table(path: Path) -> pd.DataFrame:
    """A CSV table with a header row, or TableError naming the file and what is wrong."""
    import pandas as pd

    try:
        return pd.read_csv(path)
    except FileNotFoundError:
        raise TableError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise TableError(f"{path}: is a folder, not a CSV file") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        reason = " ".join(str(exc).split())  # pandas ends some of its messages with a newline
        raise TableError(f"{path}: not a readable CSV table ({reason})") from None


def read_result_table(path: Path) -> pd.DataFrame:
    """``read_table`` of a result: TableError also when it has no time column."""
    frame = read_table(path)
    if "time" not in frame.columns:
        raise TableError(f"{path}: no 'time' column; not a result table")
    return frame
