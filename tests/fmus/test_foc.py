"""Indirect field-oriented control on the alpha-beta machine at constant shaft speed."""
import math

import pytest

from traction_physics import machine
from traction_physics.foc import FieldOrientedControl
from traction_physics.parameters import FocParams, MachineParams

P = MachineParams()
K = machine.MachineCoefficients.of(P)


def run_foc(omega_motor, T_e_ref, t_end, magnetised):
    params = FocParams()
    foc = FieldOrientedControl(P, params)
    x = [params.psi_r_ref / P.L_m, 0.0, params.psi_r_ref, 0.0] if magnetised else [0.0] * 4
    if not magnetised:
        foc.reset_demagnetised()
    u_peak = 0.0
    for _ in range(round(t_end / params.sample_time)):
        u = foc.sample(x[0], x[1], omega_motor, T_e_ref)
        u_peak = max(u_peak, math.hypot(*u))
        x = machine.step_exact(K, *x, P.pole_pairs * omega_motor, *u, params.sample_time)
    return x, u_peak, params


@pytest.mark.parametrize("omega_motor, T_e_ref", [(2 * math.pi, 50.0), (3 * math.pi, -120.0),
                                                  (0.0, 200.0)])
def test_flux_and_torque_settle_at_their_commands_from_demagnetised(omega_motor, T_e_ref):
    # 10 rotor time constants after switch-on the current-model flux has settled
    x, u_peak, params = run_foc(omega_motor, T_e_ref, 10 * P.tau_r, magnetised=False)
    assert machine.flux_magnitude(x[2], x[3]) == pytest.approx(params.psi_r_ref, rel=0.01)
    assert machine.torque(K, *x) == pytest.approx(T_e_ref, rel=0.01)
    assert u_peak <= params.U_max * (1 + 1e-12)


def test_torque_step_is_tracked_within_a_few_current_time_constants():
    x, _, params = run_foc(2 * math.pi, 300.0, 5.0 / FocParams().current_bandwidth + 2e-4,
                           magnetised=True)
    assert machine.torque(K, *x) == pytest.approx(300.0, rel=0.01)
    assert machine.flux_magnitude(x[2], x[3]) == pytest.approx(params.psi_r_ref, rel=0.01)


def test_state_round_trip_reproduces_the_next_sample():
    foc = FieldOrientedControl(P, FocParams())
    foc.sample(10.0, 2.0, 5.0, 40.0)
    state = foc.get_state()
    first = foc.sample(9.0, 3.0, 5.0, 40.0)
    foc.set_state(state)
    assert foc.sample(9.0, 3.0, 5.0, 40.0) == first


def test_current_limit_caps_torque_current():
    foc = FieldOrientedControl(P, FocParams(I_max=30.0))
    i_d, i_q = foc.current_references(1e6)
    assert math.hypot(i_d, i_q) == pytest.approx(30.0)
