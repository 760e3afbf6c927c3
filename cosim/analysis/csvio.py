"""Reading tables with clear errors, and writing them so a reader never sees a half-written file."""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pandas as pd


def write_csv_atomically(frame: pd.DataFrame, path: Path) -> Path:
    """Write ``frame`` to ``path`` through a temporary file in the same folder, then rename.

    The rename is atomic on POSIX and Windows, so ``path`` holds either its old
    content or the complete new table. Floats keep full precision (repr), so
    the file reads back bit-identically.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    try:
        with os.fdopen(fd, "w", newline="") as stream:
            frame.to_csv(stream, index=False, float_format="%.17g")
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


class TableError(ValueError):
    """A CSV file is missing or unreadable; the message names the file."""


def read_table(path: Path) -> pd.DataFrame:
    """A CSV table with a header row, or TableError naming the file and what is wrong."""
    try:
        return pd.read_csv(path)
    except FileNotFoundError:
        raise TableError(f"{path}: file not found") from None
    except IsADirectoryError:
        raise TableError(f"{path}: is a folder, not a CSV file") from None
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise TableError(f"{path}: not a readable CSV table ({exc})") from None


def read_result_table(path: Path) -> pd.DataFrame:
    """``read_table`` of a result: TableError also when it has no time column."""
    frame = read_table(path)
    if "time" not in frame.columns:
        raise TableError(f"{path}: no 'time' column; not a result table")
    return frame
