"""A non-finite value or a failed solve ends in an error status that names the variable and time."""
import pytest

from fmu_util import LoadedFmu

DISCARD, ERROR_LOG = 2, 3


def _first_error(fmu):
    return next(message for status, message in fmu.messages if status == ERROR_LOG)


@pytest.mark.parametrize("name, inputs, fragment", [
    ("RollerRig", {"T_e": float("nan")}, "input T_e is nan at t=0.0003 s"),
    ("TractionMotor", {"T_e_ref": float("inf")}, "input T_e_ref is inf at t=0.0003 s"),
    ("TractionMotor", {"omega_motor": 1e300}, "is nan at t=0.0004 s"),
    ("ReadhesionController", {"omega_ref": 1e308, "omega_motor": -1e308},
     "step from t=0.0003 s failed: ParameterError: PolachCondition.mu0 must be finite"),
])
def test_non_finite_state_gives_an_error_status_and_a_log_message(plant_fmus, name, inputs, fragment):
    fmu = LoadedFmu(plant_fmus[name], instance_name="dut")
    try:
        for _ in range(3):
            assert fmu.step(1e-4) == 0
        fmu.set(**inputs)
        # pythonfmu 0.7 reports a do_step that returns False as fmi2Discard
        assert fmu.step(1e-4) == DISCARD
        message = _first_error(fmu)
        assert message.startswith("dut: ") and fragment in message
        # the instance stays failed: no later step passes anything on
        fmu.set(**{k: 0.0 for k in inputs})
        assert fmu.step(1e-4) == DISCARD
        assert "refusing to step" in fmu.messages[-1][1]
    finally:
        fmu.close()


@pytest.mark.parametrize("parameters, fragment", [
    ({"J_roller": -1.0}, "RigParams.J_roller must be > 0"),
    ({"F_N": 0.0}, "RigParams.F_N must be > 0"),
    ({"step_size": 0.0}, "parameter step_size must be > 0 s"),
])
def test_meaningless_parameters_fail_naming_the_parameter(plant_fmus, parameters, fragment):
    fmu = LoadedFmu(plant_fmus["RollerRig"], instance_name="rig", parameters=parameters)
    try:
        # logged at error level during initialisation, then the first step fails
        assert f"rig: initialisation failed: {fragment}" in _first_error(fmu)
        assert fmu.step(1e-4) == DISCARD
        assert fragment in fmu.messages[-1][1]
    finally:
        fmu.close()  # freeing the instance after a failure must be safe


def test_friction_input_out_of_range_fails_the_step_naming_it(plant_fmus):
    fmu = LoadedFmu(plant_fmus["RollerRig"], instance_name="rig")
    try:
        fmu.set(mu0=-0.1)
        assert fmu.step(1e-4) == DISCARD
        assert "PolachCondition.mu0 must be > 0" in _first_error(fmu)
    finally:
        fmu.close()


@pytest.mark.parametrize("name", ["TractionMotor", "RollerRig", "ReadhesionController"])
def test_a_wrong_value_reference_is_logged_and_fails_the_next_step_without_crashing(built_fmus, name):
    """pythonfmu has no error status for fmi2GetReal: the slave logs the wrong reference at error
    level, gives NaN for it, and the next doStep reports the failure; freeing is safe (before,
    a KeyError became fmi2Fatal and freeing the instance crashed the host)."""
    fmu = LoadedFmu(built_fmus[name], instance_name="dut")
    try:
        assert fmu.step(1e-4) == 0
        values = fmu.fmu.getReal([9999, fmu.vr[fmu.outputs()[0]]])
        assert values[0] != values[0] and values[1] == values[1]  # NaN for the wrong one only
        assert "dut: fmi2GetReal: no variable has value reference 9999" in _first_error(fmu)
        fmu.fmu.setReal([9999], [1.0])  # refused the same way, never fatal
        assert fmu.step(1e-4) == DISCARD
        assert "refusing to step" in fmu.messages[-1][1] and "9999" in fmu.messages[-1][1]
    finally:
        fmu.close()


def test_calls_in_the_wrong_state_are_logged_refused_and_fail_the_next_step(built_fmus):
    """FMI 2.0, 4.2.4, as far as a pythonfmu slave can (its C layer has no error status for a set):
    a fixed parameter after initialisation, an output, a step after fmi2Terminate are refused,
    logged at error level naming the variable and the rule, and the next doStep says so."""
    fmu = LoadedFmu(built_fmus["ReadhesionController"], instance_name="dut")
    try:
        limit = fmu.get("T_max")[0]
        fmu.set(T_max=5.0)  # a fixed parameter in step mode: before, it took effect (T_e_ref clamped to 5)
        assert fmu.get("T_max")[0] == limit
        assert "dut: fmi2SetReal: parameter T_max is fixed; it cannot be set after initialisation" in \
            _first_error(fmu)
        assert fmu.step(1e-4) == DISCARD and "T_max is fixed" in fmu.messages[-1][1]
    finally:
        fmu.close()
    rig = LoadedFmu(built_fmus["RollerRig"], instance_name="dut")
    try:
        rig.set(mu0=0.3)  # an input in step mode: fine
        assert rig.step(1e-4) == 0
        rig.set(creepage=0.5)
        assert "dut: fmi2SetReal: creepage is an output; it cannot be set" in _first_error(rig)
        rig.set(torque_profile=1)  # a fixed Integer parameter
        assert any("parameter torque_profile is fixed" in m for s, m in rig.messages if s == ERROR_LOG)
        rig.fmu.terminate()
        assert rig.step(1e-4) == DISCARD
        assert "fmi2DoStep is not allowed after fmi2Terminate" in rig.messages[-1][1]
    finally:
        rig.fmu.fmi2FreeInstance(rig.fmu.component)
        from cosim.fmu import pythonfmu_exit
        pythonfmu_exit.release(rig.fmu.dll)
        rig.fmu.freeLibrary()
