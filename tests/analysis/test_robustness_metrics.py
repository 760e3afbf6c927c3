"""The robustness criteria of cosim.analysis.metrics on small synthetic tables whose answer is known by
construction: a roller ramp with a known t90, the physical bound under changing friction, a
speed error at the end of a segment, an estimate below half for exactly 30 ms, known peaks."""
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from cosim.analysis import metrics

DT = 1e-3
RIG = SimpleNamespace(R_wheel=0.1, gear_ratio=3.0, R_roller=0.2, F_N=5000.0, J_roller=0.895)
RATIO = 0.1 / (3.0 * 0.2)  # roller speed per motor speed without slip


def _time(n=101):
    return np.round(np.arange(n) * DT, 9)


def _command(t, steps):
    """A recorded speed command: the value of each step shows from the row after its time."""
    command = np.full(len(t), steps[0][1])
    for time, value in steps[1:]:
        command[t > time + 1e-12] = value
    return command


def _ramp_frame(step=0.02, rise=0.02, before=6.0, after=12.0, n=101):
    """The roller at before * RATIO until ``step``, then a straight ramp to after * RATIO over ``rise``."""
    t = _time(n)
    share = np.clip((t - step) / rise, 0.0, 1.0)
    return pd.DataFrame({"time": t, "controller.omega_ref": _command(t, [(0.0, before), (step, after)]),
                         "rig.omega_roller": RATIO * (before + share * (after - before))})


def test_command_steps_and_the_roller_t90_of_a_known_ramp():
    frame = _ramp_frame()
    assert metrics.command_steps(frame) == [pytest.approx(0.02)]
    assert metrics.roller_t90(frame, 0.02, RATIO) == pytest.approx(0.9 * 0.02, abs=1e-12)


def test_the_roller_t90_crossing_is_interpolated_between_rows():
    frame = _ramp_frame(rise=0.0125)  # 90 % at 11.25 ms: between the rows at 11 and 12 ms
    assert metrics.roller_t90(frame, 0.02, RATIO) == pytest.approx(0.01125, abs=1e-12)


def test_a_roller_that_does_not_make_90_percent_before_the_next_step_has_an_infinite_t90():
    frame = _ramp_frame(rise=0.05)  # would reach 90 % at 45 ms after the step; the next step is at 40 ms
    t = frame["time"].to_numpy()
    frame["controller.omega_ref"] = _command(t, [(0.0, 6.0), (0.02, 12.0), (0.06, 6.0)])
    assert math.isinf(metrics.roller_t90(frame, 0.02, RATIO))
    assert math.isinf(metrics.roller_t90(_ramp_frame(rise=1.0), 0.02, RATIO))  # nor before the end


def test_the_physical_bound_under_constant_friction_is_the_closed_form():
    frame = _ramp_frame().assign(**{"rig.mu0": 0.06})
    expected = metrics.fastest_roller_t90(6.0, 0.06, RIG)
    assert metrics.fastest_roller_t90_in(frame, 0.02, RIG) == pytest.approx(expected, rel=1e-9)


def test_the_physical_bound_integrates_friction_that_changes_during_the_step():
    frame = _ramp_frame()
    t = frame["time"].to_numpy()
    frame["rig.mu0"] = _command(t, [(0.0, 0.06), (0.022, 0.03)])  # halves 2 ms after the step
    gain = 2 * RIG.R_roller * RIG.F_N / RIG.J_roller
    needed = 0.9 * 6.0 * RATIO
    expected = 0.002 + (needed - gain * 0.06 * 0.002) / (gain * 0.03)
    assert metrics.fastest_roller_t90_in(frame, 0.02, RIG) == pytest.approx(expected, rel=1e-9)
    frame["rig.mu0"] = 1e-6  # the run ends first
    assert math.isinf(metrics.fastest_roller_t90_in(frame, 0.02, RIG))


