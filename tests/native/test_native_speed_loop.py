"""The C speed loop (speed_control.c, tp_speed_loop) against speed_control.py and
parameters.speed_loop, bit for bit, over random sequences with moving limits."""
import ctypes
import random

import pytest

from native_lib import compile_physics
from traction_physics.parameters import ParameterError, RigParams, SpeedLoopParams, speed_loop
from traction_physics.speed_control import SpeedController

WRAPPER = r"""
#include "traction_physics/speed_control.h"
static SpeedController s;
int loop_(double h, double T_max, double J, double bw, double K_p, double K_i, double* out, char* message) {
    tp_error err;
    SpeedLoopParams p;
    if (tp_speed_loop(h, T_max, J, bw, K_p, K_i, &p, &err)) {
        for (int k = 0; k < 200 && (message[k] = err.message[k]); ++k) {}
        return -1;
    }
    out[0] = p.K_p; out[1] = p.K_i; out[2] = p.T_max; out[3] = p.sample_time;
    tp_speed_controller_init(&s, &p);
    return 0;
}
double sample_(double ref, double omega, double braking, double driving) {
    return tp_speed_controller_sample(&s, ref, omega, braking, driving);
}
double unlimited_(void) { return s.unlimited; }
double integ_(void) { return s.integ; }
"""


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    library = compile_physics(tmp_path_factory.mktemp("speed"), ("errors", "parameters", "speed_control"), WRAPPER)
    for name in ("sample_", "unlimited_", "integ_"):
        getattr(library, name).restype = ctypes.c_double
    return library


def _loop(lib, *args):
    out, message = (ctypes.c_double * 4)(), ctypes.create_string_buffer(256)
    status = lib.loop_(*(ctypes.c_double(a) for a in args), out, message)
    return (tuple(out) if status == 0 else None), message.value.decode()


@pytest.mark.parametrize("args", [(1e-4, 1000.0, RigParams().J_total, 2 * 3.141592653589793 * 300.0, 0.0, 0.0),
                                  (1e-3, 800.0, 0.9, 1e4, 0.0, 0.0), (2e-4, 500.0, 1.2, 100.0, 30.0, 4.0)])
def test_the_derived_gains_are_pythons(lib, args):
    p = speed_loop(*args)
    assert _loop(lib, *args)[0] == (p.K_p, p.K_i, p.T_max, p.sample_time)


def test_a_bad_loop_is_refused_with_pythons_message(lib):
    with pytest.raises(ParameterError) as python:
        speed_loop(1e-4, 1000.0, 1.0, 100.0, 5.0, 0.0)
    assert _loop(lib, 1e-4, 1000.0, 1.0, 100.0, 5.0, 0.0) == (None, str(python.value))


def test_a_random_sequence_with_moving_limits_is_pythons_bit_for_bit(lib):
    rng = random.Random(3)
    params = speed_loop(1e-4, 1000.0, RigParams().J_total)
    _loop(lib, 1e-4, 1000.0, RigParams().J_total, 2 * 3.141592653589793 * 300.0, 0.0, 0.0)
    python = SpeedController(SpeedLoopParams(params.K_p, params.K_i, params.T_max, params.sample_time))
    d = ctypes.c_double
    for k in range(5000):
        ref, omega = rng.uniform(-50, 50), rng.uniform(-50, 50)
        braking, driving = rng.choice([(1000.0, 1000.0), (rng.uniform(0, 300), rng.uniform(0, 300))])
        limit = None if (braking, driving) == (1000.0, 1000.0) else (braking, driving)
        assert lib.sample_(d(ref), d(omega), d(braking), d(driving)) == python.sample(ref, omega, limit=limit), k
        assert (lib.unlimited_(), lib.integ_()) == (python.unlimited, python.integ)
