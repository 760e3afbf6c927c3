"""Polach creep force and creepage, eq. 2-8 to 2-12, and the Table 1 presets."""
import math

import pytest

from traction_physics.parameters import ContactParams, ParameterError, PolachCondition
from traction_physics.polach import (TABLE1, TABLE1_LITERAL, CreepLaw, creep_force, creepage,
                                     optimum_creepage, polach_force, table1, traction_coefficient)

CONTACT = ContactParams()
F_N = 5000.0


def test_creepage_is_eq_2_12_for_forward_running():
    v_r, v_w = 0.2, 0.25
    assert creepage(v_r, v_w) == pytest.approx(2 * (v_r - v_w) / (v_r + v_w))


def test_sign_convention_wheel_driving_gives_negative_creepage_and_roller_accelerating_force():
    cond = TABLE1["dry"]
    v_w, v_r = 0.21, 0.20  # wheel surface faster: the wheel drives
    assert creepage(v_r, v_w) < 0
    assert creep_force(cond, CONTACT, F_N, v_r, v_w) > 0
    # braking: the roller drives the wheel, the force decelerates the roller
    assert creepage(v_w, v_r) > 0
    assert creep_force(cond, CONTACT, F_N, v_w, v_r) < 0


def test_sign_convention_holds_running_backwards():
    cond = TABLE1["wet"]
    # both surfaces moving backwards, the wheel faster: the force pushes the roller backwards
    assert creep_force(cond, CONTACT, F_N, -0.20, -0.21) < 0


@pytest.mark.parametrize("name", sorted(TABLE1))
def test_force_tends_to_mu_times_normal_force_at_large_creepage(name):
    cond = TABLE1[name]
    V = 10.0
    for gamma in (0.5, 1.0, 2.0):
        mu = traction_coefficient(cond, gamma * V)
        eps = CONTACT.stiffness * gamma / (F_N * mu)
        # eq. 2-8 for large eps: 1 - (2/pi)(1/k_S - 1/k_A)/eps + O(eps^-3)
        gap = 2 / math.pi * (1 / cond.k_S - 1 / cond.k_A) / eps
        ratio = polach_force(cond, CONTACT, F_N, gamma, V) / (mu * F_N)
        assert ratio == pytest.approx(1 - gap, abs=1e-4)
        assert 0.99 < ratio < 1


@pytest.mark.parametrize("name", sorted(TABLE1))
def test_optimum_creepage_at_10_m_s_lies_between_1_and_6_percent(name):
    cond = TABLE1[name]
    gamma_opt, F_max = optimum_creepage(cond, CONTACT, F_N, 10.0)
    assert 0.01 <= gamma_opt <= 0.06
    # the paper: "the optimised value is no larger than 5.5 %"
    assert gamma_opt <= 0.055
    # it is a maximum of the curve
    for other in (0.5 * gamma_opt, 0.9 * gamma_opt, 1.1 * gamma_opt, 2 * gamma_opt):
        assert polach_force(cond, CONTACT, F_N, other, 10.0) < F_max
    assert F_max == pytest.approx(polach_force(cond, CONTACT, F_N, gamma_opt, 10.0))


def test_optimum_moves_to_large_creepage_at_rig_speed():
    # at 0.25 m/s the slip velocity stays small, mu hardly falls: a flat peak at 10-40 %
    gamma_opt, _ = optimum_creepage(TABLE1["dry"], CONTACT, F_N, 0.25)
    assert 0.10 <= gamma_opt <= 0.40


def test_literal_reading_swaps_A_and_B():
    for name in TABLE1:
        assert TABLE1_LITERAL[name].A == pytest.approx(
            {"dry": 0.6, "wet": 0.2, "low": 0.2, "very_low": 0.1}[name])
        assert TABLE1_LITERAL[name].B == 0.4
        assert TABLE1[name].A == 0.4
        assert TABLE1[name].B == TABLE1_LITERAL[name].A
    assert table1("low", "literal") is TABLE1_LITERAL["low"]


