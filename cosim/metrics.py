"""Key figures of a result table: friction phases, slip episodes, estimation errors,
step responses and used adhesion. Column names are the paper scenario's
(``rig.*``, ``motor.*``, ``controller.*``); a figure whose columns are missing is
not computed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd


def friction_phases(frame: pd.DataFrame) -> list[tuple[float, float, float]]:
    """(t_start, t_end, mu0) for each run of constant rig.mu0 (the whole run without it)."""
    time = frame["time"].to_numpy()
    if "rig.mu0" not in frame:
        return [(float(time[0]), float(time[-1]), float("nan"))]
    mu0 = frame["rig.mu0"].to_numpy()
    phases, start = [], 0
    for k in range(1, len(mu0) + 1):
        if k == len(mu0) or mu0[k] != mu0[start]:
            phases.append((float(time[start]), float(time[k - 1]), float(mu0[start])))
            start = k
    return phases


def command_steps(frame: pd.DataFrame) -> list[float]:
    """Times at which controller.omega_ref steps.

    A recorded input holds the value of the step that ends at its row, so a new value
    at row k was applied from the row before.
    """
    if "controller.omega_ref" not in frame:
        return []
    w = frame["controller.omega_ref"].to_numpy()
    return [float(frame["time"].iloc[k - 1]) for k in range(1, len(w)) if w[k] != w[k - 1]]


def in_phase(frame: pd.DataFrame, phase) -> pd.DataFrame:
    t0, t1, _ = phase
    return frame[(frame["time"] >= t0) & (frame["time"] <= t1)]


def peak_creepage(frame: pd.DataFrame) -> list[tuple[float, float]]:
    """(mu0, peak |creepage|) per friction phase."""
    return [(p[2], float(in_phase(frame, p)["rig.creepage"].abs().max())) for p in friction_phases(frame)]


def outside_transients(frame: pd.DataFrame, window: float = 0.02) -> np.ndarray:
    """Rows not within ``window`` seconds after a speed-command step."""
    t = frame["time"].to_numpy()
    keep = np.ones(len(t), bool)
    for s in command_steps(frame):
        keep &= ~((t >= s - 1e-12) & (t < s + window))
    return keep


@dataclass(frozen=True)
class EstimationErrors:
    torque_rms: float  # [N.m]
    torque_peak: float  # peak |T_e| [N.m]
    creepage_rms: float  # [1]
    creep_force_rms: float  # [N]

    @property
    def torque_rms_share(self) -> float:
        return self.torque_rms / self.torque_peak


def estimation_errors(frame: pd.DataFrame, window: float = 0.02) -> EstimationErrors:
    """RMS errors of the estimates outside the ``window`` after each speed-command step."""
    keep = outside_transients(frame, window)

    def rms(estimate, truth):
        e = (frame[estimate] - frame[truth]).to_numpy()[keep]
        return float(np.sqrt(np.mean(e * e)))

    return EstimationErrors(rms("controller.T_e_est", "motor.T_e"), float(frame["motor.T_e"].abs().max()),
                            rms("controller.creepage_est", "rig.creepage"),
                            rms("controller.creep_force_est", "rig.creep_force"))


def slip_episodes(frame: pd.DataFrame, threshold: float = 0.01) -> list[tuple[float, float]]:
    """(t_start, t_end) of the runs where |creepage| exceeds ``threshold`` (large creepage)."""
    big = frame["rig.creepage"].abs().to_numpy() > threshold
    t = frame["time"].to_numpy()
    episodes, start = [], None
    for k, flag in enumerate(big):
        if flag and start is None:
            start = k
        if not flag and start is not None:
            episodes.append((float(t[start]), float(t[k - 1])))
            start = None
    if start is not None:
        episodes.append((float(t[start]), float(t[-1])))
    return episodes


def mu_at_episode_ends(frame: pd.DataFrame, threshold: float = 0.01) -> list[tuple[float, float, float, float]]:
    """(t_end, mu0, true mu, estimated mu) at the last row of each large-creepage episode."""
    rows = []
    index = frame.set_index("time")
    for _, t_end in slip_episodes(frame, threshold):
        r = index.loc[t_end]
        rows.append((t_end, float(r["rig.mu0"]), float(r["rig.mu"]), float(r["controller.mu_est"])))
    return rows


@dataclass(frozen=True)
class StepResponse:
    step_time: float
    t90: float  # time from the step until the roller has made 90 % of its speed change [s]
    mean_adhesion: float  # mean |used adhesion| from the step to t90 [1]
    peak_creepage: float  # within 50 ms of the step [1]


def roller_step_response(frame: pd.DataFrame, step_time: float) -> StepResponse:
    """How the roller follows the speed step at ``step_time``."""
    rig = 0.1 / (3.0 * 0.2)  # roller speed per motor speed without slip (paper's rig)
    t = frame["time"].to_numpy()
    roller = frame["rig.omega_roller"].to_numpy()
    command = frame["controller.omega_ref"].to_numpy()
    k0 = int(np.searchsorted(t, step_time - 1e-12))
    # a recorded input holds the value of the step that ends at its row: the new command shows
    # one row after the step
    start, target = roller[k0], command[min(k0 + 1, len(t) - 1)] * rig
    progress = (roller[k0:] - start) / (target - start)
    k90 = k0 + int(np.argmax(progress >= 0.9))
    window = slice(k0, max(k90, k0 + 1))
    near = (t >= step_time) & (t < step_time + 0.05)
    return StepResponse(step_time, float(t[k90] - step_time),
                        float(np.abs(frame["rig.adhesion"].to_numpy()[window]).mean()),
                        float(np.abs(frame["rig.creepage"].to_numpy()[near]).max()))


def fastest_roller_t90(step: float, mu0: float, F_N: float = 5000.0, R_roller: float = 0.2,
                       J_roller: float = 0.895, ratio: float = 0.1 / 0.6) -> float:
    """The physical bound: no drive moves the roller faster than both contacts at mu0 F_N allow."""
    acceleration = 2.0 * R_roller * mu0 * F_N / J_roller
    return 0.9 * abs(step) * ratio / acceleration


def phase_of(frame: pd.DataFrame, time: float):
    for phase in friction_phases(frame):
        if phase[0] - 1e-9 <= time <= phase[1] + 1e-9:
            return phase
    return None


def fmt_percent(value: float) -> str:
    return "n/a" if value is None or math.isnan(value) else f"{100 * value:.2f} %"
