"""The FMU shells run in this process, through pythonfmu's Python slave API.

The built FMUs run the same scripts under renamed modules in pythonfmu's C layer
(tests/fmus/test_fmu_*.py); here the classes are imported from pythonfmu_src the way
the FMU's resources folder makes them importable (its folder on sys.path), and
driven through the calls the C layer makes: setup_experiment, enter/exit
initialisation, set/get by value reference, do_step, the FMU state, terminate.
"""
from __future__ import annotations

import math
import sys
from dataclasses import fields
from pathlib import Path

import pytest
from pythonfmu import Integer, Real

SRC = str(Path(__file__).resolve().parents[2] / "pythonfmu_src")
sys.path.insert(0, SRC)  # as the FMU's resources folder is: the shells import fmu_support, traction_physics
try:
    import fmu_support
    from ReadhesionController import ReadhesionController
    from RollerRig import RollerRig
    from TractionMotor import TractionMotor
finally:
    sys.path.remove(SRC)

from traction_physics.parameters import ContactParams, FocParams, MachineParams, RigParams, SpeedLoopParams
from traction_physics.speed_control import SpeedController
from fmu_util import Shell

H = 1e-4  # the paper scenario's communication step


# ---- the declarations come from the dataclasses ------------------------------------------------
@pytest.mark.parametrize("cls, dataclasses", [
    (RollerRig, ((RigParams, ""), (ContactParams, "contact_"))),
    (TractionMotor, ((MachineParams, ""), (FocParams, ""))),
])
def test_parameters_are_declared_from_the_dataclass_fields(cls, dataclasses):
    slave = cls(instance_name="x")
    by_name = {v.name: v for v in slave.vars.values()}
    for dc, prefix in dataclasses:
        for f in fields(dc):
            variable = by_name[prefix + f.name]
            assert variable.causality.name == "parameter"
            assert variable.description == f.metadata["description"]
            assert slave._units[prefix + f.name] == f.metadata["unit"]
            assert getattr(slave, prefix + f.name) == f.default
            assert isinstance(variable, Integer if f.type == "int" else Real)


def test_controller_model_parameters_are_prefixed_and_worded_for_the_estimator():
    slave = ReadhesionController(instance_name="x")
    by_name = {v.name: v for v in slave.vars.values()}
    assert by_name["model_J_motor"].description == "Estimator's model: motor inertia"  # the field's short
    assert by_name["model_R_wheel"].description == "Estimator's model: wheel radius"  # lower-cased description
    assert "model_creep_speed_floor" not in by_name  # the selection: G, a, b, C11 only
    assert by_name["q_slip"].description.startswith("Robust EKF: process noise")
    names = [v.name for v in slave.vars.values()]
    assert names.index("q_slip") < names.index("q_momentum") < names.index("mu0_relax_time")


def test_changed_parameters_reach_the_physics_through_the_dataclasses():
    rig = Shell(RollerRig, R_wheel=0.12, F_N=4000.0, contact_C11=4.0)
    assert rig.slave._rig == RigParams(R_wheel=0.12, F_N=4000.0)
    assert rig.slave._contact == ContactParams(C11=4.0)
    motor = Shell(TractionMotor, pole_pairs=3, I_max=90.0)
    assert motor.slave._foc.machine == MachineParams(pole_pairs=3)
    assert motor.slave._foc.params == FocParams(I_max=90.0)
    controller = Shell(ReadhesionController, method=0, model_J_roller=1.0, model_pole_pairs=3,
                       model_C11=4.0, force_share=0.9, torque_ki=5.0)
    ekf = controller.slave._ekf
    assert ekf.machine_params == MachineParams(pole_pairs=3)
    assert ekf.rig == RigParams(J_roller=1.0)
    assert ekf.contact == ContactParams(C11=4.0)
    assert controller.slave._robust.limiter.params.force_share == 0.9
    assert controller.slave._trim.params.torque_ki == 5.0


