"""The C twin of the paper method's optimum creepage and torque limit (native/traction_physics/
optimum.c, readhesion.c) against polach.optimum_creepage and readhesion.py, bit for bit:

- optimum_creepage and the bounded Brent minimiser (scipy's _minimize_scalar_bounded, ported
  statement by statement): the same iterates (same evaluation count); other functions than the
  Polach curve: tests/controller/test_native_optimum.py;
- TorqueLimit.gamma_opt / limit and TorqueTrim.sample over random sequences;
- bad ReadhesionParams: the same ParameterError messages.

Moved from tests/controller/test_native_paper_method.py (the EKF's tests), with which it shares the C
wrapper, tests/controller/paper_method_lib.py.
"""
from __future__ import annotations

import math
import random

import pytest

from paper_method_lib import D, _contact, _doubles, _message, _readhesion, _rig, compile_paper_method
from native_lib import parameter_values
from traction_physics.parameters import ContactParams, ParameterError, RigParams
from traction_physics.polach import TABLE1, optimum_creepage, polach_force
from traction_physics.readhesion import ReadhesionParams, TorqueLimit, TorqueTrim


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return compile_paper_method(tmp_path_factory.mktemp("paper_method"))


# ---- optimum_creepage and the bounded minimiser -----------------------------------------------

SPEEDS = (0.2, 1.0, 10.0, 30.0)
GAMMA_MAX = (1.0, 0.3, 0.05, 2.0)


@pytest.mark.parametrize("name", sorted(TABLE1))
def test_optimum_creepage_is_pythons_bit_for_bit(lib, name):
    cond, contact, F_N = TABLE1[name], ContactParams(), RigParams().F_N
    out, message = (D * 2)(), _message()
    for V in SPEEDS:
        for gamma_max in GAMMA_MAX:
            expected = optimum_creepage(cond, contact, F_N, V, gamma_max)
            status = lib.optimum_(_doubles(parameter_values(cond)), _contact(contact),
                                  D(F_N), D(V), D(gamma_max), out, message)
            assert status == 0, message.value
            assert tuple(out) == expected, (V, gamma_max)


def test_the_bounded_minimiser_takes_scipys_iterates(lib):
    """Around the best grid point of each condition and speed, with several tolerances: the same
    minimiser, the same value and the same number of evaluations as scipy's."""
    from scipy.optimize import minimize_scalar

    contact, F_N = ContactParams(), RigParams().F_N
    rng = random.Random(11)
    out, message = (D * 4)(), _message()
    checked = 0
    for cond in TABLE1.values():
        for V in SPEEDS + (3.0, 20.0):
            lo, hi = math.log(1e-6), math.log(1.0)
            brackets = [(lo + (hi - lo) * a, lo + (hi - lo) * b) for a, b in ((0.5, 0.8), (0.0, 1.0), (0.3, 0.31))]
            brackets += [tuple(sorted((rng.uniform(lo, hi), rng.uniform(lo, hi)))) for _ in range(3)]
            for x1, x2 in brackets:
                for xatol in (1e-10, 1e-5, 1e-3):
                    def f(x, cond=cond, V=V):
                        return -polach_force(cond, contact, F_N, math.exp(x), V)
                    expected = minimize_scalar(f, bounds=(x1, x2), method="bounded", options={"xatol": xatol})
                    assert lib.bounded_(_doubles(parameter_values(cond)), _contact(contact),
                                        D(F_N), D(V), D(x1), D(x2), D(xatol), out, message) == 0
                    assert tuple(out) == (float(expected.x), float(expected.fun), expected.status, expected.nfev)
                    checked += 1
    assert checked == 4 * 6 * 6 * 3


def test_bad_optimum_arguments_give_pythons_messages(lib):
    cond, contact = TABLE1["dry"], ContactParams()
    out = (D * 2)()
    for V, gamma_max in ((0.0, 1.0), (-1.0, 1.0), (math.nan, 1.0), (10.0, 0.0), (10.0, 2.5), (10.0, math.nan)):
        with pytest.raises(ParameterError) as python:
            optimum_creepage(cond, contact, 1e4, V, gamma_max)
        message = _message()
        assert lib.optimum_(_doubles(parameter_values(cond)), _contact(contact), D(1e4),
                            D(V), D(gamma_max), out, message) == -1
        assert message.value.decode() == str(python.value)


