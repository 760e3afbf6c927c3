"""The C noise generator (random.c) against the Python controller's (traction_physics/sensor_noise.py:
CPython's random.Random with gauss() on the project's log, cos and sin): the same seed gives the
same random() and gauss() draws, bit for bit, so the C and the Python controller's sensor models
add the same noise; and the Python's gauss() is CPython's algorithm, only its elementary functions
differ."""
import ctypes
import random

import pytest

from native_lib import compile_physics
from traction_physics.sensor_noise import SensorNoise

WRAPPER = r"""
#include "traction_physics/random.h"
static RandomGenerator r;
void seed_(long long s) { tp_random_seed(&r, s); }
double random_(void) { return tp_random_random(&r); }
double gauss_(double mu, double sigma) { return tp_random_gauss(&r, mu, sigma); }
"""


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    library = compile_physics(tmp_path_factory.mktemp("random"), ("random",), WRAPPER)
    library.random_.restype = library.gauss_.restype = ctypes.c_double
    library.seed_.argtypes = [ctypes.c_longlong]
    return library


@pytest.mark.parametrize("seed", [1, 0, 7, -3, 2**31 - 1, 2**32 + 5, 20261216])
def test_random_and_gauss_draws_are_cpythons_for_a_seed(lib, seed):
    python = SensorNoise(seed)
    lib.seed_(seed)
    for k in range(1500):  # more than one MT19937 block of 624 words
        if k % 3:
            sigma = 0.01 * (k % 7)
            assert lib.gauss_(ctypes.c_double(0.0), ctypes.c_double(sigma)) == python.gauss(0.0, sigma), k
        else:
            assert lib.random_() == python.random(), k


def test_sensor_noise_is_cpythons_gauss_within_a_last_bit():
    """the same uniform draws and the same Box-Muller transform as random.Random.gauss: each
    deviate within a few units in the last place of CPython's (the C library's log, cos and sin
    round otherwise than elementary.py's in the last bit only), and the same state afterwards"""
    ours, cpythons = SensorNoise(2026), random.Random(2026)
    for _ in range(20000):
        a, b = ours.gauss(0.0, 1.0), cpythons.gauss(0.0, 1.0)
        assert abs(a - b) <= 8 * 2.0 ** -52 * max(abs(b), 1.0), (a, b)
    assert ours.getstate()[1] == cpythons.getstate()[1]
