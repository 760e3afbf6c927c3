"""The native (C) motor and rig at line speed: the rig as a train (LoadParams) and the motor in
field weakening (FieldWeakeningParams), back-to-back with the Python FMUs bit for bit.

The line-speed scenario (scenarios/line-speed.yaml: the vehicle's mass and Davis resistance at
the roller, the drive in field weakening from the start, measurement noise) with the Python
plant and with the native plant, every recorded column identical: on dry rail, and through the
low-adhesion patch at 2 s. Function by function: CPython's math.hypot (pyfloat.h's py_hypot),
the running resistance, the field-weakening flux command and torque limits (the safeguarded
Newton on the voltage limit, each of its exits), one current-control sample and one rig step
with the load. The new parameters' errors word for word as the Python FMUs', and the new code
paths under the address and undefined-behaviour sanitizers.
"""
import copy
import ctypes
import math
import random
import struct
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from cosim.master.run import run_scenario
from cosim.scenario.model import Overrides
from fmu_util import LoadedFmu
from native_lib import (PARAMETERS_OF, SANITIZER_ENV, assert_sanitizer_clean, compile_physics, host_argument,
                        parameter_values, sanitized_fmu_host)
from scenario_util import PROJECT, write_scenario
from traction_physics.foc import FieldOrientedControl
from traction_physics.mechanics import RigIntegrator, SolverError
from traction_physics.parameters import (ContactParams, FieldWeakeningParams, FocParams, LoadParams,
                                         MachineParams, ParameterError, PolachCondition, RigParams)

SCENARIO = PROJECT / "scenarios" / "line-speed.yaml"
PLANT = {"motor": "TractionMotor", "rig": "RollerRig"}


# ---- the line-speed scenario, Python plant against native plant ---------------------------

@pytest.fixture(scope="module")
def line_speed(tmp_path_factory, built_fmus, native_fmus):
    """run(build, stop_time): the CSV of scenarios/line-speed.yaml (one snapshot of it for the
    module, its FMU paths pointed at the session's builds) run to stop_time with ``build``:
    python (all Python), native-plant (the motor and the rig native), native (every FMU)."""
    doc = yaml.safe_load(SCENARIO.read_text())
    builds = {"python": dict(built_fmus),
              "native-plant": {**built_fmus, **{n: native_fmus[n] for n in PLANT.values()}},
              "native": {**built_fmus, **native_fmus}}
    folder = tmp_path_factory.mktemp("line_speed_runs")
    runs = {}

    def run(build: str, stop_time: float) -> pd.DataFrame:
        if (build, stop_time) not in runs:
            scenario = copy.deepcopy(doc)
            for spec in scenario["fmus"].values():
                spec["path"] = str(builds[build][spec.pop("build")])
            name = f"{build}-{stop_time}"
            path = write_scenario(folder, scenario, f"{name}.yaml")
            summary = run_scenario(path, Overrides(stop_time=stop_time, out=folder / f"{name}.csv"), progress=False)
            assert summary.status.completed, summary.status.message
            runs[build, stop_time] = pd.read_csv(summary.csv)
        return runs[build, stop_time]

    run.document = doc
    return run


def _worst(python: pd.DataFrame, native: pd.DataFrame) -> tuple[float, str]:
    """The largest |python - native| of any column over that column's range, and its name."""
    worst = (0.0, "")
    for column in python.columns:
        x, y = python[column].to_numpy(float), native[column].to_numpy(float)
        span = np.ptp(x) or max(abs(x).max(), 1.0)
        worst = max(worst, (float(np.max(np.abs(x - y))) / span, column))
    return worst


def _assert_bit_for_bit(python: pd.DataFrame, native: pd.DataFrame) -> None:
    assert list(python.columns) == list(native.columns) and len(python) == len(native)
    differing = [c for c in python.columns if not python[c].equals(native[c])]
    assert not differing, f"not bit for bit: {differing} (worst {_worst(python, native)})"


