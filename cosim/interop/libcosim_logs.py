"""libcosim's CSV observer logs (one file per simulator, written by ``cosim run`` of an exported
system structure in libcosim, or by libcosim's own tools) read as one result table, so that
``cosim compare`` and the key figures read them like our own runs."""
from __future__ import annotations

import re
from pathlib import Path

import pandas as pd

from cosim.analysis.csvio import TableError, read_table
from cosim.errors import InputError


#: libcosim's CSV observer names a log <instance>_<YYYYMMDD>_<HHMMSS>_<microseconds>.csv
_LIBCOSIM_LOG = re.compile(r"^(?P<instance>.+)_\d{8}_\d{6}_\d+$")


def libcosim_instance(path: Path) -> str:
    """The instance a libcosim log belongs to: its file name without the time stamp (an
    instance name may hold underscores itself: my_rig_20261216_141708_358271 is my_rig)."""
    match = _LIBCOSIM_LOG.match(Path(path).stem)
    return match["instance"] if match else Path(path).stem


def read_libcosim_logs(folder: Path) -> pd.DataFrame:
    """libcosim's CSV observer output (one file per simulator) as one result table."""
    frames = []
    for path in sorted(Path(folder).glob("*.csv")):
        instance = libcosim_instance(path)
        try:
            frame = read_table(path)
        except TableError as exc:
            raise InputError(str(exc)) from None
        if "Time" not in frame.columns:
            raise InputError(f"{path}: not a libcosim CSV log: no Time column (columns: "
                             f"{', '.join(map(str, frame.columns[:5]))})")
        frame = frame.drop(columns=[c for c in ("StepCount",) if c in frame]).rename(columns={"Time": "time"})
        frames.append(frame.rename(columns={c: f"{instance}.{c}" for c in frame.columns if c != "time"}))
    if not frames:
        raise InputError(f"{folder}: no libcosim CSV files")
    merged = frames[0]
    for frame in frames[1:]:
        merged = merged.merge(frame, on="time", how="outer")
    return merged.sort_values("time").reset_index(drop=True)
