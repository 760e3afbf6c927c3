"""The speed reference (the controller's input omega_roller, read with speed_reference: the
robust EKF's second measurement, SlipObserver.update_reference) in the native (C) controller,
back to back with the Python one bit for bit.

- The line-speed scenario (scenarios/line-speed.yaml sets speed_reference and connects
  rig.omega_roller to controller.omega_roller; its noisy, quantised sensors, the roller speed
  through the speed sensor's model after the motor speed's noise) run in a scratch copy of the
  project: ``cosim run --native --stop-time 3`` against the all-Python run, every column of the
  CSV identical, as recorded and with a model error of the train's inertia
  (``--set controller.model_J_roller=45.851``).
- Recorded inputs: the scenario's controller inputs at every step (a run of the scenario
  recording them every 1e-4 s; the closed loop is bit for bit, so either build's run records
  the same) through 2.5 s, past the start of the low-adhesion patch at 2 s, replayed through
  fmpy into both controller FMUs: every output at every step identical.
- Function by function (as tests/controller/test_native_robust_controller.py does): the slip observer's
  update_reference on a driven wheel whose friction drops (its gate, driven and idle, and the
  consider-state Joseph form), and the whole robust controller with a speed reference on the
  recorded excerpt of tests/controller/reference_data (with noise, and with repeated inputs).
"""
import ctypes
import random
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from controller_replay_util import replay_outputs
from native_lib import SANITIZER_ENV, assert_sanitizer_clean, host_argument, sanitized_fmu_host
from scenario_util import PROJECT
from test_native_robust_controller import (CONTACT, ESTIMATES, LIMIT, MACHINE, OUTPUTS, RIG, SPEED, D, _array,
                                           _fields, _python_observer_outputs, _python_outputs, _recorded, _setup,
                                           _tuning_values, robust_library)
from traction_physics.clarke import abc_to_alpha_beta
from traction_physics.parameters import ContactParams, RigParams
from traction_physics.robust_controller import RobustController
from traction_physics.slip_observer import S, SlipObserver, SlipObserverTuning

STOP_TIME = 2.4  # the closed loop: dry rail, then 0.4 s into the low-adhesion patch at 2 s
REPLAY_TIME = 2.5  # the recorded inputs: through the start of the patch
MODEL_ERROR = "controller.model_J_roller=45.851"  # the train's inertia 10 % above the scenario's 41.683
SCENARIO = PROJECT / "scenarios" / "line-speed.yaml"


# ---- the line-speed scenario, closed loop and recorded inputs -------------------------------