@pytest.mark.slow  # (the patch's test below and tests/controller/test_native_speed_reference.py run through this dry start too)
@pytest.mark.parametrize("build", ["native-plant", "native"])
def test_line_speed_on_dry_rail_is_bit_for_bit_on_the_native_plant(line_speed, build):
    """1.5 s: the train accelerating at full tractive effort, in field weakening from the start
    (the flux command at the rig's start speed), against the running resistance. Also with
    every FMU native (the compiled loop)."""
    native = line_speed(build, 1.5)
    _assert_bit_for_bit(line_speed("python", 1.5), native)
    motor = line_speed.document["fmus"]["motor"].get("parameters", {})
    assert native["motor.psi_r_cmd"].max() < motor.get("psi_r_ref", FocParams().psi_r_ref)  # weakened all along
    assert native["motor.psi_r_cmd"].iloc[-1] < native["motor.psi_r_cmd"].iloc[0]  # falling as 1/speed
    assert native["motor.T_e_max"].iloc[-1] < native["motor.T_e_max"].iloc[0]
    assert (native["rig.resistance"] > 0).all()
    assert native["rig.omega_motor"].iloc[-1] > 1.5 * native["rig.omega_motor"].iloc[0]


@pytest.mark.slow  # 19 s; the dry-rail run above, and test_native_speed_reference's all-native one, stay
def test_line_speed_through_the_low_adhesion_patch_is_bit_for_bit_on_the_native_plant(line_speed):
    """2.4 s: into the low-adhesion patch at 2 s (a slip, re-adhered); the native plant's run identical."""
    native = line_speed("native-plant", 2.4)
    _assert_bit_for_bit(line_speed("python", 2.4), native)
    patch = native[native["rig.mu0"] < native["rig.mu0"].iloc[0]]
    assert len(patch) > 300 and patch["rig.creepage"].abs().max() > 0.01


# ---- the new parameters' errors, word for word ------------------------------------------

BAD_PARAMETERS = [
    ("RollerRig", {"vehicle_mass": -1.0}, "LoadParams.vehicle_mass must be >= 0, got -1.0"),
    ("RollerRig", {"resistance_A": -17.0}, "LoadParams.resistance_A must be >= 0, got -17.0"),
    ("RollerRig", {"resistance_B": -0.336}, "LoadParams.resistance_B must be >= 0, got -0.336"),
    ("RollerRig", {"resistance_C": -1e-05}, "LoadParams.resistance_C must be >= 0, got -1e-05"),
    ("RollerRig", {"vehicle_mass": float("inf")}, "LoadParams.vehicle_mass must be finite, got inf"),
    ("RollerRig", {"resistance_C": float("nan")}, "LoadParams.resistance_C must be finite, got nan"),
    ("RollerRig", {"resistance_B": float("nan"), "vehicle_mass": -1.0},
     "LoadParams.resistance_B must be finite, got nan"),  # every field finite first, then the ranges
    ("TractionMotor", {"field_weakening": True, "voltage_margin": 1.5},
     "FieldWeakeningParams.voltage_margin must be in (0, 1], got 1.5"),
    ("TractionMotor", {"field_weakening": True, "flux_voltage_share": 0.0},
     "FieldWeakeningParams.flux_voltage_share must be in (0, 1], got 0.0"),
    ("TractionMotor", {"field_weakening": True, "flux_voltage_share": -0.5},
     "FieldWeakeningParams.flux_voltage_share must be in (0, 1], got -0.5"),
    ("TractionMotor", {"field_weakening": True, "voltage_margin": float("-inf")},
     "FieldWeakeningParams.voltage_margin must be finite, got -inf"),
    ("TractionMotor", {"field_weakening": True, "flux_voltage_share": float("nan"), "voltage_margin": 2.0},
     "FieldWeakeningParams.flux_voltage_share must be finite, got nan"),
]


