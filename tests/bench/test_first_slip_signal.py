"""bench/first_slip_signal.py finds a low-adhesion slip's onset at the first saturated controller
sample and reads the slip's signal in the motor's speed, (1 - rho)|s|, one sample later."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))

import first_slip_signal as fss  # noqa: E402

H = 2e-4  # the controller's sample: two plant rows of 1e-4 s


def _run(rows=40, slip_from=20, mu0=0.06, creepage_slipping=0.3):
    """A synthetic plant trace: adhering (creepage 1e-4) until slip_from, then saturated; the motor
    ahead of the roller's referred speed by 0.25 rad/s more each row from the slip on; 400 N.m."""
    rig = fss.RigParams()
    to_motor = rig.gear_ratio * rig.R_roller / rig.R_wheel
    time = np.arange(rows) * 1e-4
    slipping = np.arange(rows) >= slip_from
    omega_roller = np.full(rows, 10.0)
    lead = 0.25 * np.maximum(np.arange(rows) - slip_from + 1, 0)
    return pd.DataFrame({"time": time, "rig.creepage": np.where(slipping, creepage_slipping, 1e-4),
                         "rig.mu": np.full(rows, mu0), "rig.mu0": np.full(rows, mu0),
                         "rig.omega_motor": to_motor * omega_roller + lead,
                         "rig.omega_roller": omega_roller, "motor.T_e": np.full(rows, 400.0)}), rig


def test_an_onset_is_the_first_saturated_controller_sample_of_a_spell():
    run, rig = _run(slip_from=21)  # row 21 is between controller samples: the onset is row 22
    oracle = fss.RailCapacity(rig, fss.ContactParams(), fss.OracleParams())
    assert fss.onsets(run, H, 0.06, oracle) == [22]
    assert fss.onsets(run, H, 0.05, oracle) == []  # mu0 above the low phase's: not a low-adhesion slip


def test_the_signal_is_the_inertia_share_of_the_slip_velocity_one_sample_later():
    run, rig = _run(slip_from=20)
    oracle = fss.RailCapacity(rig, fss.ContactParams(), fss.OracleParams())
    [(signal, model, gain, time, spread)] = fss.signals(run, H, 0.06, rig, oracle, J_error=0.1)
    rho = rig.J_eqv / rig.J_total
    assert signal == pytest.approx((1.0 - rho) * 0.75, rel=1e-12)  # row 22, not the onset's row 20
    assert gain == pytest.approx(400.0 * H / rig.J_total, rel=1e-12)  # the momentum speed's rise over a sample
    assert model == pytest.approx(0.1 * gain, rel=1e-12) and time == pytest.approx(20e-4)
    # ten adhering samples at 400 N.m before it: the fit of the gain is finite, its spread above the noise
    assert 1.0 < spread < np.inf


def test_the_best_learnt_prediction_spread_is_the_regressions_prediction_interval():
    # four samples of the impulse 0, 1, 2, 3 (mean 1.5, Sxx 5); a cut at 4: sqrt(1 + 1/4 + 2.5^2 / 5)
    assert fss.learnt_spread(np.array([0.0, 1.0, 2.0, 3.0]), 4.0) == pytest.approx(np.sqrt(1.0 + 0.25 + 1.25))
    # the more torque history (excitation), the nearer the spread is to the new sample's own noise
    long = fss.learnt_spread(np.linspace(0.0, 30.0, 1000), 30.01)
    assert 1.0 < long < 1.01
    assert fss.learnt_spread(np.array([2.0]), 3.0) == np.inf  # one sample fits no gain
    assert fss.learnt_spread(np.full(50, 2.0), 3.0) == np.inf  # no torque: nothing to learn the gain from


def test_a_cut_that_brakes_does_not_bring_a_lag_2_cut_within_the_lag_1_limit():
    """The bound counts a slip hidden at the lag-1 cut as lost when the lag-2 oracle (a cut to 0 N.m)
    fails (a); a cut that brakes with the drive's whole torque for its first sample gains a little
    at lag 2, far from the limit 1.1 x the lag-1 peak (bench/oracle_bound.py --brake)."""
    from oracle_bound import peak_creepage

    lag1 = peak_creepage(0.06, 0.2, 1)
    braking = peak_creepage(0.06, 0.2, 2, brake=1000.0)
    assert braking < peak_creepage(0.06, 0.2, 2)  # the brake reaches the contact
    assert braking > 1.5 * lag1  # 11.16 % against 5.42 %: not within 1.1 x
