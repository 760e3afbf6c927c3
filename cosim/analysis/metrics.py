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
    # a phase starts at row 0 and at every row whose mu0 differs from the row before's
    starts = [0, *(np.flatnonzero(mu0[1:] != mu0[:-1]) + 1).tolist()]
    ends = [k - 1 for k in starts[1:]] + [len(mu0) - 1]
    return [(float(time[a]), float(time[b]), float(mu0[a])) for a, b in zip(starts, ends)]


def command_steps(frame: pd.DataFrame) -> list[float]:
    """Times at which controller.omega_ref steps.

    A recorded input holds the value of the step that ends at its row, so a new value
    at row k was applied from the row before.
    """
    if "controller.omega_ref" not in frame:
        return []
    w, time = frame["controller.omega_ref"].to_numpy(), frame["time"].to_numpy()
    return [float(time[k]) for k in np.flatnonzero(w[1:] != w[:-1])]  # row k-1 of each new value at k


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


def runs_of(flags: np.ndarray) -> list[tuple[int, int]]:
    """(first, stop) row indices of each run of true ``flags``: rows first to stop - 1."""
    edges = np.diff(np.concatenate(([0], np.asarray(flags, dtype=np.int8), [0])))
    return list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))


def slip_episodes(frame: pd.DataFrame, threshold: float = 0.01) -> list[tuple[float, float]]:
    """(t_start, t_end) of the runs where |creepage| exceeds ``threshold`` (large creepage):
    the times of their first and last rows."""
    t = frame["time"].to_numpy()
    return [(float(t[first]), float(t[stop - 1]))
            for first, stop in runs_of(frame["rig.creepage"].abs().to_numpy() > threshold)]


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


def fastest_roller_t90(step: float, mu0: float, rig) -> float:
    """The physical bound: no drive moves the roller faster than both contacts at mu0 F_N allow
    (eq. 2-3; mu <= mu0, eq. 2-10). ``step``: of the motor speed [rad/s]; ``rig``: anything with
    the rig's R_wheel, gear_ratio, R_roller, F_N and J_roller (a RigParams)."""
    acceleration = 2.0 * rig.R_roller * mu0 * rig.F_N / rig.J_roller
    return 0.9 * abs(step) * rig.R_wheel / (rig.gear_ratio * rig.R_roller) / acceleration


def phase_of(frame: pd.DataFrame, time: float):
    for phase in friction_phases(frame):
        if phase[0] - 1e-9 <= time <= phase[1] + 1e-9:
            return phase
    return None


# ---- robustness criteria (docs/robustness.md) ------------------------------------------
# Each criterion of the robustness campaign is one function of a result table (the criteria
# that compare a run with control against the same case without call it on each); each returns
# the measured value, which the scorecard (cosim/sweep/scorecard.py) compares with the criterion's limit.

def _peak_in_phases(frame: pd.DataFrame, column: str, keep) -> float:
    """Peak |``column``| over the friction phases whose mu0 ``keep(mu0)`` accepts (nan if none)."""
    peaks = [float(in_phase(frame, p)[column].abs().max()) for p in friction_phases(frame) if keep(p[2])]
    return max(peaks) if peaks else math.nan


def low_adhesion_peak_creepage(frame: pd.DataFrame, mu0_low: float = 0.15) -> float:
    """Criterion (a): peak |creepage| over the friction phases with mu0 <= ``mu0_low``
    (nan if the run has none)."""
    return _peak_in_phases(frame, "rig.creepage", lambda mu0: mu0 <= mu0_low)


def _step_rows(t: np.ndarray, step_time: float) -> tuple[int, int]:
    """The row at a speed-command step, and the first row that records the new command (a
    recorded input holds the value of the step that ends at its row: one row after the step)."""
    k0 = int(np.searchsorted(t, step_time - 1e-12))
    return k0, min(k0 + 1, len(t) - 1)