def _errors(path: Path, parameters: dict) -> tuple[list[str], str]:
    """The error-level log of an instance initialised with ``parameters``, and the first step's last message."""
    fmu = LoadedFmu(path, instance_name="dut", parameters=parameters)
    try:
        errors = [message for status, message in fmu.messages if status >= 3]
        assert fmu.step(1e-4) == 2  # fmi2Discard: the failed initialisation reported by the first step
        return errors, fmu.messages[-1][1]
    finally:
        fmu.close()


@pytest.mark.parametrize("name, parameters, message", BAD_PARAMETERS)
def test_a_bad_load_or_field_weakening_parameter_fails_with_the_python_fmus_words(built_fmus, native_fmus, name,
                                                                                  parameters, message):
    python = _errors(built_fmus[name], parameters)
    native = _errors(native_fmus[name], parameters)
    assert python == native
    assert python[0] == [f"dut: initialisation failed: {message}"], python[0]


def test_field_weakening_parameters_are_not_checked_while_it_is_off(built_fmus, native_fmus):
    """As the Python: FieldWeakeningParams are read only with field_weakening on."""
    for path in (built_fmus["TractionMotor"], native_fmus["TractionMotor"]):
        fmu = LoadedFmu(path, instance_name="dut", parameters={"voltage_margin": 1.5, "flux_voltage_share": -1.0})
        try:
            assert fmu.step(1e-4) == 0 and not [m for s, m in fmu.messages if s >= 3]
            assert fmu.get("psi_r_cmd") == [FocParams().psi_r_ref]
        finally:
            fmu.close()


# ---- function by function -----------------------------------------------------------------

WRAPPER = r"""
#include "traction_physics/foc.h"
#include "traction_physics/mechanics.h"
#include "traction_physics/pyfloat.h"
""" + PARAMETERS_OF + r"""
static void copy_message(const tp_error* err, char* message) {
    for (int k = 0; k < 300 && (message[k] = err->message[k]); ++k) {}
}
void hypot_(const double* x, const double* y, double* out, int n) {
    for (int k = 0; k < n; ++k) out[k] = py_hypot(x[k], y[k]);
}
double resistance_(const double* load, double v) {
    const LoadParams p = load_of(load);
    return tp_load_resistance(&p, v);
}
int load_check_(const double* load, char* message) {
    const LoadParams p = load_of(load);
    tp_error err;
    if (tp_load_check(&p, &err)) { copy_message(&err, message); return -1; }
    return 0;
}
int weakening_check_(const double* fw, char* message) {
    const FieldWeakeningParams p = weakening_of(fw);
    tp_error err;
    if (tp_field_weakening_check(&p, &err)) { copy_message(&err, message); return -1; }
    return 0;
}
/* a controller magnetised at psi: flux command and torque limit at omega, then one sample
 * (u_alpha, u_beta, and the state theta, psi_est, integ_d, integ_q after it) */
void foc_(const double* machine, const double* foc, const double* fw, double psi, double omega, double i_alpha,
          double i_beta, double T_e_ref, double* out) {
    const MachineParams m = machine_of(machine);
    const FocParams f = foc_of(foc);
    const FieldWeakeningParams w = {fw ? fw[0] : 0.0, fw ? fw[1] : 0.0};
    FieldOrientedControl c;
    tp_foc_init(&c, &m, &f, fw ? &w : NULL);
    tp_foc_reset_magnetised(&c, psi);
    out[0] = tp_foc_flux_reference(&c, omega);
    out[1] = tp_foc_torque_limit(&c, omega);
    tp_foc_sample(&c, i_alpha, i_beta, omega, T_e_ref, &out[2], &out[3]);
    out[4] = c.theta; out[5] = c.psi_est; out[6] = c.integ_d; out[7] = c.integ_q;
    out[8] = tp_foc_torque_limit(&c, omega);
}
int rig_step_(const double* rig, const double* contact, const double* load, const double* cond, double T_e,
              double w_m, double w_r, double h, double T_rate, double T_curvature, double* out, char* message) {
    const RigParams r = rig_of(rig);
    const ContactParams c = contact_of(contact);
    const LoadParams l = load_of(load);
    const PolachCondition p = condition_of(cond);
    RigIntegrator integ;
    tp_error err;
    tp_rig_integrator_init(&integ, &r, &c, &l);
    if (tp_rig_step(&integ, &p, T_e, &w_m, &w_r, h, 0.0, T_rate, T_curvature, NULL, &err)) {
        copy_message(&err, message);
        return -1;
    }
    out[0] = w_m; out[1] = w_r;
    return 0;
}
"""


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    library = compile_physics(tmp_path_factory.mktemp("line_speed"),
                              ("errors", "parameters", "polach", "mechanics", "clarke", "foc"), WRAPPER)
    library.resistance_.restype = ctypes.c_double
    library.resistance_.argtypes = [ctypes.POINTER(ctypes.c_double), ctypes.c_double]
    library.foc_.argtypes = [ctypes.POINTER(ctypes.c_double)] * 3 + [ctypes.c_double] * 5 + [
        ctypes.POINTER(ctypes.c_double)]
    library.rig_step_.argtypes = [ctypes.POINTER(ctypes.c_double)] * 4 + [ctypes.c_double] * 6 + [
        ctypes.POINTER(ctypes.c_double), ctypes.c_char_p]
    return library


