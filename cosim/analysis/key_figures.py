"""The key figures of a result table, in one place. A table is read through its instance roles
(``cosim.analysis.roles``), so a figure names the rig, motor and controller by role, whatever
the instances are called; the measures themselves are ``cosim.analysis.metrics``.

- ``key_figures``: the named figures of a run (``FIGURES``: peak creepage, t90, mean adhesion,
  the estimates' RMS errors), for a sweep's summary table and figure. A figure whose columns
  the table lacks (the rig alone has no speed command, a plain speed loop no estimates) is left
  out, which the summary shows as an empty cell.
- ``phase_lines``: a line per friction phase (peak creepage, creep force, torque), for the run
  summary of ``cosim run`` and ``cosim reference``.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from cosim.analysis import metrics
from cosim.analysis.phase_peaks import MAX_PHASE_LINES, PHASE_COLUMNS, lines_of, merge_phases, phase_peaks_of
from cosim.analysis.roles import read_role_table, role_columns_of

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
    """Every key figure (FIGURES) the columns of ``csv`` allow, read through its roles, in
    recorded units (creepage [1], t90 [s])."""
    frame = read_role_table(csv, COLUMNS)
    header = set(frame.columns)  # the COLUMNS the result has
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
    if 1 < len(peaks) <= MAX_PHASE_LINES:  # (a ramp or table of mu0: the run's peak only)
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


CHUNK_ROWS = 100_000  # rows read at a time: memory does not grow with the run's length


def phase_lines_of_file(csv: Path) -> list[str]:
    """``phase_lines`` of a result CSV, read through its roles, only its phase columns, in chunks;
    [] if it lacks one (the run summary's key figures, when the run did not keep them: ``PhasePeaks``)."""
    if not set(PHASE_COLUMNS) <= role_columns_of(csv):
        return []
    phases: list[list[float]] = []
    for chunk in read_role_table(csv, PHASE_COLUMNS, chunksize=CHUNK_ROWS):
        merge_phases(phases, phase_peaks(chunk))  # (a phase that a chunk boundary split is joined)
    return lines_of(phases)


def phase_peaks(frame: pd.DataFrame) -> list[list[float]]:
    """[t_start, t_end, mu0, peak |creepage|, peak |creep force|, peak |T_e|] per friction phase."""
    return phase_peaks_of(*(frame[c].tolist() for c in PHASE_COLUMNS))


def phase_lines(frame: pd.DataFrame) -> list[str]:
    """One line per friction phase: peak |creepage|, peak creep force, peak |T_e| (one line for
    the whole run where mu0 changes more often than ``MAX_PHASE_LINES`` times: a ramp, a table)."""
    return lines_of(phase_peaks(frame))