def test_the_speed_hold_error_is_read_at_the_end_of_each_segment():
    t = _time()
    command = _command(t, [(0.0, 10.0), (0.05, 20.0)])
    motor = command.copy()
    motor[50] = 10.0 * 1.004  # the end of the first segment: 0.4 % off
    motor[60] = 40.0  # within a segment: not read
    motor[-1] = 20.0 * (1 - 0.007)  # the end of the run: 0.7 % off
    frame = pd.DataFrame({"time": t, "controller.omega_ref": command, "rig.omega_motor": motor})
    assert metrics.speed_hold_error(frame) == pytest.approx(0.007)


def _estimate_frame(below_rows, mu0=0.06):
    t = _time()
    estimate = np.full(len(t), mu0)
    estimate[below_rows] = 0.4 * mu0
    return pd.DataFrame({"time": t, "rig.mu0": mu0, "controller.mu0_est": estimate})


def test_an_estimate_below_half_for_30_rows_of_1_ms_is_30_ms():
    assert metrics.friction_estimate_time_below_half(_estimate_frame(slice(10, 40))) == pytest.approx(0.030)
    # the longest of two runs, and a run that lasts until the end of the run
    assert metrics.friction_estimate_time_below_half(_estimate_frame([5, 6, 50, 51, 52])) == pytest.approx(0.003)
    assert metrics.friction_estimate_time_below_half(_estimate_frame(slice(80, None))) == pytest.approx(0.020)
    assert metrics.friction_estimate_time_below_half(_estimate_frame([])) == 0.0


def test_the_friction_estimate_is_read_at_the_last_row_of_each_slip_episode():
    frame = _estimate_frame([])
    creepage = np.zeros(len(frame))
    creepage[10:20] = -0.05  # an episode: rows 10 to 19
    creepage[60:70] = 0.02  # another
    creepage[80] = 0.01  # at the threshold: not slip
    estimate = frame["controller.mu0_est"].to_numpy().copy()
    estimate[19], estimate[69], estimate[30] = 0.06 * 0.9, 0.06 * 1.05, 0.0
    frame = frame.assign(**{"rig.creepage": creepage, "controller.mu0_est": estimate})
    assert metrics.slip_episodes(frame) == [(pytest.approx(0.010), pytest.approx(0.019)),
                                            (pytest.approx(0.060), pytest.approx(0.069))]
    assert metrics.friction_estimate_at_episode_ends(frame) == pytest.approx(0.1)
    assert metrics.friction_estimate_at_episode_ends(frame, threshold=0.03) == pytest.approx(0.1)
    assert metrics.friction_estimate_at_episode_ends(frame.assign(**{"rig.creepage": 0.0})) == 0.0


def _phases_frame():
    """Three friction phases of 1/3 s each: (mu0, peak |creepage|, peak |T_e|) known."""
    t = np.round(np.arange(300) * DT, 9)
    mu0 = np.repeat([0.55, 0.06, 0.15], 100)
    creepage = np.repeat([0.01, 0.02, 0.03], 100)
    torque = np.repeat([300.0, 100.0, 150.0], 100)
    creepage[[50, 150, 250]] = [-0.2, -0.05, 0.07]
    torque[[40, 140]] = [-420.0, 900.0]
    return pd.DataFrame({"time": t, "rig.mu0": mu0, "rig.creepage": creepage, "motor.T_e": torque})


def test_the_low_adhesion_peak_creepage_is_the_largest_over_the_low_phases():
    frame = _phases_frame()
    assert metrics.low_adhesion_peak_creepage(frame) == pytest.approx(0.07)
    assert metrics.low_adhesion_peak_creepage(frame, mu0_low=0.1) == pytest.approx(0.05)
    assert math.isnan(metrics.low_adhesion_peak_creepage(frame, mu0_low=0.01))


def test_the_ample_adhesion_peak_torque_is_the_largest_over_the_ample_phases():
    frame = _phases_frame()
    assert metrics.ample_adhesion_peak_torque(frame) == pytest.approx(420.0)
    assert math.isnan(metrics.ample_adhesion_peak_torque(frame, mu0_ample=0.6))


def test_runs_of_gives_first_and_stop_rows():
    assert metrics.runs_of(np.array([True, True, False, True, False, False, True])) == [(0, 2), (3, 4), (6, 7)]
    assert metrics.runs_of(np.zeros(3, bool)) == []
