"""The monolithic reference: closed loop of motor, FOC, rig and speed PI."""
import math

import numpy as np
import pytest

from cosim.reference import ReferenceSetup, simulate_closed_loop
from cosim.scenario.schedules import PiecewiseConstant, paper_speed_command
from traction_physics.parameters import ParameterError
from traction_physics.polach import TABLE1

DRY = PiecewiseConstant.constant(TABLE1["dry"])
LOW = PiecewiseConstant.constant(TABLE1["low"])
QUICK_STEP = PiecewiseConstant((0.0, 0.005), (2 * math.pi, 3 * math.pi))


@pytest.fixture(scope="module")
def dry_run():
    return simulate_closed_loop(ReferenceSetup(friction=DRY, t_stop=0.75))


def test_closed_loop_follows_the_paper_speed_command_in_dry_conditions(dry_run):
    df = dry_run
    command = np.array([paper_speed_command()(t) for t in df["time"]])
    assert np.allclose(df["controller.omega_ref"], command)
    settled = ((df["time"] >= 0.05) & (df["time"] < 0.5)) | (df["time"] >= 0.55)
    error = np.abs(df["rig.omega_motor"] - command)[settled]
    assert error.max() < 0.005 * command.max()
    # in dry conditions the wheel carries the roller along: no gross slip
    assert df["rig.creepage"].abs().max() < 0.02
    ratio = 0.1 / (3.0 * 0.2)
    assert np.allclose(df["rig.omega_roller"][settled], command[settled] * ratio, rtol=0.005)


def test_rotor_flux_stays_at_its_command(dry_run):
    assert np.allclose(dry_run["motor.psi_r"], 5.0, rtol=0.01)


def test_low_adhesion_step_slips_the_wheel_without_readhesion_control():
    df = simulate_closed_loop(ReferenceSetup(friction=LOW, speed_command=QUICK_STEP, t_stop=0.03))
    assert df["controller.T_e_ref"].max() > 500.0  # far above the ~110 N.m mu0 = 0.06 carries
    assert df["rig.creepage"].min() < -0.3
    assert df["rig.creep_force"].max() < 0.06 * 5000.0


def test_tightening_solver_tolerance_changes_roller_speed_by_less_than_1e_6():
    common = dict(friction=LOW, speed_command=QUICK_STEP, t_stop=0.03)
    loose = simulate_closed_loop(ReferenceSetup(rtol=1e-8, atol=1e-9, **common))
    tight = simulate_closed_loop(ReferenceSetup(rtol=1e-11, atol=1e-12, **common))
    scale = tight["rig.omega_roller"].abs().max()
    assert (loose["rig.omega_roller"] - tight["rig.omega_roller"]).abs().max() < 1e-6 * scale


def test_lsoda_and_radau_agree():
    common = dict(friction=LOW, speed_command=QUICK_STEP, t_stop=0.015)
    lsoda = simulate_closed_loop(ReferenceSetup(method="LSODA", **common))
    radau = simulate_closed_loop(ReferenceSetup(method="Radau", **common))
    scale = radau["rig.omega_roller"].abs().max()
    assert (lsoda["rig.omega_roller"] - radau["rig.omega_roller"]).abs().max() < 1e-6 * scale
    assert np.allclose(lsoda["motor.T_e"], radau["motor.T_e"], rtol=0, atol=1e-3)


def test_output_grid_is_computed_not_accumulated():
    df = simulate_closed_loop(ReferenceSetup(friction=DRY, t_stop=0.01, output_interval=1e-3))
    assert list(df["time"]) == [n * 5e-5 * 20 for n in range(11)]


@pytest.mark.parametrize("kwargs, message", [
    (dict(output_interval=1.2e-4), "ReferenceSetup.output_interval must be a positive integer multiple"),
    (dict(t_stop=-1.0), "ReferenceSetup.t_stop must be > 0"),
    (dict(rtol=0.0), "ReferenceSetup.rtol must be > 0"),
    (dict(method="RK45"), "ReferenceSetup.method must be one of"),
])
def test_bad_setup_is_refused_by_name(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        ReferenceSetup(**kwargs)
