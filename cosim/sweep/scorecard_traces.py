"""The traces of a scorecard's failing cases: for each case that fails a criterion, its run with
control against its run without (and the oracle's, with scorecard.oracle), over the whole run and zoomed where it fails: on the peak
creepage at low adhesion if criterion (a) fails, else where the motor speed with control
departs most from the speed without (a slower step, a cut torque); creepage, motor torque
(and the controller's limit), friction (true and estimated) and motor speed (and its
command), as far as the results have these columns."""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from cosim.analysis.roles import read_role_table

#: (panel's label, column with control, column without control or None, extra columns with control)
PANELS = (
    ("creepage [%]", "rig.creepage", "rig.creepage", ()),
    ("T_e [N.m]", "motor.T_e", "motor.T_e", ("controller.T_e_limit",)),
    ("mu0", "rig.mu0", None, ("controller.mu0_est",)),
    ("omega_motor [rad/s]", "rig.omega_motor", "rig.omega_motor", ("controller.omega_ref",)),
)
ZOOM = 0.015  # s either side of the zoom's centre
PIXELS = 1000  # buckets of a panel's line, two points each: more than its 600 pixels (6 in at 100 dpi)
LOW_ADHESION = 0.15  # mu0 at most this: where criterion (a) looks for the peak creepage


def envelope_points(time, values, buckets: int = PIXELS):
    """At most 2 ``buckets`` points that draw as the whole line does at this width: in each of
    ``buckets`` runs of rows, the row of its least and of its largest value, in time order, so a
    one-row spike of a 35,000-row run stays in the figure (a plain stride would drop it). A
    series of fewer rows is returned as it is."""
    time, values = np.asarray(time, dtype=float), np.asarray(values, dtype=float)
    if len(values) <= 2 * buckets:
        return time, values
    edges = np.linspace(0, len(values), buckets + 1).astype(int)
    rows = []
    for a, b in zip(edges[:-1], edges[1:]):
        chunk = values[a:b]
        if np.isnan(chunk).all():
            rows.append(a)
            continue
        rows += sorted({a + int(np.nanargmin(chunk)), a + int(np.nanargmax(chunk))})
    return time[rows], values[rows]


def _read(csv: Path) -> pd.DataFrame | None:
    wanted = {"time"} | {c for _, on, off, extra in PANELS for c in (on, off, *extra) if c}
    try:
        return read_role_table(csv, wanted)
    except (OSError, ValueError):
        return None


def file_name(label: str) -> str:
    """A file name for a case label (its characters outside [A-Za-z0-9._+-] as '_')."""
    return re.sub(r"[^A-Za-z0-9._+-]", "_", label) + ".png"


def _failed(row) -> str:
    """Each failed criterion, its value, its limit and (where it has one) the oracle's value."""
    from cosim.analysis.criteria import CRITERIA

    def text(key, cell):
        criterion = CRITERIA[key]
        oracle = "" if math.isnan(cell.bound) else f"; oracle {criterion.text(cell.bound)}"
        return f"{criterion.label} {criterion.text(cell.value)} (limit {criterion.text(cell.limit)}{oracle})"
    return ", ".join(text(k, c) for k, c in row.cells.items() if c.passed is False)


def _limit_line(ax, row, column: str) -> None:
    """On the creepage panels, criterion (a)'s limit of the case where (a) failed."""
    cell = row.cells.get("low_adhesion_peak_creepage")
    if column == "rig.creepage" and cell is not None and cell.passed is False:
        for sign in (1, -1):
            ax.axhline(sign * 100 * cell.limit, color="tab:red", lw=0.6, ls="-.",
                       label="(a) limit" if sign == 1 else None)


def _centre(row, on: pd.DataFrame, off: pd.DataFrame | None) -> tuple[float, str]:
    """Where to zoom: (time, what is there)."""
    time = on["time"].to_numpy()
    if row.cells.get("low_adhesion_peak_creepage") is not None and \
            row.cells["low_adhesion_peak_creepage"].passed is False:
        creepage = on["rig.creepage"].abs()
        if "rig.mu0" in on:
            creepage = creepage.where(on["rig.mu0"] <= LOW_ADHESION, 0.0)
        return float(time[int(creepage.to_numpy().argmax())]), "the low-adhesion peak creepage"
    if off is not None and "rig.omega_motor" in on and "rig.omega_motor" in off and len(off) == len(on):
        gap = (on["rig.omega_motor"] - off["rig.omega_motor"].to_numpy()).abs().to_numpy()
        return float(time[int(gap.argmax())]), "the largest speed difference with and without control"
    return float(time[int(on["rig.creepage"].abs().to_numpy().argmax())]), "the peak creepage"


def draw_case(row, path: Path) -> Path | None:
    """One failing case's figure at ``path``; None if its runs' results cannot be read."""
    from cosim.analysis.plotting import pyplot

    on = _read(row.pair.on.csv) if row.pair.on else None
    off = _read(row.pair.off.csv) if row.pair.off else None
    oracle = _read(row.pair.oracle.csv) if getattr(row.pair, "oracle", None) else None
    if on is None or "rig.creepage" not in on:
        return None
    centre, what = _centre(row, on, off)
    plt = pyplot()
    fig, axes = plt.subplots(len(PANELS), 2, figsize=(12, 2.1 * len(PANELS)), sharex="col", constrained_layout=True)
    for col, window in enumerate(((-math.inf, math.inf), (centre - ZOOM, centre + ZOOM))):
        for ax, (label, column, off_column, extra) in zip(axes[:, col], PANELS):
            scale = 100.0 if column == "rig.creepage" else 1.0
            for frame, name, style in ((off, "without control", {"color": "0.6"}), (on, "with control", {}),
                                       (oracle, "oracle", {"color": "tab:green", "ls": ":"})):
                wanted = off_column if frame is off or frame is oracle else column
                if frame is None or wanted is None or wanted not in frame:
                    continue
                sel = frame[(frame["time"] >= window[0]) & (frame["time"] <= window[1])]
                ax.plot(*envelope_points(sel["time"], scale * sel[wanted]), lw=0.8, label=f"{wanted} {name}",
                        **style)
                if frame is on:
                    for other in extra:
                        if other in frame:
                            ax.plot(*envelope_points(sel["time"], sel[other]), lw=0.8, ls="--", label=other)
            _limit_line(ax, row, column)
            ax.set_ylabel(label, fontsize=8)
            ax.tick_params(labelsize=7)
            if col == 0:
                ax.legend(fontsize=6, loc="upper left")
        axes[-1, col].set_xlabel("time [s]" + ("" if col == 0 else f" (around {what}, {centre:.4f} s)"), fontsize=8)
    fig.suptitle(f"{row.pair.label}: fails {_failed(row)}", fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def draw_failing_cases(card, folder: Path, only: set | None = None) -> dict[str, Path]:
    """A figure per case of ``card`` that fails a criterion (of those in ``only``, if given), in
    ``folder``: label -> path."""
    drawn = {}
    for row in card.rows:
        if (only is None or row.pair.label in only) and any(cell.passed is False for cell in row.cells.values()):
            path = draw_case(row, Path(folder) / file_name(row.pair.label))
            if path is not None:
                drawn[row.pair.label] = path
    return drawn