def _doubles(values) -> ctypes.Array:
    values = [float(v) for v in values]
    return (ctypes.c_double * len(values))(*values)


def test_py_hypot_is_pythons_math_hypot_bit_for_bit(lib):
    """CPython's vector norm, not libm's hypot (which differs in the last bit in about 1 case in 200)."""
    rng = np.random.default_rng(7)
    n = 200_000
    x = np.concatenate([rng.uniform(-10, 10, n), rng.uniform(-1000, 1000, n),
                        rng.standard_normal(n) * 10.0 ** rng.uniform(-300, 300, n)])
    y = np.concatenate([rng.uniform(-10, 10, n) * 10.0 ** rng.uniform(-8, 0, n), rng.uniform(-1000, 1000, n),
                        rng.standard_normal(n) * 10.0 ** rng.uniform(-300, 300, n)])
    special = [0.0, -0.0, 5e-324, 2.2250738585072014e-308, 1e-310, 1.0, 3.0, 4.0, 1.7976931348623157e308,
               float("inf"), float("-inf"), float("nan")]
    a, b = np.meshgrid(special, special)
    x, y = np.concatenate([x, a.ravel()]), np.concatenate([y, b.ravel()])
    out = np.empty_like(x)
    pointer = ctypes.POINTER(ctypes.c_double)
    lib.hypot_(x.ctypes.data_as(pointer), y.ctypes.data_as(pointer), out.ctypes.data_as(pointer), len(x))
    expected = np.array([math.hypot(p, q) for p, q in zip(x.tolist(), y.tolist())])
    differing = np.flatnonzero(out.view(np.int64) != expected.view(np.int64))
    assert differing.size == 0, [(x[k], y[k], out[k], expected[k]) for k in differing[:5]]


