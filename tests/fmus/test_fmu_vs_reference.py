"""Each FMU alone, run by fmpy.simulate_fmu with an input table, against the same part of
the monolithic reference driven by the same (held) inputs."""
import math

import numpy as np
import pytest
from fmpy import simulate_fmu

from cosim.reference import simulate_motor, simulate_rig
from cosim.scenario.schedules import PiecewiseConstant
from traction_physics.parameters import SpeedLoopParams
from traction_physics.polach import TABLE1
from traction_physics.speed_control import SpeedController

H = 1e-4


def staircase_input(times, **signals):
    """An fmpy input table whose signals step at the given times (repeated time rows)."""
    names = list(signals)
    rows = []
    for k, t in enumerate(times):
        if k > 0:
            rows.append((t, *(signals[n][k - 1] for n in names)))
        rows.append((t, *(signals[n][k] for n in names)))
    return np.array(rows, dtype=[("time", float)] + [(n, float) for n in names])


def test_motor_fmu_matches_reference_motor_at_fixed_speed_and_torque_command(plant_fmus):
    times, torques = (0.0, 0.005, 0.02, 0.03), (0.0, 100.0, -150.0, 40.0)
    omega = 2 * math.pi
    table = staircase_input(times, T_e_ref=torques, omega_motor=[omega] * 4)
    fmu = simulate_fmu(plant_fmus["TractionMotor"], stop_time=0.04, output_interval=H, input=table,
                       output=["T_e", "psi_r", "i_alpha"])
    ref = simulate_motor(PiecewiseConstant(times, torques), omega, t_stop=0.04)
    assert np.allclose(fmu["time"], ref["time"], atol=1e-12)
    # the FMU's step is exact for held voltage and speed; the reference is LSODA at rtol 1e-10
    assert np.max(np.abs(fmu["T_e"] - ref["T_e"])) < 1e-6 * 150.0
    assert np.max(np.abs(fmu["psi_r"] - ref["psi_r"])) < 1e-8 * 5.0
    assert np.max(np.abs(fmu["i_alpha"] - ref["i_alpha"])) < 1e-6 * 20.0
    # the command is tracked: the comparison is not of two idle machines
    assert fmu["T_e"][round(0.019 / H)] == pytest.approx(100.0, rel=0.01)


def test_motor_fmu_results_do_not_depend_on_the_communication_step(plant_fmus):
    times, torques = (0.0, 0.004), (0.0, 120.0)
    table = staircase_input(times, T_e_ref=torques, omega_motor=[9.0, 9.0])
    runs = [simulate_fmu(plant_fmus["TractionMotor"], stop_time=0.012, output_interval=h, input=table,
                         output=["T_e"]) for h in (5e-5, 1e-4, 4e-4)]
    at_common = [r["T_e"][np.isclose(np.remainder(r["time"] + 1e-9, 4e-4), 0, atol=1e-8)] for r in runs]
    assert np.allclose(at_common[0], at_common[1], rtol=0, atol=1e-9)
    assert np.allclose(at_common[0], at_common[2], rtol=0, atol=1e-9)


def test_rig_fmu_matches_reference_rig_across_the_adhesion_limit_at_mu0_0_06(plant_fmus):
    times = np.round(np.arange(0.0, 0.06, H), 10)
    # ramp to 200 N.m (the limit at mu0 = 0.06 is about 110 N.m), then brake
    torque = np.where(times < 0.03, 200.0 * times / 0.03, -50.0)
    low = TABLE1["low"]
    start = {"mu0": low.mu0, "A": low.A, "B": low.B, "k_A": low.k_A, "k_S": low.k_S}
    table = staircase_input(times, T_e=torque)
    fmu = simulate_fmu(plant_fmus["RollerRig"], stop_time=0.06, output_interval=H, input=table,
                       start_values=start,
                       output=["omega_motor", "omega_roller", "creepage", "creep_force"])
    ref = simulate_rig(PiecewiseConstant(tuple(times), tuple(torque)), PiecewiseConstant.constant(low),
                       t_stop=0.06, omega_motor_start=2 * math.pi)
    assert ref["creepage"].min() < -0.2  # the profile does cross the adhesion limit
    # SDIRK2 at the default 5e-5 s internal step (measured: 2e-5 relative speed error, a 5 N
    # force error in the one sample where the wheel re-adheres and the force reverses)
    assert np.max(np.abs(fmu["omega_roller"] - ref["omega_roller"])) < 1e-4 * ref["omega_roller"].max()
    assert np.max(np.abs(fmu["omega_motor"] - ref["omega_motor"])) < 1e-4 * ref["omega_motor"].max()
    force_error = np.abs(fmu["creep_force"] - ref["creep_force"])
    assert np.max(force_error) < 0.03 * low.mu0 * 5000.0
    assert np.percentile(force_error, 99) < 0.001 * low.mu0 * 5000.0
    assert np.max(np.abs(fmu["creepage"] - ref["creepage"])) < 0.002


def test_controller_fmu_speed_loop_matches_the_reference_speed_loop_under_a_step(plant_fmus):
    times = np.round(np.arange(0.0, 0.02, H), 10)
    omega_ref = np.where(times < 0.005, 2 * math.pi, 3 * math.pi)
    omega_motor = 2 * math.pi + 0.8 * math.pi * np.clip((times - 0.005) / 0.01, 0.0, 1.0)
    table = staircase_input(times, omega_ref=omega_ref, omega_motor=omega_motor)
    fmu = simulate_fmu(plant_fmus["ReadhesionController"], stop_time=0.02, output_interval=H,
                       input=table, output=["T_e_ref"], start_values={"readhesion_enabled": False})
    speed = SpeedController(SpeedLoopParams())
    expected = [speed.sample(r, w) for r, w in zip(omega_ref, omega_motor)]
    # the FMU's output at t_k+1 is its sample at t_k (one communication step of delay)
    assert np.array_equal(fmu["T_e_ref"][1:], np.array(expected))
    assert max(expected) > 500.0
