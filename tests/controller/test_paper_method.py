"""The paper's published algorithm (``method = 0``: ``estimator``, ``readhesion``) in-process, each
safeguard on its own with a synthetic signal: the limit of eq. 4-1 and 4-2 and its safety net,
the torque trim's anti-windup and ramp, the EKF's friction gate and its innovation adaptation
(docs/estimator.md, "The paper's method")."""
import math

import numpy as np
import pytest

from traction_physics.estimator import ExtendedKalmanFilter, EkfTuning
from traction_physics.parameters import ContactParams, MachineParams, RigParams
from traction_physics.polach import TABLE1, CreepLaw, FrictionInterpolation, optimum_creepage
from traction_physics.readhesion import ReadhesionParams, TorqueLimit, TorqueTrim

M, R, C = MachineParams(), RigParams(), ContactParams()


def limit():
    return TorqueLimit(R, C, ReadhesionParams())


def test_gamma_opt_is_table_1s_optimum_at_10_m_s_at_each_condition_and_linear_between():
    lim = limit()
    for cond in TABLE1.values():
        assert lim.gamma_opt(cond.mu0) == pytest.approx(optimum_creepage(cond, C, R.F_N, 10.0)[0])
    (m0, g0), (m1, g1) = list(zip(lim.mu0_points, lim.gamma_points))[:2]
    assert lim.gamma_opt(0.5 * (m0 + m1)) == pytest.approx(0.5 * (g0 + g1))


def test_the_limit_is_eq_4_1_of_the_optimum_force_of_eq_4_2():
    lim = limit()
    mu0, mu = 0.06, 0.055
    T, F_opt, gamma = lim.limit(mu, mu0)
    assert F_opt == pytest.approx(CreepLaw(C, R.F_N).optimum_force(FrictionInterpolation(TABLE1)(mu0), mu, gamma))
    torque_per_force = 2.0 * (R.R_wheel / R.gear_ratio + R.J_eqv * R.gear_ratio * R.R_roller**2
                              / (R.R_wheel * R.J_roller))
    assert T == pytest.approx(torque_per_force * F_opt)


def test_beyond_gamma_opt_the_limit_holds_at_the_force_the_rail_gives_whatever_mu0_says():
    lim = limit()
    T_free, F_opt, gamma = lim.limit(0.3, 0.3)
    T_net, F, _ = lim.limit(0.3, 0.3, creepage=-2 * gamma, creep_force=0.2 * F_opt)
    assert F == pytest.approx(0.2 * F_opt) and T_net == pytest.approx(0.2 * T_free)
    assert lim.limit(0.3, 0.3, creepage=-0.5 * gamma, creep_force=0.2 * F_opt)[0] == pytest.approx(T_free)


def test_the_trim_integrates_only_inside_the_limit():
    trim = TorqueTrim(ReadhesionParams(torque_ki=20.0))
    for _ in range(100):  # the command at the limit, the estimate below: the integrator must not wind up
        assert trim.sample(500.0, 400.0, 100.0) == 100.0
    assert trim.integ == 0.0
    trim.sample(50.0, 40.0, 100.0)
    assert trim.integ == pytest.approx(20.0 * 1e-4 * 10.0)


def test_the_trim_ramps_a_rising_magnitude_and_lets_it_fall_at_once():
    trim = TorqueTrim(ReadhesionParams(torque_ki=0.0, torque_rate=1e5))  # 10 N.m a sample
    assert [trim.sample(300.0, 300.0, 1000.0) for _ in range(3)] == pytest.approx([10.0, 20.0, 30.0])
    assert trim.sample(5.0, 5.0, 1000.0) == 5.0
    assert trim.sample(-300.0, -300.0, 1000.0) == pytest.approx(-10.0)  # the sign reverses: from zero


def filter_at(creepage: float, variance: float = 1e-8):
    """The EKF at rest at 2 pi rad/s with the given true creepage in its state, the speeds known to
    ``variance``."""
    ekf = ExtendedKalmanFilter(M, R, C, EkfTuning())
    omega = 2 * math.pi
    ratio = R.R_wheel / (R.gear_ratio * R.R_roller)
    ekf.start(5.0 / M.L_m, 0.0, 5.0, 0.0, omega)
    ekf.x[5] = omega * ratio * (1.0 + creepage)  # gamma = (v_r - v_w) / V: the roller ahead by gamma
    ekf.P[4, 4] = ekf.P[5, 5] = variance
    ekf.P[4, 5] = ekf.P[5, 4] = 0.0
    return ekf


def test_the_friction_gate_opens_only_where_the_contact_is_saturated_with_confidence():
    ekf = filter_at(0.0)
    cond, dv, V = ekf._contact_point(ekf.x)
    assert not ekf._saturated(cond, dv, V)
    ekf = filter_at(-0.05)  # 5 % at mu0 0.55: epsilon far beyond 3
    assert ekf._saturated(*ekf._contact_point(ekf.x))
    uncertain = filter_at(-0.05, variance=1e2)  # the same creepage, the filter unsure of it
    assert not uncertain._saturated(*uncertain._contact_point(uncertain.x))


def test_the_gate_closes_once_the_creepage_falls_below_half_its_episode_peak():
    ekf = filter_at(-0.05)
    assert ekf._saturated(*ekf._contact_point(ekf.x))
    ekf.x[5] = ekf.x[4] * R.R_wheel / (R.gear_ratio * R.R_roller) * (1.0 - 0.02)
    assert not ekf._saturated(*ekf._contact_point(ekf.x))  # re-adhering: the lag is not friction gone


def test_a_speed_innovation_beyond_five_sigma_raises_the_force_variance_just_enough():
    ekf = filter_at(0.0)
    ekf.predict(0.0, 0.0, 1e-4)
    before = ekf.P.copy()
    S = ekf.P[4, 4] + ekf.tuning.r[2]
    ekf._adapt_force_variance(float(ekf.x[4]) + 4.0 * math.sqrt(S))  # within the gate: nothing
    assert np.array_equal(ekf.P, before)
    residual = 10.0 * math.sqrt(S)
    ekf._adapt_force_variance(float(ekf.x[4]) + residual)
    assert ekf.P[4, 4] + ekf.tuning.r[2] == pytest.approx(residual**2)  # explains the innovation
