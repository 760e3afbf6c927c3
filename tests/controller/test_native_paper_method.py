"""The C twin of the controller's paper method's EKF (native/traction_physics/estimator.c)
against estimator.py (its optimum creepage and torque limit: tests/controller/test_native_paper_limits.py;
the C wrapper both call: tests/controller/paper_method_lib.py).

- the EKF: fed with the inputs the Python controller sampled in a real run of
  scenarios/paper-method.yaml, compared at every step (x, P, estimates, episode peak). The C
  writes numpy's small matrix products (F P F^T, P H^T, the 3x3 batch's gain) as plain loops
  in ascending order, so it may differ from numpy's BLAS in the last bits there; everything
  else is the Python's arithmetic;
- get_state / set_state / is_finite, and a byte-wise copy of the C filter (the FMU state);
- a bad EKF tuning or model: the same ParameterError messages.

The recorded inputs, tests/controller/reference_data/paper-method-controller-inputs.npz, were made by

    cosim run --out /tmp/pm/paper-method.csv scenarios/paper-method.yaml
    PYTHONPATH=pythonfmu_src:tests python tests/controller/test_native_paper_method.py /tmp/pm/paper-method.csv

(see ``record`` below): the controller's inputs (omega_motor, i_a, i_b, i_c, u_a, u_b, u_c) of
three segments: the first 600 samples (the filter started), and 800 and 2000 samples around
the slip episodes at 1.5 s (dry to wet) and 2.5 s (low friction), where the saturation and
innovation gates act and mu0 is learnt, each with the Python filter's state at the segment's
start from a replay of the whole run (a replay that reproduces the controller's recorded
estimates exactly: sample k of the controller reads the CSV's row k + 1).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from paper_method_lib import (D, TUNING_FIELDS, _contact, _doubles, _machine, _message, _rig, _tuning,
                              _tuning_values, compile_paper_method)
from traction_physics.clarke import abc_to_alpha_beta
from traction_physics.estimator import N, EkfTuning, ExtendedKalmanFilter
from traction_physics.parameters import ContactParams, MachineParams, ParameterError, RigParams

DATA = Path(__file__).parent / "reference_data" / "paper-method-controller-inputs.npz"
INPUTS = ["controller.omega_motor", "controller.i_a", "controller.i_b", "controller.i_c", "controller.u_a",
          "controller.u_b", "controller.u_c"]
#: segment -> (first sample, number of samples); sample k is the CSV's row k + 1
SEGMENTS = {"start": (0, 600), "dry_to_wet": (14950, 800), "low": (24950, 2000)}
SAMPLE_TIME = 1e-4
STATE_SIZE = ExtendedKalmanFilter.STATE_SIZE
@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return compile_paper_method(tmp_path_factory.mktemp("paper_method"))


# ---- the EKF ---------------------------------------------------------------------------------

def _python_filter():
    return ExtendedKalmanFilter(MachineParams(), RigParams(), ContactParams(), EkfTuning())


def _c_filter(lib):
    message = _message()
    assert lib.ekf_init_(_machine(MachineParams()), _rig(RigParams()), _contact(ContactParams()),
                         _tuning(EkfTuning()), message) == 0, message.value


def _c_state(lib) -> np.ndarray:
    out = (D * STATE_SIZE)()
    lib.ekf_get_state_(out)
    return np.array(out)


def _sample_inputs(row):
    omega, i_a, i_b, i_c, u_a, u_b, u_c = (float(v) for v in row)
    return omega, abc_to_alpha_beta(i_a, i_b, i_c), abc_to_alpha_beta(u_a, u_b, u_c)


def _run(lib, segment: str, data):
    """Both filters through one recorded segment; (python states, C states, python estimates,
    C estimates) per sample, states as get_state gives them."""
    inputs = data[segment]
    python = _python_filter()
    _c_filter(lib)
    start = segment == "start"
    if not start:
        state = data[f"{segment}_state"]
        python.set_state(state.tolist())
        assert lib.ekf_set_state_(_doubles(state), _message()) == 0
    L_m = MachineParams().L_m
    message, out = _message(), (D * 6)()
    states_py, states_c, est_py, est_c = [], [], [], []
    for k, row in enumerate(inputs):
        omega, (i_alpha, i_beta), (u_alpha, u_beta) = _sample_inputs(row)
        if start and k == 0:  # the drive magnetised the machine: steady-state flux L_m i
            python.start(i_alpha, i_beta, L_m * i_alpha, L_m * i_beta, omega)
            lib.ekf_start_(D(i_alpha), D(i_beta), D(L_m * i_alpha), D(L_m * i_beta), D(omega))
        else:
            python.predict(u_alpha, u_beta, SAMPLE_TIME)  # eq. 3-5, 3-6
            assert lib.ekf_predict_(D(u_alpha), D(u_beta), D(SAMPLE_TIME), message) == 0, message.value
        python.update(i_alpha, i_beta, omega)  # eq. 3-7 to 3-9
        assert lib.ekf_update_(D(i_alpha), D(i_beta), D(omega), message) == 0, message.value
        est_py.append(tuple(python.estimates(i_alpha, i_beta)))
        assert lib.ekf_estimates_(D(i_alpha), D(i_beta), out, message) == 0, message.value
        est_c.append(tuple(out))
        states_py.append(python.get_state())
        states_c.append(_c_state(lib))
    return np.array(states_py), np.array(states_c), np.array(est_py), np.array(est_c)


def _relative_to_range(python: np.ndarray, c: np.ndarray) -> np.ndarray:
    """|C - Python| of each column over the run, relative to the column's range over the run (its
    largest magnitude where it does not move)."""
    span = python.max(axis=0) - python.min(axis=0)
    span = np.where(span > 0, span, np.abs(python).max(axis=0))
    span = np.where(span > 0, span, 1.0)
    return np.abs(c - python).max(axis=0) / span


@pytest.fixture(scope="module")
def recorded():
    with np.load(DATA) as data:
        return {k: data[k] for k in data.files}


@pytest.fixture(scope="module")
def runs(lib, recorded):
    return {segment: _run(lib, segment, recorded) for segment in SEGMENTS}


ESTIMATES = ("T_e", "creepage", "creep_force", "mu", "mu0", "omega_roller")


@pytest.mark.parametrize("segment", list(SEGMENTS))
def test_the_ekf_follows_the_python_through_a_recorded_run(runs, segment):
    states_py, states_c, est_py, est_c = runs[segment]
    x = _relative_to_range(states_py[:, :N], states_c[:, :N])
    P = _relative_to_range(states_py[:, N:N + N * N], states_c[:, N:N + N * N])
    est = _relative_to_range(est_py, est_c)
    peak_py, peak_c = states_py[:, -2], states_c[:, -2]
    report = (f"{segment}: worst |C - Python| / range: x {x.max():.3g}, P {P.max():.3g}, estimates "
              + ", ".join(f"{n} {v:.3g}" for n, v in zip(ESTIMATES, est))
              + f"; samples with x bit for bit: {np.mean(np.all(states_py[:, :N] == states_c[:, :N], axis=1)):.0%}")
    print(report)
    assert x.max() < 1e-9 and est.max() < 1e-9, report
    assert P.max() < 1e-9, report
    assert np.array_equal(states_py[:, -1], states_c[:, -1])  # the sample count
    assert np.allclose(peak_c, peak_py, rtol=1e-9, atol=0.0), report  # the slip episode's peak
    if segment != "start":
        assert np.any(peak_py > 0)  # the saturation gate opened: mu0 was learnt
        assert np.ptp(est_py[:, 4]) > 0.01


class _AscendingLoops:
    """numpy with ``dot`` as the C writes its matrix products: plain loops summing over k in
    ascending order from 0.0, every product rounded (no FMA)."""

    def __getattr__(self, name):
        return getattr(np, name)

    @staticmethod
    def dot(a, b, out=None):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        left = a if a.ndim == 2 else a[None, :]
        right = b if b.ndim == 2 else b[:, None]
        total = np.zeros((left.shape[0], right.shape[1]))
        for k in range(left.shape[1]):
            total = total + left[:, k:k + 1] * right[k:k + 1, :]
        total = total[0] if a.ndim == 1 else total[:, 0] if b.ndim == 1 else total
        if out is None:
            return total
        out[...] = total
        return out


@pytest.mark.parametrize("segment", list(SEGMENTS))
def test_with_numpys_products_as_plain_loops_the_ekf_is_pythons_bit_for_bit(lib, recorded, monkeypatch, segment):
    """The differences above are numpy's BLAS alone: with its dot replaced by the C's loops, the
    Python filter and the C one agree to the last bit in every state, covariance and estimate."""
    import traction_physics.estimator as estimator

    monkeypatch.setattr(estimator, "np", _AscendingLoops())
    states_py, states_c, est_py, est_c = _run(lib, segment, recorded)
    assert np.array_equal(states_py, states_c) and np.array_equal(est_py, est_c)


def test_get_state_set_state_and_a_bytewise_copy_round_trip(lib, recorded):
    """The C filter's get_state after set_state gives back the values; a byte-wise copy of the
    struct (the FMU state) continues exactly as the original; a Python state taken mid-run and set
    into C continues as the Python does."""
    _c_filter(lib)
    state = recorded["low_state"]
    assert lib.ekf_set_state_(_doubles(state), _message()) == 0
    assert np.array_equal(_c_state(lib), state)
    assert lib.ekf_is_finite_() == 1
    inputs = recorded["low"]
    message, out = _message(), (D * 6)()

    def step(row):
        omega, (i_alpha, i_beta), (u_alpha, u_beta) = _sample_inputs(row)
        assert lib.ekf_predict_(D(u_alpha), D(u_beta), D(SAMPLE_TIME), message) == 0
        assert lib.ekf_update_(D(i_alpha), D(i_beta), D(omega), message) == 0
        assert lib.ekf_estimates_(D(i_alpha), D(i_beta), out, message) == 0
        return _c_state(lib), tuple(out)

    for row in inputs[:100]:
        step(row)
    lib.ekf_save_()
    first = [step(row) for row in inputs[100:300]]
    lib.ekf_restore_()
    second = [step(row) for row in inputs[100:300]]
    assert all(np.array_equal(a[0], b[0]) and a[1] == b[1] for a, b in zip(first, second))
    # get_state / set_state: the same continuation from the values (set_state forgets the
    # posterior mu, which the next prediction recomputes at the same x: the same value)
    lib.ekf_restore_()
    values = _c_state(lib)
    _c_filter(lib)
    lib.ekf_set_state_(_doubles(values), message)
    lib.ekf_predict_(D(0.0), D(0.0), D(SAMPLE_TIME), message)  # sets the force column, as the saved one had
    lib.ekf_set_state_(_doubles(values), message)
    third = [step(row) for row in inputs[100:300]]
    assert all(np.array_equal(a[0], b[0]) and a[1] == b[1] for a, b in zip(first, third))


@pytest.mark.filterwarnings("ignore:overflow encountered")
def test_is_finite_and_set_state_refusals_are_pythons(lib, recorded):
    python = _python_filter()
    _c_filter(lib)
    state = recorded["low_state"].tolist()
    for k, bad in [(3, math.inf), (20, math.nan), (N + N * N, math.inf), (5, 1e308), (9, -1e308)]:
        values = list(state)
        values[k] = bad
        if k == 5:
            values[6] = 1e308  # x sums past the largest float: numpy's sum overflows, is_finite is false
        python.set_state(values)
        assert lib.ekf_set_state_(_doubles(values), _message()) == 0
        assert lib.ekf_is_finite_() == int(python.is_finite()), k
    for count in (math.nan, math.inf):
        values = list(state)
        values[-1] = count
        with pytest.raises((ValueError, OverflowError)) as raised:
            python.set_state(values)
        message = _message()
        assert lib.ekf_set_state_(_doubles(values), message) == -1
        assert message.value.decode() == str(raised.value)


def test_a_state_whose_mu0_is_not_a_number_is_refused_as_python_does(lib, recorded):
    state = recorded["low_state"].tolist()
    state[7] = math.nan
    python = _python_filter()
    python.set_state(state)
    with pytest.raises(ParameterError) as raised:
        python.estimates(1.0, 2.0)
    _c_filter(lib)
    lib.ekf_set_state_(_doubles(state), _message())
    message = _message()
    assert lib.ekf_estimates_(D(1.0), D(2.0), (D * 6)(), message) == -1
    assert message.value.decode() == str(raised.value)
    for call in (lambda: lib.ekf_predict_(D(1.0), D(2.0), D(SAMPLE_TIME), message),
                 lambda: lib.ekf_update_(D(1.0), D(2.0), D(3.0), message)):
        message.value = b""
        assert call() == -1
        assert message.value.decode() == str(raised.value)


# ---- parameter errors ------------------------------------------------------------------------

BAD_TUNINGS = [
    {"q": (1e-6,) * 7 + (math.nan,)}, {"r": (1e-2, math.inf, 1e-6)}, {"p0": (1e-2,) * 8},
    {"mu0_range": (0.01, math.nan)}, {"q": (1e-6, 0.0) + (1e-6,) * 6}, {"r": (1e-2, 1e-2, -1e-6)},
    {"p0": (1e-2,) * 7 + (0.0,)}, {"gate_sigmas": -1.0}, {"gate_sigmas": math.inf}, {"r_creep_law": 0.0},
    {"mu0_variance_max": math.nan}, {"saturation_gate": -3.0}, {"innovation_gate": math.inf},
    {"mu0_range": (0.0, 1.0)}, {"mu0_range": (0.5, 0.5)}, {"mu0_start": 1.5}, {"mu0_start": math.nan},
    {"mu0_start": 0.005}, {"q": (1e-6,) * 6 + (10.0, 1e-4)}, {"r_creep_law": 1e4},
]


@pytest.mark.parametrize("changes", BAD_TUNINGS)
def test_a_bad_ekf_tuning_gives_pythons_message(lib, changes):
    default = EkfTuning()
    fields = {name: getattr(default, name) for name in TUNING_FIELDS} | changes
    message = _message()
    try:
        EkfTuning(**changes)
    except ParameterError as error:
        assert lib.tuning_check_(_doubles(_tuning_values(fields)), message) == -1
        assert message.value.decode() == str(error)
        assert lib.ekf_init_(_machine(MachineParams()), _rig(RigParams()), _contact(ContactParams()),
                             _doubles(_tuning_values(fields)), message) == -1
        assert message.value.decode() == str(error)
    else:  # a good one (the list holds a few, and lengths C cannot get wrong)
        assert lib.tuning_check_(_doubles(_tuning_values(fields)), message) == 0


def test_the_default_tuning_is_pythons(lib):
    assert lib.size_of_tuning_() == len(_tuning_values({n: getattr(EkfTuning(), n) for n in TUNING_FIELDS}))
    out = (D * lib.size_of_tuning_())()
    lib.ekf_default_tuning_(out)
    assert list(out) == _tuning_values({n: getattr(EkfTuning(), n) for n in TUNING_FIELDS})


def test_a_bad_model_is_refused_with_the_dataclasses_message(lib):
    with pytest.raises(ParameterError) as python:
        RigParams(J_roller=-1.0)
    bad = _doubles((RigParams().R_wheel, RigParams().R_roller, RigParams().gear_ratio, RigParams().J_motor,
                    RigParams().J_wheel, -1.0, RigParams().F_N))
    message = _message()
    assert lib.ekf_init_(_machine(MachineParams()), bad, _contact(ContactParams()), _tuning(EkfTuning()),
                         message) == -1
    assert message.value.decode() == str(python.value)


# ---- making the recorded inputs ----------------------------------------------------------------

def record(csv_path: str) -> None:
    """Replay the Python filter through the controller's inputs of a paper-method run (the CSV of
    ``cosim run scenarios/paper-method.yaml``, every sample recorded), check that it gives the
    controller's recorded estimates, and store the segments with the filter's state at each
    segment's start."""
    import pandas as pd

    frame = pd.read_csv(csv_path)
    inputs = frame[INPUTS].to_numpy()[1:]  # the controller's sample k reads row k + 1
    recorded = frame[["controller.T_e_est", "controller.creepage_est", "controller.mu0_est"]].to_numpy()[1:]
    python = _python_filter()
    L_m = MachineParams().L_m
    starts = {first: name for name, (first, _) in SEGMENTS.items()}
    out = {}
    last = max(first + n for first, n in SEGMENTS.values())
    for k, row in enumerate(inputs[:last]):
        if k in starts and starts[k] != "start":
            out[f"{starts[k]}_state"] = np.array(python.get_state())
        omega, (i_alpha, i_beta), (u_alpha, u_beta) = _sample_inputs(row)
        if k == 0:
            python.start(i_alpha, i_beta, L_m * i_alpha, L_m * i_beta, omega)
        else:
            python.predict(u_alpha, u_beta, SAMPLE_TIME)
        python.update(i_alpha, i_beta, omega)
        est = python.estimates(i_alpha, i_beta)
        assert (est.T_e, est.creepage, est.mu0) == tuple(recorded[k]), k
    for name, (first, n) in SEGMENTS.items():
        out[name] = inputs[first:first + n]
    np.savez_compressed(DATA, **out)
    print(f"wrote {DATA}")


if __name__ == "__main__":  # PYTHONPATH=pythonfmu_src:tests python tests/controller/test_native_paper_method.py CSV
    record(sys.argv[1])
