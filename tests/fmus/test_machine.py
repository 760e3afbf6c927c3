"""Induction machine, eq. 2-4 to 2-7, and the Clarke transforms."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from traction_physics import machine
from traction_physics.clarke import abc_to_alpha_beta, alpha_beta_to_abc
from traction_physics.parameters import MachineParams

P = MachineParams()
K = machine.MachineCoefficients.of(P)


def _rhs(omega_r, u_of_t):
    def f(t, x):
        return machine.derivatives(K, *x, omega_r, *u_of_t(t))
    return f


@pytest.mark.parametrize("omega_e, omega_slip", [
    (2 * math.pi * 5, 2.0),      # motoring, rig speeds
    (2 * math.pi * 5, 8.0),      # motoring, larger slip
    pytest.param(2 * math.pi * 20, -3.0, marks=pytest.mark.slow),  # generating (13 s: 20 Hz at rtol 1e-10)
])
def test_steady_state_torque_matches_equivalent_circuit(omega_e, omega_slip):
    u_peak = 100.0
    omega_r = omega_e - omega_slip
    u = lambda t: (u_peak * math.cos(omega_e * t), u_peak * math.sin(omega_e * t))
    t_end = 25 * P.tau_r  # the slowest transient decays at about 0.6 / tau_r
    sol = solve_ivp(_rhs(omega_r, u), (0.0, t_end), [0.0] * 4, method="Radau",
                    rtol=1e-10, atol=1e-10, dense_output=True)
    ts = np.linspace(t_end - 2 * math.pi / omega_e, t_end, 200)
    T = [machine.torque(K, *sol.sol(t)) for t in ts]
    expected = machine.steady_state_torque(P, u_peak, omega_e, omega_slip)
    assert np.mean(T) == pytest.approx(expected, rel=0.01)
    # a balanced supply gives a constant torque in steady state
    assert np.ptp(T) < 1e-3 * abs(expected)


@pytest.mark.parametrize("omega_r, h", [(0.0, 5e-5), (4 * math.pi, 5e-5), (-30.0, 1e-3)])
def test_exact_step_matches_tight_integration(omega_r, h):
    x0 = [3.0, -2.0, 1.5, 4.0]
    u = (120.0, -40.0)
    sol = solve_ivp(_rhs(omega_r, lambda t: u), (0.0, h), x0, method="Radau",
                    rtol=1e-12, atol=1e-12)
    exact = machine.step_exact(K, *x0, omega_r, *u, h)
    assert np.allclose(exact, sol.y[:, -1], rtol=1e-8, atol=1e-9)


@pytest.mark.parametrize("omega_r, h", [(0.0, 1e-4), (4 * math.pi, 1e-4), (-30.0, 1e-4)])
def test_speed_sensitivity_matches_central_difference(omega_r, h):
    """The EKF's d(step)/d(omega_r): the trapezoidal rule on the variational equation, relative
    error about (h lambda)^2 / 12 with M's fast eigenvalue lambda = -2.7e3 1/s: 0.6 % at 1e-4 s."""
    x0, u = [30.0, -20.0, 3.5, 4.0], (120.0, -40.0)
    new = machine.step_exact(K, *x0, omega_r, *u, h)
    propagator = machine.zoh_propagator(K, omega_r, h)
    s_i, s_psi = machine.speed_sensitivity(K, propagator, complex(x0[2], x0[3]), complex(new[2], new[3]), h)
    d = 1e-4
    numeric = (np.array(machine.step_exact(K, *x0, omega_r + d, *u, h))
               - np.array(machine.step_exact(K, *x0, omega_r - d, *u, h))) / (2 * d)
    analytic = np.array([s_i.real, s_i.imag, s_psi.real, s_psi.imag])
    assert np.allclose(analytic, numeric, rtol=0, atol=1e-2 * np.abs(numeric).max())


def test_torque_is_eq_3_12_with_three_halves_pole_pairs():
    T = machine.torque(K, 1.0, 2.0, 3.0, 0.5)
    assert T == pytest.approx(1.5 * 2 * 0.361 / 0.362 * (3.0 * 2.0 - 0.5 * 1.0))


def test_clarke_round_trip_and_amplitude_invariance():
    amplitude, angle = 12.0, 0.7
    phases = [amplitude * math.cos(angle - k * 2 * math.pi / 3) for k in range(3)]
    alpha, beta = abc_to_alpha_beta(*phases)
    assert math.hypot(alpha, beta) == pytest.approx(amplitude)
    assert math.atan2(beta, alpha) == pytest.approx(angle)
    assert alpha_beta_to_abc(alpha, beta) == pytest.approx(phases)


def test_derived_machine_constants_match_paper_values():
    assert P.sigma == pytest.approx(0.0055, abs=5e-5)
    assert P.tau_r == pytest.approx(0.1645, abs=1e-4)