# ---- the torque limit and the torque trim ------------------------------------------------------

@pytest.mark.parametrize("reference_speed", [10.0, 1.0, 30.0])
def test_the_torque_limit_is_pythons_bit_for_bit(lib, reference_speed):
    rig, contact = RigParams(), ContactParams()
    params = ReadhesionParams(reference_speed=reference_speed)
    python = TorqueLimit(rig, contact, params)
    message = _message()
    assert lib.limit_init_(_rig(rig), _contact(contact), _readhesion(params), message) == 0, message.value
    points = (D * 8)()
    lib.limit_points_(points)
    assert list(points) == python.mu0_points + python.gamma_points
    rng = random.Random(5)
    out = (D * 3)()
    mu0s = [0.03, 0.06, 0.3, 0.55, 0.01, 1.0, 0.2] + [rng.uniform(0.005, 1.1) for _ in range(3000)]
    for mu0 in mu0s:
        assert lib.gamma_opt_(D(mu0)) == python.gamma_opt(mu0)
        mu = mu0 * rng.uniform(0.4, 1.0)
        creepage = rng.choice([0.0, rng.uniform(-0.1, 0.1), rng.uniform(-1e-3, 1e-3)])
        force = rng.uniform(-3000.0, 3000.0)
        assert lib.limit_(D(mu), D(mu0), D(creepage), D(force), out, message) == 0
        assert tuple(out) == python.limit(mu, mu0, creepage, force), mu0
    assert lib.gamma_opt_(D(math.nan)) == python.gamma_opt(math.nan)
    with pytest.raises(ParameterError) as raised:
        python.limit(0.3, math.nan)
    assert lib.limit_(D(0.3), D(math.nan), D(0.0), D(0.0), out, message) == -1
    assert message.value.decode() == str(raised.value)


@pytest.mark.parametrize("params", [ReadhesionParams(), ReadhesionParams(torque_kp=0.5, torque_rate=2e4),
                                    ReadhesionParams(torque_kp=2.0, torque_ki=300.0, torque_rate=1e3,
                                                     sample_time=2e-4)])
def test_the_torque_trim_is_pythons_bit_for_bit(lib, params):
    python = TorqueTrim(params)
    lib.trim_init_(_readhesion(params))
    rng = random.Random(9)
    state = (D * 2)()
    for k in range(20000):
        limit = rng.choice([1000.0, rng.uniform(0.0, 800.0), 0.0])
        command = rng.choice([rng.uniform(-1.2, 1.2) * limit, limit, -limit, 0.0])
        estimated = command + rng.gauss(0.0, 5.0)
        assert lib.trim_sample_(D(command), D(estimated), D(limit)) == python.sample(command, estimated, limit), k
        lib.trim_state_(state)
        assert tuple(state) == (python.integ, python.last), k


BAD_READHESION = [{"reference_speed": 0.0}, {"reference_speed": math.nan}, {"reference_speed": -1.0},
                  {"torque_rate": -1.0}, {"torque_rate": math.inf}, {"torque_kp": -0.1}, {"torque_ki": math.nan},
                  {"torque_kp": -1.0, "torque_ki": -2.0}, {"sample_time": 0.0}, {"sample_time": math.nan}]


@pytest.mark.parametrize("changes", BAD_READHESION)
def test_bad_readhesion_params_give_pythons_message(lib, changes):
    with pytest.raises(ParameterError) as python:
        ReadhesionParams(**changes)
    default = ReadhesionParams()
    values = _doubles(changes.get(n, getattr(default, n)) for n in ("reference_speed", "torque_kp", "torque_ki",
                                                                     "torque_rate", "sample_time"))
    message = _message()
    assert lib.readhesion_check_(values, message) == -1
    assert message.value.decode() == str(python.value)
    assert lib.limit_init_(_rig(RigParams()), _contact(ContactParams()), values, message) == -1
    assert message.value.decode() == str(python.value)
