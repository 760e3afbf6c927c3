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


#: Zhao & Liang, Table 1 ("Parameters of Polach model under different friction
#: coefficients"), copied from the paper: k_A, k_S, mu0, "B", "D" per condition.
PAPER_TABLE1 = {
    "dry": dict(k_A=1.00, k_S=0.40, mu0=0.55, B=0.40, D=0.60),
    "wet": dict(k_A=1.00, k_S=0.40, mu0=0.30, B=0.40, D=0.20),
    "low": dict(k_A=1.00, k_S=0.40, mu0=0.06, B=0.40, D=0.20),
    "very_low": dict(k_A=1.00, k_S=0.40, mu0=0.03, B=0.40, D=0.10),
}


@pytest.mark.parametrize("name", sorted(PAPER_TABLE1))
def test_both_readings_of_table_1_are_the_papers_numbers(name):
    """Eq. 2-10 as printed, mu = mu0 ((1 - D) exp(-B gamma V) + D): the literal reading takes
    A = D and B = B; Polach's (Wear 2005, his A = mu_inf / mu0 = 0.4) swaps them."""
    row = PAPER_TABLE1[name]
    literal, polach = TABLE1_LITERAL[name], TABLE1[name]
    for cond in (literal, polach):
        assert (cond.mu0, cond.k_A, cond.k_S) == (row["mu0"], row["k_A"], row["k_S"])
    assert (literal.A, literal.B) == (row["D"], row["B"])
    assert (polach.A, polach.B) == (row["B"], row["D"])
    assert table1(name, "literal") is literal and table1(name) is polach


@pytest.mark.parametrize("name", sorted(TABLE1))
def test_traction_coefficient_falls_from_mu0_at_no_slip_to_A_mu0_at_large_slip(name):
    """Eq. 2-10: mu(w=0) = mu0, mu -> A mu0 as w -> infinity, falling monotonically, even in w."""
    cond = TABLE1[name]
    assert traction_coefficient(cond, 0.0) == pytest.approx(cond.mu0, rel=1e-15)
    assert traction_coefficient(cond, 1e3) == pytest.approx(cond.A * cond.mu0, rel=1e-12)
    speeds = [0.0, 0.1, 1.0, 5.0, 20.0]
    values = [traction_coefficient(cond, w) for w in speeds]
    assert all(a > b for a, b in zip(values, values[1:]))
    assert traction_coefficient(cond, -3.0) == traction_coefficient(cond, 3.0)


def test_creep_force_is_odd_in_creepage_and_creepage_antisymmetric():
    cond = TABLE1["wet"]
    for gamma in (1e-4, 0.01, 0.2):
        assert polach_force(cond, CONTACT, F_N, -gamma, 10.0) == -polach_force(cond, CONTACT, F_N, gamma, 10.0)
    assert creepage(0.3, 0.2) == -creepage(0.2, 0.3)
    assert creepage(0.25, 0.25) == 0.0
    assert creep_force(cond, CONTACT, F_N, 0.25, 0.25) == 0.0


@pytest.mark.parametrize("name", sorted(TABLE1))
def test_optimum_creepage_is_where_the_force_curve_is_flat(name):
    """The peak of eq. 2-8 with eq. 2-10 at 10 m/s: dF/dgamma = 0 there, checked by central
    differences of the force itself (not the optimiser), to the optimiser's tolerance."""
    cond = TABLE1[name]
    gamma_opt, F_max = optimum_creepage(cond, CONTACT, F_N, 10.0)
    h = 1e-4 * gamma_opt
    slope = (polach_force(cond, CONTACT, F_N, gamma_opt + h, 10.0)
             - polach_force(cond, CONTACT, F_N, gamma_opt - h, 10.0)) / (2 * h)
    initial_slope = polach_force(cond, CONTACT, F_N, 1e-9, 10.0) / 1e-9
    assert abs(slope) < 1e-5 * initial_slope
    # the peak lies below the friction limit mu0 F_N and above the sliding one A mu0 F_N
    assert cond.A * cond.mu0 * F_N < F_max < cond.mu0 * F_N


def test_without_falling_friction_the_curve_has_no_peak():
    """B = 0: mu = mu0 whatever the slip, and eq. 2-8 rises monotonically to mu0 F_N (the
    bracket's slope k_A (1 - k_A^2 e^2) / (1 + k_A^2 e^2)^2 + k_S / (1 + k_S^2 e^2) > 0 for
    k_S <= k_A), so the optimum is the end of the search range."""
    cond = PolachCondition(mu0=0.3, A=0.4, B=0.0)
    gamma_opt, F_end = optimum_creepage(cond, CONTACT, F_N, 10.0, gamma_max=0.5)
    assert gamma_opt == 0.5
    assert F_end < cond.mu0 * F_N
    assert F_end == pytest.approx(cond.mu0 * F_N, rel=0.05)


@pytest.mark.parametrize("name", sorted(TABLE1))
def test_small_creepage_stiffness_is_kalker_linear_theory(name):
    """Eq. 2-8 for small eps: F = (2 F_N mu / pi)(k_A + k_S) eps, with eps of eq. 2-9,
    eps = G pi a b C11 gamma / (4 F_N mu): dF/dgamma(0) = (k_A + k_S) G a b C11 / 2,
    the same whatever the friction (Kalker's linear theory, reduced by Polach's k_A, k_S)."""
    cond = TABLE1[name]
    gamma = 1e-7
    slope = polach_force(cond, CONTACT, F_N, gamma, 10.0) / gamma
    c = CONTACT
    assert slope == pytest.approx((cond.k_A + cond.k_S) * c.G * c.a * c.b * c.C11 / 2, rel=1e-5)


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