def test_an_unknown_unit_is_refused_at_declaration():
    slave = RollerRig(instance_name="x")
    with pytest.raises(KeyError, match="furlong"):
        slave._declare("length", "parameter", "furlong", "a length", 1.0)


# ---- the rig ------------------------------------------------------------------------------------
R = RigParams()


def rig_momentum(rig):
    """J_eqv omega_motor + (R_wheel / (i R_roller)) J_roller omega_roller: the creep forces cancel in
    it (eq. 2-1 to 2-3, the consistent torque balance of docs/physics.md), so only T_e changes it."""
    w_motor, w_roller = rig.get("omega_motor", "omega_roller")
    return R.J_eqv * w_motor + R.R_wheel / (R.gear_ratio * R.R_roller) * R.J_roller * w_roller


def test_rig_starts_rolling_without_slip():
    rig = Shell(RollerRig, omega_motor_start=3.0)
    w_motor, w_wheel, v_wheel, v_roller, creepage, force = rig.get(
        "omega_motor", "omega_wheel", "v_wheel", "v_roller", "creepage", "creep_force")
    assert (w_motor, w_wheel) == (3.0, pytest.approx(1.0, rel=1e-15))
    assert v_wheel == pytest.approx(v_roller, rel=1e-15)
    assert creepage == pytest.approx(0.0, abs=1e-15) and force == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("profile, impulse", [(0, 200.0), (1, 160.0)])
def test_a_rig_step_changes_the_rigs_momentum_by_the_torque_impulse_alone(profile, impulse):
    """A torque far above what mu0 = 0.06 carries: the wheel slips (the creep force saturates),
    and still the momentum grows by exactly T_e h (held) or T_e_mean h (the quadratic profile
    delivers the motor's mean): the implicit integrator keeps linear invariants to rounding."""
    rig = Shell(RollerRig, mu0=0.06, torque_profile=profile)
    before = rig_momentum(rig)
    rig.set(T_e=200.0, T_e_start=100.0, T_e_mean=160.0)
    for _ in range(20):
        assert rig.step()
    assert rig_momentum(rig) - before == pytest.approx(impulse * 20 * H, rel=1e-9)
    creepage, force, mu, adhesion = rig.get("creepage", "creep_force", "mu", "adhesion")
    assert creepage < -0.05  # the wheel drives, and slips
    assert 0 < force < mu * R.F_N and adhesion == pytest.approx(force / R.F_N)


@pytest.mark.parametrize("cls, values, message", [
    (RollerRig, {"step_size": 0.0}, "parameter step_size must be > 0 s"),
    (RollerRig, {"torque_profile": 2}, "parameter torque_profile must be 0 or 1"),
    (RollerRig, {"R_wheel": -0.1}, "RigParams.R_wheel must be > 0"),
    (TractionMotor, {"L_m": 0.5}, "MachineParams.L_m must be smaller than L_s and L_r"),
    (ReadhesionController, {"method": 2}, "parameter method must be 0 (paper) or 1 (robust), got 2"),
    (ReadhesionController, {"noise_speed": -1.0}, "parameter noise_speed must be >= 0"),
    (ReadhesionController, {"K_p": 10.0}, "K_p and K_i must both be given or both be 0"),
    (ReadhesionController, {"torque_rate": -1.0}, "ReadhesionParams.torque_rate must be >= 0"),
])
def test_a_meaningless_parameter_fails_initialisation_and_every_step(cls, values, message):
    shell = Shell(cls, **values)
    assert any(message in m for m in shell.errors())
    assert not shell.step()
    assert "refusing to step" in shell.errors()[-1] and message in shell.errors()[-1]


@pytest.mark.parametrize("cls, name, variable", [
    (RollerRig, "rig", "T_e"), (TractionMotor, "motor", "omega_motor"), (ReadhesionController, "controller", "i_b"),
])
def test_a_nan_input_fails_the_step_naming_it(cls, name, variable):
    shell = Shell(cls, name=name)
    shell.set(**{variable: math.nan})
    assert not shell.step()
    assert shell.errors() == [f"{name}: input {variable} is nan at t=0 s"]