@pytest.fixture(scope="module")
def line_speed(tmp_path_factory, built_fmus, native_fmus):
    """A scratch copy of the project (its scenarios, the session's FMUs as fmus/ and fmus/native/,
    so that no run builds) and the line-speed runs in it, all at once (two Python runs in
    parallel): {name: CSV}, and the scenario a recording at every controller step."""
    root = tmp_path_factory.mktemp("speed_reference")
    shutil.copytree(SCENARIO.parent, root / "scenarios")
    (root / "fmus" / "native").mkdir(parents=True)
    for name, path in built_fmus.items():
        shutil.copyfile(path, root / "fmus" / f"{name}.fmu")
    for name, path in native_fmus.items():
        shutil.copyfile(path, root / "fmus" / "native" / f"{name}.fmu")
    scenario = root / "scenarios" / "line-speed.yaml"
    doc = yaml.safe_load(scenario.read_text())
    doc["output"].update(interval=doc["fmus"]["controller"]["step"], variables=["controller.*"])
    recording = root / "scenarios" / "line-speed-recording.yaml"
    recording.write_text(yaml.safe_dump(doc, sort_keys=False))
    out = root / "runs"
    runs = {"python": (scenario, [], STOP_TIME), "native": (scenario, ["--native"], STOP_TIME),
            "python, model error": (scenario, ["--set", MODEL_ERROR], STOP_TIME),
            "native, model error": (scenario, ["--native", "--set", MODEL_ERROR], STOP_TIME),
            "recording": (recording, ["--native"], REPLAY_TIME)}
    started = {}
    for name, (path, options, stop_time) in runs.items():
        csv = out / f"{name.replace(', ', '-').replace(' ', '-')}.csv"
        started[name] = csv, subprocess.Popen(
            [sys.executable, "-m", "cosim.cli", "run", str(path), *options, "--stop-time", str(stop_time),
             "--out", str(csv), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    csvs = {}
    for name, (csv, process) in started.items():
        _, stderr = process.communicate(timeout=300)
        assert process.returncode == 0, f"{name}: {stderr}"
        csvs[name] = csv
    csvs["scenario"], csvs["recording scenario"] = scenario, recording
    return csvs


def _assert_identical(python: Path, native: Path) -> pd.DataFrame:
    """Every column of the two CSVs identical (the files byte for byte); the native run's frame."""
    a, b = pd.read_csv(python), pd.read_csv(native)
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    differing = [c for c in a.columns if not a[c].equals(b[c])]
    assert not differing, f"not bit for bit: {differing}"
    assert python.read_bytes() == native.read_bytes()
    return b


def test_line_speed_with_the_speed_reference_all_native_is_bit_for_bit(line_speed):
    """``cosim run scenarios/line-speed.yaml --native --stop-time 3`` against all-Python."""
    assert yaml.safe_load(line_speed["scenario"].read_text())["fmus"]["controller"]["parameters"][
        "speed_reference"] is True
    native = _assert_identical(line_speed["python"], line_speed["native"])
    assert native["time"].iloc[-1] == pytest.approx(STOP_TIME)
    patch = native[native["rig.mu0"] < native["rig.mu0"].iloc[0]]
    assert len(patch) > 300 and patch["rig.creepage"].abs().max() > 0.01  # into the low-adhesion patch
    assert not native["controller.omega_roller"].equals(native["controller.omega_motor"])  # the roller's speed


def test_line_speed_with_a_model_error_all_native_is_bit_for_bit(line_speed):
    """The same with the train's inertia 10 % off in the controller's model."""
    native = _assert_identical(line_speed["python, model error"], line_speed["native, model error"])
    nominal = pd.read_csv(line_speed["native"])
    assert not native["controller.T_e_ref"].equals(nominal["controller.T_e_ref"])  # the error took effect


def test_the_native_controller_with_the_speed_reference_gives_pythons_outputs_on_recorded_inputs(
        line_speed, built_fmus, native_fmus):
    """The scenario's controller inputs, omega_roller among them, replayed into both builds
    through fmpy (its parameters: the speed reference, the noisy, quantised sensors): every
    output at every step identical. Without the speed reference the outputs differ: it is read."""
    scenario, csv = line_speed["recording scenario"], line_speed["recording"]
    assert "controller.omega_roller" in pd.read_csv(csv, nrows=1).columns
    python = replay_outputs(built_fmus["ReadhesionController"], scenario, csv)
    native = replay_outputs(native_fmus["ReadhesionController"], scenario, csv)
    assert len(python["T_e_ref"]) == round(REPLAY_TIME / 1e-4) + 1  # the initial outputs, then every step
    differing = {name: int(np.flatnonzero(python[name] != native[name])[0])
                 for name in python if not np.array_equal(python[name], native[name])}
    assert not differing, f"outputs not bit for bit (first step): {differing}"
    assert np.abs(python["creepage_est"]).max() > 0.005 and python["readhesion_active"].any()
    without = replay_outputs(native_fmus["ReadhesionController"], scenario, csv, {"speed_reference": False},
                             stop_step=2000)
    assert not np.array_equal(without["creepage_est"], native["creepage_est"][:len(without["creepage_est"])])


# ---- function by function ------------------------------------------------------------------

@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    """tests/controller/test_native_robust_controller.py's wrapper of the C modules (its update_reference and
    controller_sample with a reference among them)."""
    return robust_library(tmp_path_factory.mktemp("speed_reference"))


def test_the_slip_observers_update_reference_is_pythons_bit_for_bit(lib):
    """A wheel quiet, driven, slipping on a friction drop and braking, its motor speed and its
    roller speed measured (noise, and now and then a roller reading off by far more than its
    noise): after each update and each update_reference, every state value, estimate and the
    innovation identical. Both of the gate's branches (idle: the momentum's variance; driven:
    the slip's, by H_reference[S] ** 2 = rho ** 2) and the consider-state Joseph form with the
    reference's variance are taken."""
    rng = random.Random(7)
    rig, contact, tuning = RigParams(), ContactParams(), SlipObserverTuning()
    python = SlipObserver(rig, contact, 1e-4, tuning)
    message = ctypes.create_string_buffer(600)
    assert lib.observer_init(_array(_fields(rig, RIG)), _array(_fields(contact, CONTACT)), 1e-4,
                             _array(_tuning_values(tuning)), message) == 0, message.value
    python.reset(6.0)
    lib.observer_reset(6.0)
    roller_per_R, rho = python._roller_per_R, python._rho
    out = (D * (SlipObserver.STATE_SIZE + len(ESTIMATES) + 4))()  # + refitted, driven, innovation and its std
    omega_c, slip = 6.0, 0.0
    seen = {"idle gate": 0, "driven gate": 0, "Joseph form": 0, "after a refit": 0, "references": 0}
    for k in range(2000):
        phase = (k // 250) % 4  # quiet, driving, slipping (a friction drop), braking
        torque = (0.0, 300.0, 300.0, -250.0)[phase] + rng.gauss(0.0, 2.0)
        slip = slip + 0.02 + rng.uniform(0, 0.01) if phase == 2 else 0.7 * slip
        gain = 1e-4 * torque / python.J
        omega_c += gain
        z = omega_c + (1.0 - rho) * slip + rng.gauss(0.0, 1e-3)
        gain_variance = (0.03 * gain) ** 2
        python.predict(gain, 1e-4, gain_variance, torque)
        lib.observer_predict(gain, 1e-4, gain_variance, torque)
        python.update(z)
        lib.observer_update(z, out)
        assert list(out) == _python_observer_outputs(python), f"update, sample {k}"
        if rng.random() < 0.1:  # a sample without a roller reading
            continue
        roller = (omega_c - rho * slip) * roller_per_R + rng.gauss(0.0, 1e-3)
        if rng.random() < 0.05:
            roller += rng.choice([-1, 1]) * rng.uniform(0.01, 0.2)  # far off: the gate
        r_roller = rng.choice([1e-6, 2.5e-5, 1e-4, rng.uniform(1e-7, 1e-3)])
        residual, S_var = python._innovation(roller / roller_per_R, python._H_reference,
                                             r_roller / (roller_per_R * roller_per_R))
        if residual * residual > tuning.innovation_gate * S_var:
            seen["idle gate" if abs(python._record.torque) < tuning.idle_torque else "driven gate"] += 1
        seen["Joseph form"] += not python.driven
        seen["after a refit"] += python.refitted
        seen["references"] += 1
        python.update_reference(roller, r_roller)
        lib.observer_update_reference(roller, r_roller, out)
        assert list(out) == _python_observer_outputs(python), f"update_reference, sample {k}"
    assert python._H_reference[S] == -rho
    assert all(seen.values()), seen


def _feed(samples, roller_per_R, noise=None, seed=0):
    """(omega_ref, omega, i_alpha, i_beta, u_alpha, u_beta, fresh, omega_roller) per sample as the
    FMU's _sample makes them: fresh from the raw inputs (not the roller's), the sensor noise of
    the currents, voltages, motor speed, then the roller speed's (with the speed's), then Clarke.
    The recorded excerpt has no roller speed: the motor speed at the roller, lagging by 20 ms."""
    rng = random.Random(seed)
    last, fed, roller = None, [], samples[0][1] * roller_per_R
    for omega_ref, omega, *rest in samples:
        inputs = (omega, *rest)
        fresh = inputs != last
        last = inputs
        roller += 0.005 * (omega * roller_per_R - roller)
        measured = roller
        i_abc, u_abc = rest[:3], rest[3:]
        if noise:
            i_abc = [i + rng.gauss(0.0, noise[0]) for i in i_abc]
            u_abc = [u + rng.gauss(0.0, noise[1]) for u in u_abc]
            omega = omega + rng.gauss(0.0, noise[2])
            measured = roller + rng.gauss(0.0, noise[2])
        fed.append((omega_ref, omega, *abc_to_alpha_beta(*i_abc), *abc_to_alpha_beta(*u_abc), fresh, measured))
    return fed


@pytest.mark.parametrize("case", ["noisy", "noisy, repeated inputs", "ideal sensors"])
def test_the_robust_controller_with_a_speed_reference_is_pythons_bit_for_bit(lib, case):
    """RobustController.sample with a reference (the roller speed and its variance, corrected in
    a fresh sample after the motor speed) on the recorded slip episode: every output and every
    state value at every sample identical. With repeated inputs the plant steps every other
    sample (the second not fresh: the reference waits with the rest)."""
    samples = _recorded()
    if "repeated" in case:
        samples = [row for row in samples[::2] for _ in range(2)]
    noise = None if case == "ideal sensors" else (0.5, 2.0, 2e-3)
    setup = _setup(noise[0], noise[2]) if noise else _setup()
    machine, rig, contact, speed, tuning, limit = setup
    fed = _feed(samples, rig.R_wheel / (rig.gear_ratio * rig.R_roller), noise, seed=42)
    python = RobustController(machine, rig, contact, speed, tuning, limit)
    plain = RobustController(machine, rig, contact, speed, tuning, limit)  # no reference, for comparison
    message = ctypes.create_string_buffer(600)
    assert lib.controller_init(_array(_fields(machine, MACHINE)), _array(_fields(rig, RIG)),
                               _array(_fields(contact, CONTACT)), _array(_fields(speed, SPEED)),
                               _array(_tuning_values(tuning)), _array(_fields(limit, LIMIT)), None, message) == 0
    out, state = (D * len(OUTPUTS))(), (D * RobustController.STATE_SIZE)()
    rows_c, rows_py, moved = [], [], False
    for k, (omega_ref, omega, ia, ib, ua, ub, fresh, roller) in enumerate(fed):
        reference = (roller, tuning.r_speed)
        decision = python.sample(omega_ref, omega, ia, ib, ua, ub, fresh, True, reference)
        lib.controller_sample(omega_ref, omega, ia, ib, ua, ub, fresh, True, _array(reference), out)
        rows_py.append(_python_outputs(python, decision))
        rows_c.append(list(out))
        lib.controller_state(state)
        assert list(state) == python.get_state(), f"state at sample {k}"
        moved |= plain.sample(omega_ref, omega, ia, ib, ua, ub, fresh, True).command != decision.command
    c, py = np.array(rows_c), np.array(rows_py)
    differing = [OUTPUTS[j] for j in range(len(OUTPUTS)) if not np.array_equal(c[:, j], py[:, j])]
    assert not differing, f"not bit for bit: {differing}"
    assert moved  # the reference changed the commands
    if "repeated" in case:
        assert sum(not f[6] for f in fed) == len(fed) // 2


# ---- under the sanitizers (native_lib.sanitized_fmu_host) --------------------------------

def test_the_speed_reference_runs_clean_under_address_and_undefined_behaviour_sanitizers(tmp_path):
    """The controller FMU built with -fsanitize=address,undefined, the line-speed scenario's
    parameters (the speed reference, the noisy sensors), moving inputs: every sample fresh, the
    roller speed corrected each time; no sanitizer report, the commands finite."""
    host, variables = sanitized_fmu_host(tmp_path, "ReadhesionController")
    parameters = yaml.safe_load(SCENARIO.read_text())["fmus"]["controller"]["parameters"]
    assert parameters["speed_reference"] is True
    # about the scenario at 2 s: 450 rad/s, the roller 1 % behind the wheel, accelerating, 50 A, 400 V
    inputs = {"omega_ref": (600.0, 0.0), "omega_motor": (450.0, 30.0), "omega_roller": (330.0, 22.0),
              "i_a": (50.0, 100.0), "i_b": (-25.0, -300.0), "i_c": (-25.0, 200.0),
              "u_a": (400.0, 1000.0), "u_b": (-200.0, -2000.0), "u_c": (-200.0, 1000.0)}
    args = [*host, "300", "0.0001", str(variables["T_e_ref"].valueReference),
            *(host_argument(variables[n], v) for n, v in parameters.items()),
            *(host_argument(variables[n], v, slope) for n, (v, slope) in inputs.items())]
    result = subprocess.run(args, capture_output=True, text=True, env=SANITIZER_ENV)
    assert_sanitizer_clean(result)
    values = [float(line) for line in result.stdout.split()]
    assert len(values) == 300 and all(np.isfinite(values)) and len(set(values)) > 100
    without = subprocess.run([*args, host_argument(variables["speed_reference"], False)], capture_output=True,
                             text=True, env=SANITIZER_ENV)
    assert without.returncode == 0 and "Sanitizer" not in without.stderr, without.stderr
    assert [float(line) for line in without.stdout.split()] != values  # the reference was read
