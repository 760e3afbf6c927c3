"""Figures from result tables: a scenario's own figures, study comparisons, `cosim plot`."""
from __future__ import annotations

import json
import textwrap
from pathlib import Path
from typing import Mapping, Optional, Sequence

import pandas as pd

from cosim.analysis.style import run_style, variable_label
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
    span = float(frame["time"].iloc[-1] - frame["time"].iloc[0]) or 1.0
    last, level = None, 0
    for k in changes:
        t = frame["time"].iloc[k]
        # a label within a twelfth of the axis of the one before goes a line lower (line speed's
        # 4 s and 4.5 s on a 20 s axis overlapped)
        level = level + 1 if last is not None and t - last < span / 12 else 0
        last = t
        ax.axvline(t, color="grey", lw=0.8, ls=":")
        ax.annotate(f"mu0 = {mu0[k]:g}", (t, 1), xycoords=("data", "axes fraction"),
                    xytext=(3, -12 - 11 * level), textcoords="offset points", fontsize=8, color="grey")


def draw(frames: dict[str, pd.DataFrame], spec: dict, path: Path, roles: Optional[Mapping[str, str]] = None) -> Path:
    """One figure: spec's y columns against x (default time), one line per frame and column;
    ``roles`` ({role: instance}) tell where the rig's friction changes are marked. With
    ``zooms`` ([t0, t1] windows [s]) the whole run is an overview, the windows shaded on it, and
    each window a panel of its own below (against time, in ms after t0)."""
    plt = pyplot()
    zooms = spec.get("zooms", [])
    fig = plt.figure(figsize=(10, 7.5) if zooms else (9, 4.5), constrained_layout=True)
    grid = fig.add_gridspec(2 if zooms else 1, max(len(zooms), 1), height_ratios=[1.3, 1] if zooms else None)
    overview = fig.add_subplot(grid[0, :])
    _lines(overview, frames, spec)
    x = spec.get("x", "time")
    overview.set_xlabel(spec.get("xlabel", "time [s]" if x == "time" else _label(x, spec)))
    if "title" in spec:
        overview.set_title(spec["title"])
    if x == "time":
        mark_friction_changes(overview, next(iter(frames.values())), roles)
    for k, (t0, t1) in enumerate(zooms):
        if x == "time":
            overview.axvspan(t0, t1, color="grey", alpha=0.15, lw=0)
        ax = fig.add_subplot(grid[1, k])
        _lines(ax, {label: f[(f["time"] >= t0) & (f["time"] <= t1)] for label, f in frames.items()}, spec,
               t0 if x == "time" else None)
        ax.set_xlabel(f"time after {t0:g} s [ms]" if x == "time" else overview.get_xlabel())
        ax.set_title(f"zoom: {t0:g} to {t1:g} s", fontsize=9)
    if len(frames) > 1 or isinstance(spec["y"], list) and len(spec["y"]) > 1:
        overview.legend(loc="best", fontsize=8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def zoom_problems(spec: dict) -> list[str]:
    """What is wrong with a figure's ``zooms``: a window whose end is not after its start."""
    return [f"zooms[{k}]: [{t0!r}, {t1!r}]: the window's end must be after its start"
            for k, (t0, t1) in enumerate(spec.get("zooms", [])) if not t1 > t0]


def _lines(ax, frames: dict[str, pd.DataFrame], spec: dict, t0: Optional[float] = None) -> None:
    """Each frame's y columns against x on ``ax`` (against ms after ``t0`` if given)."""
    ys = spec["y"] if isinstance(spec["y"], list) else [spec["y"]]
    x, scale = spec.get("x", "time"), spec.get("scale", {})
    for k, (label, frame) in enumerate(frames.items()):
        for y in ys:
            if len(frames) == 1:
                name = _label(y, spec)
            else:
                name = label if len(ys) == 1 else f"{label}: {y}"
            # a run's kind its one colour and line (cosim.analysis.style), several columns of one run the cycle's
            style = run_style(label, k) if len(frames) > 1 and len(ys) == 1 else {"lw": 1.0}
            along = 1000 * (frame["time"] - t0) if t0 is not None else frame[x] * scale.get(x, 1.0)
            ax.plot(along, frame[y] * scale.get(y, 1.0), label=name, **style)
    ax.set_ylabel(spec.get("ylabel", ", ".join(_label(y, spec) for y in ys)))
    ax.grid(True, lw=0.3)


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
    declared = declared_variables(csv)
    plt = pyplot()
    fig, axes = plt.subplots(len(columns), 1, sharex=True, squeeze=False,
                             figsize=(9, 1.8 + 1.6 * len(columns)), constrained_layout=True)
    for ax, c in zip(axes[:, 0], columns):
        variable = declared.get(c)
        label, factor = variable_label(variable.description, variable.unit, c) if variable else (c, 1.0)
        ax.plot(frame["time"], factor * frame[c], lw=1.0)
        ax.set_title(c, fontsize=8, loc="left")
        ax.set_ylabel(textwrap.fill(label, 28), fontsize=8)
        ax.grid(True, lw=0.3)
        mark_friction_changes(ax, frame, roles)
    axes[-1, 0].set_xlabel("time [s]")
    fig.suptitle(Path(csv).name)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def declared_variables(csv: Path) -> dict:
    """{column: the Variable its FMU declares} of a result's columns, from the FMUs its metadata
    names (none if it has none, or they are gone)."""
    from cosim.analysis.csvio import metadata_path
    from cosim.fmu.fmu_info import variables_of

    try:
        fmus = json.loads(metadata_path(Path(csv)).read_text()).get("fmus") or {}
    except (OSError, ValueError, AttributeError):
        return {}
    from fmpy import read_model_description

    declared = {}
    for name, spec in fmus.items():
        try:
            variables = variables_of(read_model_description(str(spec["path"])))
        except Exception:  # a moved or broken FMU: that instance's columns keep their names
            continue
        declared.update({f"{name}.{v}": variable for v, variable in variables.items()})
    return declared
