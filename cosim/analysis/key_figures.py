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
from cosim.analysis.metrics import friction_phases, in_phase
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


#: The columns ``phase_lines`` reads (role names)
PHASE_COLUMNS = ("time", "rig.mu0", "rig.creepage", "rig.creep_force", "motor.T_e")


CHUNK_ROWS = 100_000  # rows read at a time: memory does not grow with the run's length


def phase_lines_of_file(csv: Path) -> list[str]:
    """``phase_lines`` of a result CSV, read through its roles, only its phase columns, in chunks;
    [] if it lacks one (the run summary's key figures)."""
    if not set(PHASE_COLUMNS) <= role_columns_of(csv):
        return []
    phases: list[list[float]] = []
    for chunk in read_role_table(csv, PHASE_COLUMNS, chunksize=CHUNK_ROWS):
        for phase in phase_peaks(chunk):
            if phases and phases[-1][2] == phase[2]:  # a phase that a chunk boundary split
                last = phases[-1]
                last[1] = phase[1]
                last[3:] = [max(a, b) for a, b in zip(last[3:], phase[3:])]
            else:
                phases.append(phase)
    return _lines(phases)


def phase_peaks(frame: pd.DataFrame) -> list[list[float]]:
    """[t_start, t_end, mu0, peak |creepage|, peak |creep force|, peak |T_e|] per friction phase."""
    peaks = []
    for phase in friction_phases(frame):
        part = in_phase(frame, phase)
        peaks.append([*phase, float(part["rig.creepage"].abs().max()),
                      float(part["rig.creep_force"].abs().max()), float(part["motor.T_e"].abs().max())])
    return peaks


def phase_lines(frame: pd.DataFrame) -> list[str]:
    """One line per friction phase: peak |creepage|, peak creep force, peak |T_e| (one line for
    the whole run where mu0 changes more often than ``MAX_PHASE_LINES`` times: a ramp, a table)."""
    return _lines(phase_peaks(frame))


#: Friction phases a summary lists one by one; a run with more (mu0 a ramp or a table) gets one line
MAX_PHASE_LINES = 8


def _lines(phases: list[list[float]]) -> list[str]:
    if len(phases) <= MAX_PHASE_LINES:
        return [_line(*phase) for phase in phases]
    low, high = min(p[2] for p in phases), max(p[2] for p in phases)
    peaks = [max(p[k] for p in phases) for k in (3, 4, 5)]
    return [f"mu0 varying, {len(phases)} values from {low:.3g} to {high:.3g} ({phases[0][0]:.3g}-{phases[-1][1]:.3g} s): "
            f"peak |creepage| {100 * peaks[0]:.2f} %, peak creep force {peaks[1]:.0f} N, peak |T_e| {peaks[2]:.0f} N.m"]


def _line(t0: float, t1: float, mu0: float, creepage: float, force: float, torque: float) -> str:
    return (f"mu0 = {mu0:.3g} ({t0:.3g}-{t1:.3g} s): peak |creepage| {100 * creepage:.2f} %, "
            f"peak creep force {force:.0f} N, peak |T_e| {torque:.0f} N.m")
