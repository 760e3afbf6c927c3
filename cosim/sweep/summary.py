"""The summary of a sweep: a table with a row per case and a figure of a key figure against the values.

``summary.csv`` in the sweep's output folder has, for every case in case order:
``case`` (its id), ``case_name`` (in a sweep of named cases), one column per
varied value of the grid and the random samples, ``status``, ``message``,
``wall_time`` [s], then the key figures of ``cosim.analysis.key_figures`` in recorded units
(empty where a case did not complete or its table lacks the columns). Floats
are written exactly and shortest (``repr``), so 0.1 reads 0.1.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Optional

import pandas as pd

from cosim.analysis.csvio import write_csv_atomically
from cosim.sweep.cases import CASE_NAME
from cosim.sweep.sweep_file import Sweep
from cosim.analysis.key_figures import FIGURES, axis_label, drawing_scale, figure_order, is_figure, unit_of
from cosim.analysis.style import run_style
from cosim.sweep.runner import Outcome

SUMMARY_CSV = "summary.csv"
ORACLE_LAG = "oracle_lag"  # a column of the oracle's cases (scorecard.oracle): its lag, empty for others


def summary_table(sweep: Sweep, outcomes: dict[str, Outcome]) -> pd.DataFrame:
    rows = []
    for case in sweep.cases:
        outcome = outcomes[case.id]
        rows.append({"case": case.id, CASE_NAME: case.name, **case.values, ORACLE_LAG: case.oracle_lag,
                     "status": outcome.status,
                     "message": outcome.message, "wall_time": outcome.wall_time, **outcome.figures})
    frame = pd.DataFrame(rows)
    figures = sorted({*FIGURES, *(c for o in outcomes.values() for c in o.figures)}, key=figure_order)
    named = [CASE_NAME] if sweep.case_names else []
    oracle = [ORACLE_LAG] if any(case.oracle_lag is not None for case in sweep.cases) else []
    return frame.reindex(columns=["case", *named, *sweep.varied, *oracle, "status", "message", "wall_time",
                                  *figures])


def _exact(value):
    """A float as its shortest exact text (write_csv_atomically's %.17g would write 0.1 as
    0.10000000000000001), a missing one as an empty cell."""
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    return value


def write_exact_csv(frame: pd.DataFrame, path: Path) -> Path:
    """``frame`` to ``path`` atomically, floats exact and shortest, missing values empty."""
    return write_csv_atomically(frame.astype(object).apply(lambda column: column.map(_exact)), Path(path))


def write_summary(frame: pd.DataFrame, folder: Path) -> Path:
    return write_exact_csv(frame, Path(folder) / SUMMARY_CSV)


def format_table(frame: pd.DataFrame) -> str:
    """The table for a terminal: no message column, no all-empty figure column, every figure in
    the unit the figure draws it in and named with it ('peak_creepage [%]', 'wall_time [s]'),
    4 significant digits."""
    shown = frame.drop(columns=["message"])
    empty = [c for c in shown.columns if c not in ("case", "status") and shown[c].isna().all()]
    shown = shown.drop(columns=empty)
    figures = [c for c in shown.columns if is_figure(c)]
    for name in figures:
        shown[name] = shown[name] * drawing_scale(name)
    shown = shown.rename(columns={**{c: f"{c} [{unit_of(c)}]" for c in figures}, "wall_time": "wall_time [s]"})
    return shown.to_string(index=False, na_rep="-", float_format=lambda v: f"{v:.4g}")


def _x_label(sweep: Sweep, name: str) -> str:
    if name == CASE_NAME:
        return "case"
    unit = sweep.varied[name].unit
    return f"{name} [{unit}]" if unit else name


def draw_figure(sweep: Sweep, frame: pd.DataFrame) -> Optional[Path]:
    """``figure.y`` against ``figure.x``, a line per value of ``figure.group``; None if no case has y."""
    from cosim.analysis.plotting import pyplot

    spec = sweep.figure
    x, y, group = spec["x"], spec["y"], spec["group"]
    points = frame[frame[y].notna()] if y in frame else frame.iloc[:0]
    if points.empty:
        return None
    # several cases at one (group, x) (a third varied value, or random samples), or named cases
    # along x: points, no lines
    keys = [group, x] if group else [x]
    named = x == CASE_NAME
    style = "-" if not named and not points.duplicated(subset=keys).any() else "none"
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(max(8, 0.3 * points[x].nunique()) if named else 8, 4.5),
                           constrained_layout=True)
    by_oracle = points[ORACLE_LAG].notna() if ORACLE_LAG in points else pd.Series(False, index=points.index)
    series = [(f"{group} = {value}", part) for value, part in points[~by_oracle].groupby(group, sort=True)] \
        if group else [(None, points[~by_oracle])]
    if by_oracle.any():
        series += [(f"oracle (lag {lag:g})", part) for lag, part in points[by_oracle].groupby(ORACLE_LAG)]
    for k, (label, part) in enumerate(series):
        part = part if named else part.sort_values(x)  # named cases in file order
        # each kind of run its own colour, line and marker (cosim.analysis.style): two series of the
        # same values (sweep-mu0 today, docs/sweeps.md) stay two, a ring around a point
        look = run_style(label or "", k, markers=True)
        if style == "none":
            look["linestyle"] = "none"
        ax.plot(part[x], part[y] * drawing_scale(y), label=label, **look)
    if named:
        ax.tick_params(axis="x", labelrotation=90)
    ax.set_xlabel(_x_label(sweep, x))
    ax.set_ylabel(axis_label(y))
    against = "case" if named else x
    ax.set_title(spec["title"] or f"{sweep.name}: {axis_label(y).rsplit(' [', 1)[0]} against {against}")
    if group or by_oracle.any():
        ax.legend(loc="best")
    ax.grid(True, lw=0.3)
    path = Path(spec["file"])
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