def roller_t90(frame: pd.DataFrame, step_time: float, ratio: float) -> float:
    """Time from the speed-command step at ``step_time`` until the roller has made 90 % of its
    speed change (``ratio``: roller speed per motor speed without slip), the crossing
    interpolated between rows; inf if it never does before the next step or the end."""
    t = frame["time"].to_numpy()
    roller = frame["rig.omega_roller"].to_numpy()
    command = frame["controller.omega_ref"].to_numpy()
    k0, k1 = _step_rows(t, step_time)
    start, target = roller[k0], command[k1] * ratio
    later = [s for s in command_steps(frame) if s > step_time + 1e-12]
    end = int(np.searchsorted(t, later[0] - 1e-12)) + 1 if later else len(t)
    progress = (roller[k0:end] - start) / (target - start)
    reached = np.flatnonzero(progress >= 0.9)
    if not len(reached):
        return math.inf
    k = int(reached[0])
    if k == 0:
        return 0.0
    fraction = (0.9 - progress[k - 1]) / (progress[k] - progress[k - 1])
    return float(t[k0 + k - 1] + fraction * (t[k0 + k] - t[k0 + k - 1]) - step_time)


def fastest_roller_t90_in(frame: pd.DataFrame, step_time: float, rig) -> float:
    """The physical bound on ``roller_t90`` under the run's own friction ``rig.mu0`` (which may
    change during the step): both contacts at mu0 F_N accelerate the roller at most at
    2 R_roller mu0 F_N / J_roller (eq. 2-3; mu <= mu0, eq. 2-10); inf if the run ends first.
    ``rig``: anything with the rig's R_wheel, gear_ratio, R_roller, F_N and J_roller."""
    t = frame["time"].to_numpy()
    command = frame["controller.omega_ref"].to_numpy()
    mu0 = frame["rig.mu0"].to_numpy()
    k0, k1 = _step_rows(t, step_time)
    ratio = rig.R_wheel / (rig.gear_ratio * rig.R_roller)
    needed = 0.9 * abs(command[k1] - command[k0]) * ratio
    # a recorded input holds over the step ending at its row: mu0[k + 1] acts over [t_k, t_k+1]
    gain = 2.0 * rig.R_roller * rig.F_N / rig.J_roller
    made = np.cumsum(gain * mu0[k0 + 1:] * np.diff(t[k0:]))
    k = int(np.searchsorted(made, needed))
    if k >= len(made):
        return math.inf
    before = made[k - 1] if k else 0.0
    return float(t[k0 + k] - step_time + (needed - before) / (gain * mu0[k0 + 1 + k]))


def speed_hold_error(frame: pd.DataFrame) -> float:
    """Criterion (c): the largest |omega_motor - omega_ref| / |omega_ref| at the end of a
    speed-command segment (the last row before each step, and the last row)."""
    t = frame["time"].to_numpy()
    ends = [int(np.searchsorted(t, s - 1e-12)) for s in command_steps(frame)] + [len(t) - 1]
    omega = frame["rig.omega_motor"].to_numpy()
    # the command held over the step ending at row k is the one in force at row k
    command = frame["controller.omega_ref"].to_numpy()
    return float(max(abs(omega[k] - command[k]) / abs(command[k]) for k in ends))


def friction_estimate_at_episode_ends(frame: pd.DataFrame, threshold: float = 0.01) -> float:
    """Criterion (d), first part: the largest |mu0_est - mu0| / mu0 at the last row of a slip
    episode (|creepage| above ``threshold``, ``slip_episodes``); 0 when there is none."""
    index = frame.set_index("time")
    errors = [abs(index.loc[t_end, "controller.mu0_est"] - index.loc[t_end, "rig.mu0"])
              / index.loc[t_end, "rig.mu0"] for _, t_end in slip_episodes(frame, threshold)]
    return float(max(errors, default=0.0))


def friction_estimate_time_below_half(frame: pd.DataFrame) -> float:
    """Criterion (d), second part: the longest time [s] for which mu0_est stays below half the
    true mu0 (0 if it never does). A row's values hold until the next row: a run of rows below
    lasts from its first row to the row after its last, or to the end of the run."""
    t = frame["time"].to_numpy()
    below = frame["controller.mu0_est"].to_numpy() < 0.5 * frame["rig.mu0"].to_numpy()
    return float(max((t[min(stop, len(t) - 1)] - t[first] for first, stop in runs_of(below)), default=0.0))


def ample_adhesion_peak_torque(frame: pd.DataFrame, mu0_ample: float = 0.5) -> float:
    """Criterion (e): peak |T_e| over the friction phases with mu0 >= ``mu0_ample`` (nan if
    the run has none); the scorecard divides the run with control's by the run without's."""
    return _peak_in_phases(frame, "motor.T_e", lambda mu0: mu0 >= mu0_ample)
