"""The key figures of one case's result table, for the sweep summary.

Each figure is computed with ``cosim.analysis.metrics`` from the columns it needs; a figure
whose columns the table lacks (the rig alone has no speed command, a plain speed
loop no estimates) is left out, which the summary shows as an empty cell.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from cosim.analysis import metrics

#: name -> (axis label, unit as drawn, factor from the recorded unit to the drawn one)
FIGURES = {
    "peak_creepage": ("peak |creepage|", "%", 100.0),
    "t90": ("roller t90 after the first speed-command step", "ms", 1000.0),
    "mean_adhesion": ("mean used adhesion during accelerations", "1", 1.0),
    "torque_est_rms": ("RMS error of the torque estimate", "N.m", 1.0),
    "creepage_est_rms": ("RMS error of the creepage estimate", "%", 100.0),
    "creep_force_est_rms": ("RMS error of the creep-force estimate", "N", 1.0),
}
#: peak |creepage| of friction phase k (1, 2, ...), when the run has more than one phase
PHASE_FIGURE = "peak_creepage_phase{}"
_PHASE_PATTERN = re.compile(r"^peak_creepage_phase([1-9][0-9]*)$")

_CREEPAGE = {"time", "rig.creepage"}
_STEP_RESPONSE = {"time", "controller.omega_ref", "rig.omega_roller", "rig.adhesion", "rig.creepage"}
_ESTIMATES = {"time", "controller.T_e_est", "motor.T_e", "controller.creepage_est", "rig.creepage",
              "controller.creep_force_est", "rig.creep_force"}
COLUMNS = sorted(_CREEPAGE | _STEP_RESPONSE | _ESTIMATES | {"rig.mu0"})


def is_figure(name: str) -> bool:
    return name in FIGURES or _PHASE_PATTERN.match(name) is not None


def _entry(name: str) -> tuple[str, str, float]:
    """FIGURES' (label, unit, scale) of a figure; a phase figure has peak_creepage's."""
    return FIGURES["peak_creepage" if _PHASE_PATTERN.match(name) else name]


def axis_label(name: str) -> str:
    """'peak |creepage| [%]', and for a phase figure 'peak |creepage|, friction phase 2 [%]'."""
    phase = _PHASE_PATTERN.match(name)
    label, unit, _ = _entry(name)
    return f"{label}{f', friction phase {phase.group(1)}' if phase else ''} [{unit}]"


def unit_of(name: str) -> str:
    """The unit a figure is drawn and tabulated in ('%', 'ms', 'N.m', '1')."""
    return _entry(name)[1]


def drawing_scale(name: str) -> float:
    return _entry(name)[2]


def figure_order(name: str) -> tuple[int, int]:
    """Sort key for summary columns: the FIGURES order, then the phases in order."""
    phase = _PHASE_PATTERN.match(name)
    return (len(FIGURES), int(phase.group(1))) if phase else (list(FIGURES).index(name), 0)


def key_figures(csv: Path) -> dict[str, float]:
    """Every key figure the columns of ``csv`` allow, in recorded units (creepage [1], t90 [s])."""
    header = set(pd.read_csv(csv, nrows=0).columns)
    frame = pd.read_csv(csv, usecols=[c for c in COLUMNS if c in header])
    figures = {}
    if _CREEPAGE <= header:
        figures.update(_peak_creepage(frame))
    if _STEP_RESPONSE <= header and metrics.command_steps(frame):
        figures.update(_step_responses(frame))
    if _ESTIMATES <= header:
        errors = metrics.estimation_errors(frame)
        figures.update(torque_est_rms=errors.torque_rms, creepage_est_rms=errors.creepage_rms,
                       creep_force_est_rms=errors.creep_force_rms)
    return {name: value for name, value in figures.items() if math.isfinite(value)}


def _peak_creepage(frame: pd.DataFrame) -> dict[str, float]:
    peaks = [peak for _, peak in metrics.peak_creepage(frame)]
    figures = {"peak_creepage": max(peaks)}
    if len(peaks) > 1:
        figures.update({PHASE_FIGURE.format(k): peak for k, peak in enumerate(peaks, start=1)})
    return figures


def _step_responses(frame: pd.DataFrame) -> dict[str, float]:
    """t90 of the first speed-command step; mean |adhesion| over the accelerations that reached 90 %."""
    responses = [metrics.roller_step_response(frame, step) for step in metrics.command_steps(frame)]
    reached = [r for r in responses if _reached_90(frame, r)]
    figures = {"t90": responses[0].t90 if _reached_90(frame, responses[0]) else math.nan}
    if reached:
        figures["mean_adhesion"] = float(np.mean([r.mean_adhesion for r in reached]))
    return figures


def _reached_90(frame: pd.DataFrame, response: metrics.StepResponse) -> bool:
    """Whether the roller made 90 % of its speed change: when it never does,
    ``metrics.roller_step_response`` reports the step's own row as t90."""
    time = frame["time"].to_numpy()
    first = time[min(int(np.searchsorted(time, response.step_time - 1e-12)), len(time) - 1)]
    return response.t90 > first - response.step_time
