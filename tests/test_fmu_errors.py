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
