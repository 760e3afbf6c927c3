"""The native FMUs as FMI citizens on their own: a bad value reference or type, a call in the
wrong state, a wrong GUID and any input a host may set give an error naming the rule, never a
crash (moved from tests/native/test_native.py, whose back-to-back and host tests they sit beside)."""
import pytest
from fmpy import read_model_description

from cosim.fmu.native_build import NATIVE_FMU_NAMES
from fmu_util import LoadedFmu

H = 1e-4


def _error_messages(fmu):
    return [text for status, text in fmu.messages if status >= 3]


@pytest.mark.parametrize("name", NATIVE_FMU_NAMES)
def test_a_bad_value_reference_or_type_is_an_error_naming_it_not_a_crash(native_fmus, name):
    from fmpy.fmi1 import FMICallException

    fmu = LoadedFmu(native_fmus[name], instance_name="dut")
    try:
        with pytest.raises(FMICallException):
            fmu.fmu.getReal([9999])
        assert "no variable has value reference 9999" in _error_messages(fmu)[-1]
        integer = next(v for v in fmu.md.modelVariables if v.type in ("Integer", "Boolean"))
        with pytest.raises(FMICallException):
            fmu.fmu.getReal([integer.valueReference])
        assert f"variable {integer.name}" in _error_messages(fmu)[-1] and "not Real" in _error_messages(fmu)[-1]
        assert fmu.step(H) == 0  # the instance still works
    finally:
        fmu.close()  # and frees cleanly


def test_calls_in_the_wrong_state_are_errors_and_the_rules_are_named(native_fmus):
    from fmpy.fmi1 import FMICallException

    fmu = LoadedFmu(native_fmus["RollerRig"], instance_name="dut")
    try:
        with pytest.raises(FMICallException):  # a fixed parameter after initialisation
            fmu.set(F_N=1.0)
        assert "parameter F_N is fixed; it cannot be set after initialisation" in _error_messages(fmu)[-1]
        with pytest.raises(FMICallException):  # an output, ever
            fmu.set(creepage=0.5)
        assert "creepage is an output" in _error_messages(fmu)[-1]
        with pytest.raises(FMICallException):
            fmu.fmu.enterInitializationMode()
        assert "fmi2EnterInitializationMode is not allowed in step mode" in _error_messages(fmu)[-1]
        fmu.set(mu0=0.3)  # an input may be set in step mode
        assert fmu.step(H) == 0
        fmu.fmu.terminate()
        assert fmu.step(H) == 3  # fmi2Error: doStep after fmi2Terminate
        assert "fmi2DoStep is not allowed in terminated" in _error_messages(fmu)[-1]
    finally:
        fmu.fmu.fmi2FreeInstance(fmu.fmu.component)
        fmu.fmu.freeLibrary()


def test_a_wrong_guid_is_refused_with_a_message(native_fmus, tmp_path):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(native_fmus["TractionMotor"])
    messages = []
    fmu = FMU2Slave(guid="{not-this-build}", unzipDirectory=extract(native_fmus["TractionMotor"], tmp_path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="dut")
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append(msg.decode()))
    with pytest.raises(Exception):
        fmu.instantiate(callbacks=callbacks)
    assert any("GUID {not-this-build} does not match this binary's" in m for m in messages), messages
    fmu.freeLibrary()


@pytest.mark.parametrize("name", NATIVE_FMU_NAMES)
def test_any_input_gives_a_step_or_a_named_failure_never_a_crash(native_fmus, name):
    """Property: whatever real inputs a host sets (huge, tiny, negative, NaN, infinite), a
    doStep is fmi2OK or fmi2Discard with an error message; the instance resets cleanly."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    fmu = LoadedFmu(native_fmus[name], instance_name="dut")
    inputs = [v.name for v in fmu.md.modelVariables if v.causality == "input"]
    values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([0.0, -0.0, 1e-300, 1e300]))

    @settings(max_examples=150, deadline=None)
    @given(st.lists(st.fixed_dictionaries({n: values for n in inputs}), min_size=1, max_size=3))
    def steps(drives):
        fmu.fmu.reset()
        fmu.messages.clear()
        fmu.initialise()
        for drive in drives:
            fmu.set(**drive)
            status = fmu.step(H)
            assert status in (0, 2), status
            if status == 2:
                assert any(s == 3 and m.startswith("dut: ") for s, m in fmu.messages), fmu.messages
                return

    try:
        steps()
    finally:
        fmu.close()
