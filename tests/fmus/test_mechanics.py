"""Wheelset-roller mechanics, eq. 2-1 to 2-3, and the implicit rig integrator."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from traction_physics.mechanics import RigIntegrator, derivatives, outputs
from traction_physics.parameters import ContactParams, ParameterError, RigParams
from traction_physics.polach import TABLE1, creep_force

RIG, CONTACT = RigParams(), ContactParams()


def run(cond, T_e, omega_motor, h, t_end):
    integ = RigIntegrator(RIG, CONTACT)
    w_m, w_r = omega_motor, omega_motor * RIG.R_wheel / (RIG.gear_ratio * RIG.R_roller)
    times, states = [0.0], [(w_m, w_r)]
    for n in range(round(t_end / h)):
        w_m, w_r = integ.step(cond, T_e, w_m, w_r, h)
        times.append((n + 1) * h)
        states.append((w_m, w_r))
    return np.array(times), np.array(states)


def test_torque_balance_is_the_consistent_form():
    # J_eqv dw_m/dt = T_e - 2 R_wheel F / i ; J_roller dw_r/dt = 2 R_roller F
    dw_m, dw_r = derivatives(RIG, 10.0, 30.0)
    assert dw_m == pytest.approx((10.0 - 2 * 0.1 * 30.0 / 3.0) / RIG.J_eqv)
    assert dw_r == pytest.approx(2 * 0.2 * 30.0 / 0.895)
    # power delivered by the contacts balances: 2F (v_roller - v_wheel) is the only loss
    assert RIG.J_eqv == pytest.approx(0.015 + 0.895 / 9)


@pytest.mark.parametrize("name", ["dry", "low"])
def test_torque_below_adhesion_limit_accelerates_rig_together_at_inertia_rate(name):
    T_e = 5.0
    t, x = run(TABLE1[name], T_e, 2 * math.pi, 1e-4, 0.2)
    window = t >= 0.02
    slope_motor = np.polyfit(t[window], x[window, 0], 1)[0]
    slope_roller = np.polyfit(t[window], x[window, 1], 1)[0]
    expected = T_e / RIG.J_total
    assert slope_motor == pytest.approx(expected, rel=0.01)
    ratio = RIG.R_wheel / (RIG.gear_ratio * RIG.R_roller)
    assert slope_roller == pytest.approx(expected * ratio, rel=0.01)


def test_torque_above_adhesion_limit_makes_creepage_grow():
    cond = TABLE1["low"]  # mu0 = 0.06 carries about 110 N.m at the motor
    t, x = run(cond, 200.0, 2 * math.pi, 1e-4, 0.05)
    gamma = np.array([outputs(RIG, CONTACT, cond, *s).creepage for s in x])
    assert gamma[-1] < -0.3
    assert np.all(np.diff(gamma[t > 0.002]) < 0)  # growing in magnitude, every step


def test_stiff_creep_mode_at_0_2_m_s_is_integrated_without_chattering():
    cond = TABLE1["dry"]
    h = 1e-4  # ten times the step at which explicit RK4 is only just stable here
    omega_motor = 0.2 * RIG.gear_ratio / RIG.R_wheel  # wheel surface at 0.2 m/s
    t, x = run(cond, 5.0, omega_motor, h, 0.05)
    F = np.array([outputs(RIG, CONTACT, cond, *s).creep_force for s in x])
    # quasi-static force that gives the roller the common acceleration
    a_motor = 5.0 / RIG.J_total
    a_roller = a_motor * RIG.R_wheel / (RIG.gear_ratio * RIG.R_roller)
    F_qs = RIG.J_roller * a_roller / (2 * RIG.R_roller)
    settled = F[t >= 0.001]
    assert np.all(np.abs(settled - F_qs) < 0.01 * F_qs)
    # smooth: total variation equals the net change (no sign reversals of dF)
    dF = np.diff(settled)
    assert np.sum(np.abs(dF)) <= abs(settled[-1] - settled[0]) + 1e-6 * F_qs


def test_integrator_matches_tight_reference_across_a_slip_episode():
    cond = TABLE1["low"]
    torque = lambda t: 150.0 if 0.005 <= t < 0.015 else 5.0

    def rhs(t, y):
        F = creep_force(cond, CONTACT, RIG.F_N, RIG.R_roller * y[1],
                        RIG.R_wheel * y[0] / RIG.gear_ratio)
        return derivatives(RIG, torque(t), F)

    integ = RigIntegrator(RIG, CONTACT)
    h = 1e-4
    y = np.array([2 * math.pi, 2 * math.pi / 6])
    w = tuple(y)
    err = 0.0
    for n in range(300):
        a, b = n * h, (n + 1) * h
        y = solve_ivp(rhs, (a, b), y, method="Radau", rtol=1e-11, atol=1e-12).y[:, -1]
        w = integ.step(cond, torque(a + 0.5 * h), *w, h)
        err = max(err, abs(w[1] - y[1]))
    # second-order SDIRK at 1e-4 s: well below 0.1 % of the roller speed
    assert err < 1e-3 * y[1]


def test_integrator_survives_standstill():
    cond = TABLE1["dry"]
    t, x = run(cond, 20.0, 0.0, 1e-4, 0.01)
    assert np.all(np.isfinite(x))
    assert x[-1, 0] > 0 and x[-1, 1] > 0


@pytest.mark.parametrize("name, value", [("J_roller", -0.895), ("F_N", 0.0), ("R_wheel", 0.0),
                                         ("gear_ratio", -3.0), ("J_motor", float("inf"))])
def test_meaningless_rig_parameters_are_refused_by_name(name, value):
    with pytest.raises(ParameterError, match=rf"RigParams\.{name} must be"):
        RigParams(**{name: value})


def test_failed_newton_solve_raises_naming_the_quantity_and_time():
    from traction_physics.mechanics import SolverError
    integ = RigIntegrator(RIG, CONTACT, max_iterations=1)
    with pytest.raises(SolverError, match=r"rig creep velocity Newton solve did not converge at t=0.25 s"):
        integ.step(TABLE1["dry"], 300.0, 2 * math.pi, 2 * math.pi / 6 * 0.9, 1e-4, time=0.25)