def test_small_creepage_stiffness_is_kalker_linear_theory():
    # dF/dgamma at 0 = (k_A + k_S) k_c (2/pi) / ... = G a b C11 pi/4 (k_A+k_S) 2/pi
    cond = TABLE1["dry"]
    gamma = 1e-7
    slope = polach_force(cond, CONTACT, F_N, gamma, 10.0) / gamma
    expected = 2 / math.pi * (cond.k_A + cond.k_S) * CONTACT.stiffness
    assert slope == pytest.approx(expected, rel=1e-5)
    assert expected == pytest.approx(3.86e5, rel=0.01)  # the measured value of the design notes


@pytest.mark.parametrize("dv, V", [(-0.02, 0.2), (0.003, 0.25), (-1e-5, 0.2), (0.05, -0.3),
                                   (-0.001, 0.004)])
def test_force_slopes_match_finite_differences(dv, V):
    law, cond = CreepLaw(CONTACT, F_N), TABLE1["low"]
    F, s_dv, s_V, _ = law.partials(cond, dv, V)
    h = 1e-8
    num_dv = (law.partials(cond, dv + h, V)[0] - law.partials(cond, dv - h, V)[0]) / (2 * h)
    num_V = (law.partials(cond, dv, V + h)[0] - law.partials(cond, dv, V - h)[0]) / (2 * h)
    assert s_dv == pytest.approx(num_dv, rel=1e-5, abs=1e-3)
    assert s_V == pytest.approx(num_V, rel=1e-5, abs=1e-3)
    assert F == pytest.approx(creep_force(cond, CONTACT, F_N, V + dv / 2, V - dv / 2))


@pytest.mark.parametrize("dv, V", [(-0.02, 0.2), (0.003, 0.25), (-0.3, 0.26), (0.05, -0.3)])
def test_friction_partial_matches_finite_difference(dv, V):
    """dF/d(mu0) at fixed A, B: the estimator's creep-law row in mu0 (eq. 2-8 to 2-10)."""
    law, cond = CreepLaw(CONTACT, F_N), TABLE1["wet"]
    F, _, _, F_mu0 = law.partials(cond, dv, V)
    h = 1e-7
    shifted = [PolachCondition(cond.mu0 + s, cond.A, cond.B, cond.k_A, cond.k_S) for s in (h, -h)]
    numeric = (law.partials(shifted[0], dv, V)[0] - law.partials(shifted[1], dv, V)[0]) / (2 * h)
    assert F_mu0 == pytest.approx(numeric, rel=1e-6)
    assert F == pytest.approx(creep_force(cond, CONTACT, F_N, V + dv / 2, V - dv / 2), rel=1e-14)


def test_creepage_is_finite_at_standstill():
    assert creepage(0.0, 0.0, CONTACT.creep_speed_floor) == 0.0
    assert math.isfinite(creep_force(TABLE1["dry"], CONTACT, F_N, 0.0, 1e-4))


@pytest.mark.parametrize("kwargs, name", [
    (dict(mu0=0.0, A=0.4, B=0.6), "mu0"),
    (dict(mu0=-0.3, A=0.4, B=0.6), "mu0"),
    (dict(mu0=0.3, A=1.4, B=0.6), "A"),
    (dict(mu0=0.3, A=0.4, B=-1.0), "B"),
    (dict(mu0=0.3, A=0.4, B=0.6, k_A=0.3, k_S=0.4), "k_A"),
    (dict(mu0=float("nan"), A=0.4, B=0.6), "mu0"),
])
def test_meaningless_polach_parameters_are_refused_by_name(kwargs, name):
    with pytest.raises(ParameterError, match=rf"PolachCondition\.{name} must be"):
        PolachCondition(**kwargs)


def test_unknown_condition_or_reading_is_refused():
    with pytest.raises(ParameterError, match="condition must be one of"):
        table1("icy")
    with pytest.raises(ParameterError, match="reading must be one of"):
        table1("dry", "swapped")