def test_the_running_resistance_and_the_load_checks_are_the_pythons(lib):
    rng = random.Random(3)
    loads = [LoadParams(), LoadParams(1019.7162129779282, 17.0, 0.336, 0.017), LoadParams(0.0, 0.0, 0.0, 2.5)]
    loads += [LoadParams(*(rng.uniform(0, 100) for _ in range(4))) for _ in range(20)]
    speeds = [0.0, -0.0, 1e-300, -1e-300, 5.0, -5.0, 20.0, -20.0, float("inf"), float("-inf")]
    speeds += [rng.uniform(-60, 60) for _ in range(200)]
    speeds += [sign * v for v in (1e-7, 0.005, 0.00999999, 0.01, 0.0100001) for sign in (1.0, -1.0)]  # near rest
    for load in loads:
        c_load = _doubles(parameter_values(load))
        for v in speeds:
            expected, got = load.resistance(v), lib.resistance_(c_load, v)
            assert struct.pack("<d", got) == struct.pack("<d", expected), (load, v, got, expected)
    message = ctypes.create_string_buffer(400)

    def same_verdict(cls, check, values):
        try:
            cls(*values)
            expected = None
        except ParameterError as exc:
            expected = str(exc)
        status = check(_doubles(values), message)
        assert (None if status == 0 else message.value.decode()) == expected

    for values in ([-1.0, 0, 0, 0], [0, float("nan"), -1, 0], [0, 0, 0, -1e-300], [0, 0, float("inf"), 0],
                   [1.0, 2.0, 3.0, 4.0]):
        same_verdict(LoadParams, lib.load_check_, values)
    for values in ([0.5, 0.95], [1.0, 1.0], [0.0, 0.5], [0.5, 1.0000000000000002], [float("nan"), 2.0],
                   [1e-300, -0.0], [0.5, 0.5], [0.6, 0.55], [0.94, 0.95]):
        same_verdict(FieldWeakeningParams, lib.weakening_check_, values)


#: the line-speed drive (1.5 kV DC link), the default one, and field weakening parameters that
#: reach each exit of the voltage-limit Newton (q_max fits; Newton; not even the flux fits)
FOCS = [FocParams(psi_r_ref=5.0, U_max=866.0254037844386), FocParams()]
WEAKENINGS = [None, FieldWeakeningParams(), FieldWeakeningParams(0.999, 1.0), FieldWeakeningParams(0.5, 0.505),
              FieldWeakeningParams(0.2, 0.3)]


def test_field_weakening_flux_command_torque_limit_and_a_sample_are_the_pythons(lib):
    machine = MachineParams()
    rng = random.Random(11)
    speeds = [0.0, -0.0, 1.0, -1.0, 43.0, 150.0, 409.0, 600.0, -600.0, 3000.0, 1e5, -1e7]
    speeds += [rng.uniform(-2000, 2000) for _ in range(60)]
    out = (ctypes.c_double * 9)()
    exits = set()
    for foc_params in FOCS:
        for weakening in WEAKENINGS:
            for omega in speeds:
                python = FieldOrientedControl(machine, foc_params, weakening)
                psi = python.flux_reference(omega) * rng.uniform(0.8, 1.2)
                python.reset_magnetised(psi)
                i_alpha, i_beta, T_e_ref = rng.uniform(-80, 80), rng.uniform(-80, 80), rng.uniform(-500, 500)
                expected = [python.flux_reference(omega), python.torque_limit(omega),
                            *python.sample(i_alpha, i_beta, omega, T_e_ref), *python.get_state(),
                            python.torque_limit(omega)]
                lib.foc_(_doubles(parameter_values(machine)), _doubles(parameter_values(foc_params)),
                         _doubles(parameter_values(weakening)) if weakening else None, psi, omega, i_alpha, i_beta,
                         T_e_ref, out)
                assert list(out) == expected, (foc_params, weakening, omega)
                if weakening is not None:
                    i_d, driving, braking = python._field_weakening(omega)
                    i_q_current = math.sqrt(max(foc_params.I_max ** 2 - i_d ** 2, 0.0))
                    exits.update("q_max" if q == i_q_current else "zero" if q == 0.0 else "newton"
                                 for q in (driving, braking))
    assert exits == {"q_max", "zero", "newton"}