def test_a_friction_input_out_of_range_fails_the_step():
    rig = Shell(RollerRig)
    rig.set(A=1.5)
    assert not rig.step()
    assert "PolachCondition.A must be between 0 and 1" in rig.errors()[-1]


MEASURED = dict(omega_ref=7.0, omega_motor=6.0, i_a=3.0, i_b=-1.0, i_c=-2.0, u_a=10.0, u_b=-5.0, u_c=-5.0)
NOISY = dict(noise_current=0.5, noise_voltage=1.0, noise_speed=0.01, quantum_current=0.01, quantum_speed=1e-3,
             noise_seed=7, omega_motor=6.0)


@pytest.mark.parametrize("serialise", [False, True])
@pytest.mark.parametrize("cls, values, inputs, names", [
    (RollerRig, {"mu0": 0.3}, {"T_e": 80.0}, ("omega_motor", "omega_roller", "creep_force")),
    (TractionMotor, {}, {"T_e_ref": 30.0, "omega_motor": 4.0}, ("T_e", "i_a", "u_b", "psi_r", "T_e_mean")),
    # the robust method with the sensor model: the noise generator's state is in the FMU state too
    (ReadhesionController, NOISY, MEASURED, ("T_e_ref", "T_e_est", "omega_roller_est", "mu0_est")),
    (ReadhesionController, {"method": 0, "omega_motor": 6.0}, MEASURED, ("T_e_ref", "T_e_est", "creepage_est")),
], ids=["rig", "motor", "robust-noisy", "paper"])
def test_a_restored_state_replays_the_same_steps_bit_for_bit(cls, values, inputs, names, serialise):
    shell = Shell(cls, **values)
    shell.set(**inputs)
    for _ in range(3):
        assert shell.step()
    saved = shell.save(serialise)
    runs = []
    for _ in range(2):
        for _ in range(5):
            assert shell.step()
        runs.append(shell.get(*names))
        shell.restore(saved)
    assert runs[0] == runs[1]
    assert shell.get(*names) != runs[0]  # (the state restored is the earlier one)


# ---- get and set by value reference, and the calls in the wrong state ----------------------------
def test_a_wrong_value_reference_reads_nan_is_logged_and_fails_the_next_step():
    rig = Shell(RollerRig, name="rig")
    good = rig.vr["omega_motor"]
    values = rig.slave.get_real([good, 9999])
    assert values[0] == 2.0 * math.pi and math.isnan(values[1])
    assert rig.errors() == ["rig: fmi2GetReal: no variable has value reference 9999"]
    assert not rig.step()


def test_an_integer_read_as_real_and_a_real_set_as_boolean_are_refused():
    rig = Shell(RollerRig, name="rig")
    profile = rig.vr["torque_profile"]
    assert math.isnan(rig.slave.get_real([profile])[0])
    rig.slave.set_boolean([rig.vr["T_e"]], [True])
    errors = rig.errors()
    assert f"variable torque_profile (value reference {profile}) is not of type Real" in errors[0]
    assert "fmi2SetBoolean: variable T_e" in errors[1] and "not of type Boolean" in errors[1]


def test_an_output_cannot_be_set_and_a_fixed_parameter_not_after_initialisation():
    rig = Shell(RollerRig, name="rig")
    rig.slave.set_real([rig.vr["creep_force"], rig.vr["T_e"]], [1.0, 5.0])
    assert rig.errors() == ["rig: fmi2SetReal: creep_force is an output; it cannot be set"]
    assert rig.slave.T_e == 5.0 and rig.slave.creep_force == 0.0  # the valid one is set
    rig.slave.set_real([rig.vr["R_wheel"]], [0.2])
    rig.slave.set_integer([rig.vr["torque_profile"]], [1])
    assert "parameter R_wheel is fixed" in rig.errors()[-2]
    assert "parameter torque_profile is fixed" in rig.errors()[-1]
    assert rig.slave.R_wheel == 0.1 and rig.slave.torque_profile == 0


