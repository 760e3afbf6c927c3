"""Figures from result tables: a scenario's own figures, study comparisons, `cosim plot`."""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Optional, Sequence

import pandas as pd

from cosim.errors import InputError


def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _label(column: str, spec: dict) -> str:
    factor = spec.get("scale", {}).get(column)
    return f"{column} x {factor:g}" if factor not in (None, 1) else column


#: Friction changes a figure marks; a mu0 that changes more often (a ramp, a table) is not marked
MAX_MARKED_CHANGES = 8


def mark_friction_changes(ax, frame: pd.DataFrame, roles: Optional[Mapping[str, str]] = None) -> None:
    """Dotted lines where the rig's mu0 changes, with its new value (``roles``: the frame's
    {role: instance}; default: the frame is in role names, cosim.analysis.roles)."""
    column = f"{(roles or {}).get('rig', 'rig')}.mu0"
    if column not in frame or "time" not in frame:
        return
    mu0 = frame[column].to_numpy()
    changes = [k for k in range(1, len(mu0)) if mu0[k] != mu0[k - 1]]
    if len(changes) > MAX_MARKED_CHANGES:  # a ramp or a table of mu0: marks would hide the lines
        return
    for k in changes:
        t = frame["time"].iloc[k]
        ax.axvline(t, color="grey", lw=0.8, ls=":")
        ax.annotate(f"mu0 = {mu0[k]:g}", (t, 1), xycoords=("data", "axes fraction"),
                    xytext=(3, -12), textcoords="offset points", fontsize=8, color="grey")


def draw(frames: dict[str, pd.DataFrame], spec: dict, path: Path, roles: Optional[Mapping[str, str]] = None) -> Path:
    """One figure: spec's y columns against x (default time), one line per frame and column;
    ``roles`` ({role: instance}) tell where the rig's friction changes are marked."""
    plt = pyplot()
    ys = spec["y"] if isinstance(spec["y"], list) else [spec["y"]]
    x = spec.get("x", "time")
    scale = spec.get("scale", {})
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    for label, frame in frames.items():
        for y in ys:
            if len(frames) == 1:
                name = _label(y, spec)
            else:
                name = label if len(ys) == 1 else f"{label}: {y}"
            ax.plot(frame[x] * scale.get(x, 1.0), frame[y] * scale.get(y, 1.0), lw=1.0, label=name)
    ax.set_xlabel(spec.get("xlabel", "time [s]" if x == "time" else _label(x, spec)))
    ax.set_ylabel(spec.get("ylabel", ", ".join(_label(y, spec) for y in ys)))
    if "title" in spec:
        ax.set_title(spec["title"])
    if x == "time":
        mark_friction_changes(ax, next(iter(frames.values())), roles)
    if len(frames) > 1 or len(ys) > 1:
        ax.legend(loc="best")
    ax.grid(True, lw=0.3)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot_csv(csv: Path, columns: Sequence[str], out: Path) -> Path:
    """`cosim plot`: the given columns (default all) of a result CSV, one panel each."""
    from cosim.analysis.csvio import TableError, read_result_table

    try:
        frame = read_result_table(csv)
    except TableError as exc:
        raise InputError(str(exc)) from None
    from cosim.problems import did_you_mean

    from cosim.analysis.roles import recorded_roles

    roles = recorded_roles(csv, frame.columns)
    columns = list(columns) or [c for c in frame.columns if c != "time"]
    for c in columns:
        if c not in frame.columns:
            raise InputError(f"{csv}: no column {c!r}{did_you_mean(c, frame.columns)}")
    plt = pyplot()
    fig, axes = plt.subplots(len(columns), 1, sharex=True, squeeze=False,
                             figsize=(9, 1.8 + 1.6 * len(columns)), constrained_layout=True)
    for ax, c in zip(axes[:, 0], columns):
        ax.plot(frame["time"], frame[c], lw=1.0)
        ax.set_ylabel(c, fontsize=8)
        ax.grid(True, lw=0.3)
        mark_friction_changes(ax, frame, roles)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(Path(csv).name)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