def test_a_rig_step_with_the_train_load_is_the_pythons(lib):
    rig, contact = RigParams(), ContactParams()
    rng = random.Random(5)
    loads = [LoadParams(), LoadParams(1019.7162129779282, 17.0, 0.336, 0.017), LoadParams(0.0, 50.0, 0.0, 0.0)]
    conditions = [PolachCondition(0.55, 0.4, 0.6, 1.0, 0.4), PolachCondition(0.08, 0.4, 0.2, 1.0, 0.4)]
    out = (ctypes.c_double * 2)()
    message = ctypes.create_string_buffer(400)
    steps = failures = 0
    # a slipping start near standstill over a long step, without a near state: Newton does not converge
    failing = [(loads[1], conditions[0], (8.181744861089896, 1.4195903520784874, 43.91269415547629, 1e-3,
                                          24175.565273449756, -4735065.540196579))]
    cases = failing + [(load, cond, None) for load in loads for cond in conditions for _ in range(40)]
    for load, cond, case in cases:
        if case is None:
            w_m = rng.choice([0.0, rng.uniform(-700, 700)])
            w_r = w_m * rig.R_wheel / (rig.gear_ratio * rig.R_roller) * (1 + rng.uniform(-0.05, 0.05))
            T_e, h = rng.uniform(-400, 400), rng.choice([2.5e-5, 5e-5, 1e-4, 1e-3])
            T_rate, T_curvature = rng.uniform(-1e5, 1e5), rng.uniform(-1e7, 1e7)
        else:
            w_m, w_r, T_e, h, T_rate, T_curvature = case
        try:
            expected = RigIntegrator(rig, contact, load=load).step(cond, T_e, w_m, w_r, h, 0.0, T_rate,
                                                                   T_curvature)
        except SolverError as exc:  # (from a slipping start without a near state) the same words
            expected = str(exc)
        rig_values, contact_values = _doubles(parameter_values(rig)), _doubles(parameter_values(contact))
        status = lib.rig_step_(rig_values, contact_values, _doubles(parameter_values(load)),
                               _doubles(parameter_values(cond)), T_e, w_m, w_r, h, T_rate, T_curvature, out, message)
        got = tuple(out) if status == 0 else message.value.decode()
        assert got == expected, (load, cond, w_m, w_r, T_e, h)
        steps += status == 0
        failures += status != 0
    assert steps > 200 and failures > 0  # (the failure's message compared too)


# ---- under the sanitizers ---------------------------------------------------------------



#: each plant FMU as the line-speed scenario has it, driven at line speed: (parameters, inputs, output)
SANITIZED = {
    "TractionMotor": ({"field_weakening": True, "psi_r_ref": 5.0, "U_max": 866.0254037844386},
                      {"T_e_ref": 400.0, "omega_motor": 450.0}, "T_e_max"),
    "RollerRig": ({"torque_profile": 1, "omega_motor_start": 450.0, "vehicle_mass": 1019.7162129779282,
                   "resistance_A": 17.0, "resistance_B": 0.336, "resistance_C": 0.017},
                  {"T_e": 250.0, "T_e_mean": 250.0, "T_e_start": 250.0, "mu0": 0.08, "B": 0.2}, "resistance"),
}


@pytest.mark.parametrize("name", list(SANITIZED))
def test_the_load_and_field_weakening_run_clean_under_address_and_undefined_behaviour_sanitizers(tmp_path, name):
    host, variables = sanitized_fmu_host(tmp_path, name)
    parameters, inputs, output = SANITIZED[name]
    args = [*host, "200", "0.0001", str(variables[output].valueReference),
            *(host_argument(variables[n], v) for n, v in {**parameters, **inputs}.items())]
    result = subprocess.run(args, capture_output=True, text=True, env=SANITIZER_ENV)
    assert_sanitizer_clean(result)
    values = [float(line) for line in result.stdout.split()]
    assert len(values) == 200 and all(math.isfinite(v) and v > 0 for v in values)
    # a bad parameter: the failed initialisation and the refused step, clean too
    bad = {"TractionMotor": {"voltage_margin": 1.5}, "RollerRig": {"vehicle_mass": -1.0}}[name]
    result = subprocess.run([*args, *(host_argument(variables[n], v) for n, v in bad.items())], capture_output=True,
                            text=True, env=SANITIZER_ENV)
    assert result.returncode == 1 and "must be" in result.stderr, result.stderr
    assert "Sanitizer" not in result.stderr and "runtime error" not in result.stderr, result.stderr