def test_set_real_takes_the_fast_path_for_a_list_seen_before():
    rig = Shell(RollerRig)
    vrs = [rig.vr["T_e"], rig.vr["mu0"]]
    rig.slave.set_real(vrs, [10.0, 0.3])
    rig.slave.set_real(vrs, [20.0, 0.2])
    assert (rig.slave.T_e, rig.slave.mu0) == (20.0, 0.2)
    assert rig.slave.get_real(vrs) == [20.0, 0.2] and rig.errors() == []


def test_no_step_after_terminate():
    rig = Shell(RollerRig, name="rig")
    rig.slave.terminate()
    assert not rig.step()
    assert "fmi2DoStep is not allowed after fmi2Terminate" in rig.errors()[-1]


def test_the_model_description_has_units_and_initial_unknowns_on_the_shells_initial_inputs():
    root = RollerRig(instance_name="x").to_xml()
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    variables = root.find("ModelVariables").findall("ScalarVariable")
    index = {v.get("name"): k for k, v in enumerate(variables, start=1)}
    for v in variables:
        if v.find("Real") is not None:
            assert v.find("Real").get("unit") in units
    assert variables[index["step_size"] - 1].find("Real").get("start") == repr(5e-5)
    dependencies = root.find("ModelStructure/InitialUnknowns")[0].get("dependencies").split()
    expected = {index[n] for n in RollerRig.initial_inputs} | {
        index[v.get("name")] for v in variables if v.get("causality") == "parameter"}
    assert set(map(int, dependencies)) == expected
    assert index["T_e"] not in expected


# ---- the motor ------------------------------------------------------------------------------------
def test_the_motor_tracks_its_torque_command_with_balanced_currents():
    motor = Shell(TractionMotor)
    motor.set(T_e_ref=100.0, omega_motor=2 * math.pi)
    for _ in range(100):  # 10 ms: ten times the current loop's time constant (1500 Hz)
        assert motor.step()
    T_e, psi_r, i_a, i_b, i_c = motor.get("T_e", "psi_r", "i_a", "i_b", "i_c")
    assert T_e == pytest.approx(100.0, rel=1e-3)
    assert psi_r == pytest.approx(FocParams().psi_r_ref, rel=1e-3)
    assert i_a + i_b + i_c == pytest.approx(0.0, abs=1e-9)


def test_the_motor_from_zero_flux_magnetises():
    motor = Shell(TractionMotor, magnetised=False)
    assert motor.get("psi_r") == [0.0]
    for _ in range(50):
        motor.step()
    assert 0.0 < motor.get("psi_r")[0] < FocParams().psi_r_ref


def test_the_motor_torque_does_not_depend_on_the_communication_step():
    """The current controller samples on its own clock (docs/fmus.md): steps of 5e-5 s and of
    2e-4 s reach the same torque at the same instant, to rounding."""
    fine, coarse = Shell(TractionMotor), Shell(TractionMotor)
    for m in (fine, coarse):
        m.set(T_e_ref=50.0, omega_motor=5.0)
    for _ in range(40):
        fine.step(5e-5)
    for _ in range(10):
        coarse.step(2e-4)
    assert coarse.get("T_e")[0] == pytest.approx(fine.get("T_e")[0], abs=1e-9)
    T_e_start, T_e_mean, T_e = coarse.get("T_e_start", "T_e_mean", "T_e")
    assert min(T_e_start, T_e) <= T_e_mean <= max(T_e_start, T_e)


