"""The physics of traction at line speed (docs/line-speed.md): the rig as a train (the vehicle's
mass at the roller, its Davis running resistance) and the drive's field weakening, each against
an independent computation."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from traction_physics.foc import FieldOrientedControl
from traction_physics.mechanics import RigIntegrator
from traction_physics.parameters import (ContactParams, FieldWeakeningParams, FocParams, LoadParams,
                                         MachineParams, ParameterError, PolachCondition, RigParams)

SRC = str(Path(__file__).resolve().parents[2] / "pythonfmu_src")
sys.path.insert(0, SRC)
try:
    from TractionMotor import TractionMotor
finally:
    sys.path.remove(SRC)

from fmu_util import Shell  # noqa: E402

RIG, CONTACT = RigParams(), ContactParams()
DRY = PolachCondition(mu0=0.55, A=0.4, B=0.6)
#: scenarios/line-speed.yaml's train: 2 F_N / g, Davis's passenger car per tonne (docs/line-speed.md)
TRAIN = LoadParams(vehicle_mass=2 * 5000.0 / 9.80665, resistance_A=17.0, resistance_B=0.336, resistance_C=0.017)
LINE_SPEED_FOC = FocParams(U_max=1500.0 / math.sqrt(3.0))
N_P, R_WHEEL, GEAR = 2, 0.1, 3.0


def _train_mass(load: LoadParams) -> float:
    """Everything the torque accelerates when nothing slips, at the wheel surface [kg]."""
    return RIG.M_wheel + RIG.M_roller + load.vehicle_mass


def _run_rig(load: LoadParams, torque: float, v0: float, t_end: float, h: float = 1e-3):
    integrator = RigIntegrator(RIG, CONTACT, load=load)
    w_m, w_r = v0 * GEAR / R_WHEEL, v0 / RIG.R_roller
    for _ in range(round(t_end / h)):
        w_m, w_r = integrator.step(DRY, torque, w_m, w_r, h)
    return w_m * R_WHEEL / GEAR, w_r * RIG.R_roller


def test_a_coasting_train_slows_down_by_its_davis_resistance():
    """No torque from 20 m/s for 10 s: the roller's speed follows M dv/dt = -(A + B v + C v^2),
    integrated by scipy at tight tolerance (the train's mass M takes the whole rig: no slip)."""
    M = _train_mass(TRAIN)
    exact = solve_ivp(lambda t, v: [-TRAIN.resistance(v[0]) / M], (0.0, 10.0), [20.0], rtol=1e-11, atol=1e-12)
    v_wheel, v_roller = _run_rig(TRAIN, 0.0, 20.0, 10.0)
    assert v_roller == pytest.approx(exact.y[0, -1], rel=1e-6)
    assert 20.0 - v_roller == pytest.approx(20.0 - exact.y[0, -1], rel=1e-3)  # the loss itself, to 0.1 %
    assert v_wheel == pytest.approx(v_roller, abs=1e-3)  # a coasting wheel hardly creeps


def test_torque_accelerates_the_train_at_the_rate_its_mass_and_resistance_allow():
    """20 N.m on dry rail (300 N per contact, far below adhesion) for 2 s from 10 m/s: the train's
    momentum speed (M_w v_wheel + M_r v_roller) / M against M dv/dt = i T / R_wheel - F_res(v) (the
    resistance at the roller's speed, a creep velocity of some 10 mm/s behind it: the tolerance)."""
    M, T = _train_mass(TRAIN), 20.0
    exact = solve_ivp(lambda t, v: [(GEAR / R_WHEEL * T - TRAIN.resistance(v[0])) / M], (0.0, 2.0), [10.0],
                      rtol=1e-11, atol=1e-12)
    v_wheel, v_roller = _run_rig(TRAIN, T, 10.0, 2.0)
    momentum_speed = (RIG.M_wheel * v_wheel + (RIG.M_roller + TRAIN.vehicle_mass) * v_roller) / M
    assert momentum_speed - 10.0 == pytest.approx(exact.y[0, -1] - 10.0, rel=1e-5)
    assert 0.0 < v_wheel - v_roller < 0.02  # the wheel drives: it runs ahead by its creep velocity


def test_without_a_load_the_rig_steps_exactly_as_the_papers():
    load_free = RigIntegrator(RIG, CONTACT)
    explicit = RigIntegrator(RIG, CONTACT, load=LoadParams())
    state = (30.0, 9.0)
    assert load_free.step(DRY, 80.0, *state, 1e-4) == explicit.step(DRY, 80.0, *state, 1e-4)


def test_the_davis_resistance_opposes_the_motion_and_vanishes_at_rest():
    assert TRAIN.resistance(0.0) == 0.0
    assert TRAIN.resistance(20.0) == pytest.approx(17.0 + 0.336 * 20 + 0.017 * 400)
    assert TRAIN.resistance(-20.0) == -TRAIN.resistance(20.0)


@pytest.mark.parametrize("name, value", [("vehicle_mass", -1.0), ("resistance_C", math.nan)])
def test_a_negative_or_non_finite_load_is_refused_by_name(name, value):
    with pytest.raises(ParameterError, match=f"LoadParams.{name} must be"):
        LoadParams(**{name: value})


@pytest.mark.parametrize("name, value", [("flux_voltage_share", 0.0), ("voltage_margin", 1.5)])
def test_a_field_weakening_share_outside_0_1_is_refused_by_name(name, value):
    with pytest.raises(ParameterError, match=rf"FieldWeakeningParams.{name} must be in \(0, 1\]"):
        FieldWeakeningParams(**{name: value})


# ---- field weakening -----------------------------------------------------------------

def _foc(weakening=FieldWeakeningParams(), foc=LINE_SPEED_FOC):
    return FieldOrientedControl(MachineParams(), foc, weakening)


def _steady_voltage(i_d: float, i_q: float, omega_motor: float, m: MachineParams = MachineParams()) -> float:
    """|u| of the machine in steady state in the rotor-flux frame (Bose 2002, 8.3), psi_r = L_m i_d."""
    omega_e = N_P * omega_motor + m.L_m * i_q / (m.tau_r * m.L_m * i_d)  # + slip L_m i_q / (t_r psi_r)
    return math.hypot(m.R_s * i_d - omega_e * m.sigma * m.L_s * i_q, m.R_s * i_q + omega_e * m.L_s * i_d)


def test_the_flux_command_falls_as_one_over_speed_above_base_speed():
    foc, m = _foc(), MachineParams()
    base = 0.5 * LINE_SPEED_FOC.U_max * m.L_m / (m.L_s * LINE_SPEED_FOC.psi_r_ref * N_P)  # [rad/s] shaft
    assert foc.flux_reference(0.5 * base) == LINE_SPEED_FOC.psi_r_ref
    assert foc.flux_reference(-0.5 * base) == LINE_SPEED_FOC.psi_r_ref
    for factor in (2.0, 5.0, 14.0):
        assert foc.flux_reference(factor * base) == pytest.approx(LINE_SPEED_FOC.psi_r_ref / factor, rel=1e-12)


@pytest.mark.parametrize("v", [5.0, 10.0, 20.0, 25.0])
def test_at_the_torque_limit_the_steady_state_voltage_is_the_margin_of_the_inverters(v):
    omega_motor = v * GEAR / R_WHEEL
    foc = _foc()
    i_d, driving, braking = foc._field_weakening(omega_motor)
    for i_q in (driving, -braking):
        u = _steady_voltage(i_d, i_q, omega_motor)
        at_current_limit = math.hypot(i_d, i_q) == pytest.approx(LINE_SPEED_FOC.I_max, rel=1e-12)
        assert at_current_limit or u == pytest.approx(0.95 * LINE_SPEED_FOC.U_max, rel=1e-8)
        assert u <= 0.95 * LINE_SPEED_FOC.U_max * (1 + 1e-8)


@pytest.mark.parametrize("v", [5.0, 10.0, 15.0, 20.0, 25.0])
def test_the_field_weakening_torque_is_within_1_percent_of_the_best_the_limits_allow(v):
    """The 1/speed flux law against a brute-force search over the flux for the largest steady-state
    torque within the current limit and 95 % of U_max: the law is near the optimum at every speed."""
    m, omega_motor = MachineParams(), v * GEAR / R_WHEEL
    k_T = m.torque_constant
    best = 0.0
    for i_d in np.linspace(0.2, LINE_SPEED_FOC.psi_r_ref / m.L_m, 2000):
        hi = math.sqrt(LINE_SPEED_FOC.I_max**2 - i_d**2)
        if _steady_voltage(i_d, 1e-9, omega_motor) > 0.95 * LINE_SPEED_FOC.U_max:
            continue
        lo = 0.0
        for _ in range(60):  # the largest i_q within the voltage
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _steady_voltage(i_d, mid, omega_motor) <= 0.95 * LINE_SPEED_FOC.U_max else (lo, mid)
        best = max(best, k_T * m.L_m * i_d * lo)
    foc = _foc()
    i_d, driving, _ = foc._field_weakening(omega_motor)
    assert k_T * m.L_m * i_d * driving == pytest.approx(best, rel=0.01)


def _motor_at(omega_motor: float, weakening: bool, seconds: float = 1.0):
    """The motor FMU at a held speed with a torque command far above what it can give: (mean T_e
    over the last 0.1 s, its T_e_max, largest |u_alpha, u_beta| seen)."""
    shell = Shell(TractionMotor, omega_motor=omega_motor, field_weakening=weakening,
                  U_max=LINE_SPEED_FOC.U_max)
    shell.set(T_e_ref=1000.0)
    torques, volts = [], 0.0
    for k in range(round(seconds / 1e-4)):
        shell.step()
        T_e, u_alpha, u_beta = shell.get("T_e", "u_alpha", "u_beta")
        volts = max(volts, math.hypot(u_alpha, u_beta))
        if k >= round((seconds - 0.1) / 1e-4):
            torques.append(T_e)
    return float(np.mean(torques)), shell.get("T_e_max")[0], volts


def test_in_field_weakening_the_motor_gives_its_torque_limit_at_20_m_s():
    """At 20 m/s (600 rad/s) the motor with field weakening gives its T_e_max within 2 % with the
    inverter inside its voltage limit; without it (the paper's 5 Wb) the back-EMF alone would be
    6000 V and the drive gives a fraction of that torque."""
    omega = 20.0 * GEAR / R_WHEEL
    T_e, T_e_max, volts = _motor_at(omega, True)
    assert T_e == pytest.approx(T_e_max, rel=0.02)
    assert volts <= LINE_SPEED_FOC.U_max * (1 + 1e-9)
    T_e_without, _, _ = _motor_at(omega, False)
    assert abs(T_e_without) < 0.5 * T_e


def test_the_motor_starts_magnetised_at_the_flux_of_its_start_speed():
    omega = 10.0 * GEAR / R_WHEEL
    shell = Shell(TractionMotor, omega_motor=omega, field_weakening=True, U_max=LINE_SPEED_FOC.U_max)
    psi_r, psi_r_cmd = shell.get("psi_r", "psi_r_cmd")
    assert psi_r == pytest.approx(psi_r_cmd, rel=1e-12)
    assert psi_r_cmd == pytest.approx(_foc().flux_reference(omega), rel=1e-12)
    assert psi_r_cmd < 0.5 * LINE_SPEED_FOC.psi_r_ref


def test_a_voltage_margin_not_above_the_flux_share_is_refused():
    """The flux alone takes flux_voltage_share of U_max above base speed: a margin at or below it
    leaves no voltage for torque (a drive that gives nothing), refused with the reason."""
    with pytest.raises(ParameterError, match="voltage_margin must be above flux_voltage_share"):
        FieldWeakeningParams(flux_voltage_share=0.5, voltage_margin=0.5)
    FieldWeakeningParams(flux_voltage_share=0.5, voltage_margin=0.6)


def test_the_davis_constant_fades_in_over_the_first_centimetre_per_second():
    """At rest the constant A would flip sign with the speed's last bits: below 1 cm/s it grows
    linearly from 0, and from there on the resistance is Davis's A + B v + C v^2."""
    assert TRAIN.resistance(1e-7) == pytest.approx(17.0 * 1e-5, rel=1e-3)
    assert TRAIN.resistance(0.005) == pytest.approx(8.5 + 0.005 * (0.336 + 0.005 * 0.017), rel=1e-12)
    assert TRAIN.resistance(0.01) == 17.0 + 0.01 * (0.336 + 0.01 * 0.017)
    assert TRAIN.resistance(-0.005) == -TRAIN.resistance(0.005)