# ---- the controller ----------------------------------------------------------------------------------
def closed_loop(duration, t_step, mu0=0.06, **controller):
    """Controller, motor and rig in this process, exchanged every H (Jacobi), the speed command a
    step from 2 pi to 3 pi rad/s at t_step on friction mu0: the largest |creepage| of the rig
    after the step, and the controller's limit reasons seen."""
    motor, rig = Shell(TractionMotor), Shell(RollerRig, mu0=mu0)
    ctrl = Shell(ReadhesionController, omega_motor=2 * math.pi, **controller)
    measured = ("i_a", "i_b", "i_c", "u_a", "u_b", "u_c")
    largest, reasons = 0.0, set()
    for k in range(int(round(duration / H))):
        ctrl.set(omega_ref=3 * math.pi if k * H >= t_step else 2 * math.pi)
        (omega,) = rig.get("omega_motor")
        *currents_voltages, T_e = motor.get(*measured, "T_e")
        motor.set(T_e_ref=ctrl.get("T_e_ref")[0], omega_motor=omega)
        ctrl.set(omega_motor=omega, **dict(zip(measured, currents_voltages)))
        rig.set(T_e=T_e)
        assert ctrl.step() and motor.step() and rig.step()
        if k * H >= t_step:
            largest = max(largest, abs(rig.get("creepage")[0]))
        reasons.add(ctrl.slave.limit_reason)
    return largest, reasons, ctrl


@pytest.fixture(scope="module")
def plain_foc():
    """Field-oriented control alone: the speed PI asks for ~900 N.m where mu0 = 0.06 carries
    ~20 N.m at the motor, and the wheel spins up (creepage ~0.42)."""
    return closed_loop(0.1, 0.01, readhesion_enabled=False)


@pytest.mark.parametrize("method, prior, duration", [(0, 0.55, 0.1), (1, 0.06, 0.15)])
def test_the_controller_limits_the_torque_when_the_wheel_slips(plain_foc, method, prior, duration):
    """Both methods hold the creepage well below plain control's (at most half of it; the paper
    method ~0.06, the robust one ~0.12 here, with its friction prior at the rail's friction:
    from 0.55 it learns too late for this short a run), and say that the adhesion limit held."""
    largest_plain, reasons_plain, _ = plain_foc
    assert largest_plain > 0.3 and reasons_plain == {0}
    largest, reasons, ctrl = closed_loop(duration, 0.01, method=method, mu0_start=prior)
    assert largest < 0.5 * largest_plain
    assert 2 in reasons  # ADHESION_LIMIT
    assert ctrl.errors() == []


def test_the_paper_method_estimates_the_rails_low_friction():
    """The EKF of section 3.1 during the slip learns mu0 from 0.55 towards the rail's 0.06."""
    _, _, ctrl = closed_loop(0.1, 0.01, method=0)
    assert ctrl.get("mu0_est")[0] < 0.1
    assert 0 < ctrl.get("mu0_std")[0]


def test_a_speed_controller_sample_reports_the_command_before_its_limit():
    speed = SpeedController(SpeedLoopParams(K_p=10.0, K_i=1.0, T_max=50.0))
    assert speed.sample(10.0, 0.0) == 50.0 and speed.unlimited == 100.0
    assert speed.sample(10.0, 0.0, limit=(20.0, 30.0)) == 30.0
    assert speed.sample(-10.0, 0.0, limit=(20.0, 30.0)) == -20.0 and speed.unlimited < -20.0
    # inside the limit the command is the unlimited one
    calm = SpeedController(SpeedLoopParams(K_p=10.0, K_i=1.0, T_max=50.0))
    assert calm.sample(1.0, 0.0) == calm.unlimited == 10.0


def test_sample_clock_counts_instants_without_drift():
    clock = fmu_support.SampleClock(0.1, 1e-4)
    due = []
    t = 0.1
    for _ in range(10000):
        while (instant := clock.next_due(t + 3e-5)) is not None:
            due.append(instant)
            clock.advance()
        t += 3e-5
    assert len(due) == clock.next_index
    assert due[-1] == 0.1 + (len(due) - 1) * 1e-4  # computed, not accumulated
