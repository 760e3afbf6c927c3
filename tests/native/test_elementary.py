"""The project's elementary functions (traction_physics/elementary.py and its C twin
native/traction_physics/elementary.c): their constants against values derived anew at 80 digits,
their accuracy against high-precision values, the C against the Python bit for bit, and their
special values."""
import ctypes
import math
import random
import re
from decimal import Decimal

import numpy as np
import pytest

import traction_physics.elementary_tables as tables
from cosim.fmu.native_build import native_source_dir
from elementary_constants import PI, constants, decimal_atan
from native_lib import compile_physics
from traction_physics import elementary

FUNCTIONS = ("exp", "log", "sin", "cos", "atan")
WRAPPER = r"""
#include "traction_physics/elementary.h"
#define MANY(name) void name##_many(const double* x, double* y, long n) { \
    for (long i = 0; i < n; ++i) y[i] = tpm_##name(x[i]); }
MANY(exp) MANY(log) MANY(sin) MANY(cos) MANY(atan)
"""


@pytest.fixture(scope="module")
def c_functions(tmp_path_factory):
    return compile_physics(tmp_path_factory.mktemp("elementary"), (), WRAPPER, "elementary")


def _c_values(library, name, xs):
    xs = np.ascontiguousarray(xs, dtype=np.float64)
    out = np.empty_like(xs)
    getattr(library, f"{name}_many")(xs.ctypes.data_as(ctypes.c_void_p), out.ctypes.data_as(ctypes.c_void_p),
                                     ctypes.c_long(len(xs)))
    return out


def test_the_python_tables_are_the_constants_derived_anew():
    for name, values in constants().items():
        written = getattr(tables, name)
        assert (written if isinstance(written, tuple) else (written,)) == values, name


def test_the_c_tables_are_the_same_doubles():
    text = (native_source_dir() / "traction_physics" / "elementary_tables.h").read_text()
    found = {name: tuple(float.fromhex(v) for v in re.findall(r"-?0x[0-9a-f.]+p[-+]\d+", body))
             for name, body in re.findall(r"static const double (\w+)(?:\[\d+\])? = \{?([^;]*);", text)}
    assert found == constants()


def _arguments(name, rng):
    """Arguments of every size each function meets, and of every exponent."""
    spans = {"exp": [(-745, 709.7), (-1, 1), (-1e-6, 1e-6)], "sin": [(-7, 7), (-1e5, 1e5), (-1e-4, 1e-4)],
             "cos": [(-7, 7), (-1e5, 1e5), (-1e-4, 1e-4)], "atan": [(-3, 3), (-0.2, 0.2)], "log": [(0.5, 2)]}[name]
    xs = [rng.uniform(lo, hi) for lo, hi in spans for _ in range(1500)]
    if name in ("log", "atan"):
        xs += [math.exp(rng.uniform(-700, 700)) for _ in range(3000)]
    return xs


def _decimal_sin_cos(x: float) -> tuple[Decimal, Decimal]:
    """sin x and cos x to about 70 digits: x reduced by 2 pi at 80 digits, then the series."""
    r = Decimal(x) % (2 * PI)
    total_s, total_c, term, n = Decimal(0), Decimal(0), Decimal(1), 0
    while n < 200:
        total_c += term if n % 4 == 0 else -term if n % 4 == 2 else 0
        total_s += term if n % 4 == 1 else -term if n % 4 == 3 else 0
        n += 1
        term = term * r / n
    return total_s, total_c


def _true_value(name, x):
    if name == "exp":
        return Decimal(x).exp()
    if name == "log":
        return Decimal(x).ln()
    if name == "atan":
        return decimal_atan(Decimal(x))
    return _decimal_sin_cos(x)[name == "cos"]


@pytest.mark.parametrize("name", FUNCTIONS)
def test_each_function_is_within_one_unit_in_the_last_place(name):
    """|f(x) - the true value| < 1 ulp of the true value, on arguments of every size; the
    correctly rounded result (within half an ulp) in more than 97 % of them (measured: worst
    0.72 ulp, log rounded correctly in 97.6 %, exp in 99.8 %)"""
    rng = random.Random(20261222)
    f = getattr(elementary, name)
    worst, rounded, xs = 0.0, 0, _arguments(name, rng)
    for x in xs:
        true = _true_value(name, x)
        error = abs(Decimal(f(x)) - true) / Decimal(math.ulp(float(true)))
        worst = max(worst, float(error))
        rounded += error <= Decimal("0.5")
    assert worst < 1.0, (name, worst)
    assert rounded / len(xs) > 0.97, (name, rounded / len(xs))


@pytest.mark.parametrize("name", FUNCTIONS)
def test_the_c_gives_the_pythons_bits(c_functions, name):
    """on 200,000 arguments of every size, their specials and 50,000 of any bits"""
    rng = np.random.default_rng(7)
    spans = {"exp": (-750, 712), "log": (1e-300, 1e300), "sin": (-1.7e6, 1.7e6), "cos": (-1.7e6, 1.7e6),
             "atan": (-1e20, 1e20)}[name]
    xs = np.concatenate([rng.uniform(-7.0, 7.0, 100000), rng.uniform(*spans, 50000),
                         np.exp(rng.uniform(-740.0, 700.0, 50000)), rng.integers(0, 2**64, 50000, dtype=np.uint64).view(np.float64),
                         [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, elementary.TRIG_LIMIT, elementary.EXP_LARGEST]])
    f = getattr(elementary, name)
    python = np.array([f(float(x)) for x in xs])
    c = _c_values(c_functions, name, xs)
    same = (python.view(np.uint64) == c.view(np.uint64)) | (np.isnan(python) & np.isnan(c))
    assert same.all(), xs[~same][:5]


def test_special_values():
    e = elementary
    inf, nan = math.inf, math.nan
    assert (e.exp(inf), e.exp(-inf), e.exp(0.0), e.exp(-0.0), e.exp(-746.0), e.exp(710.0)) == (inf, 0.0, 1.0, 1.0, 0.0, inf)
    assert e.exp(e.EXP_LARGEST) == math.exp(e.EXP_LARGEST) < math.inf and math.isnan(e.exp(nan))
    assert e.exp(-745.0) == math.exp(-745.0) == 5e-324  # subnormal
    assert (e.log(0.0), e.log(-0.0), e.log(1.0), e.log(inf)) == (-inf, -inf, 0.0, inf)
    assert all(math.isnan(e.log(x)) for x in (-1.0, -inf, nan))
    assert e.log(5e-324) == math.log(5e-324)
    assert math.copysign(1.0, e.sin(-0.0)) == -1.0 and e.cos(-0.0) == 1.0 and e.sin(1e-300) == 1e-300
    assert all(math.isnan(f(x)) for f in (e.sin, e.cos) for x in (inf, -inf, nan, e.TRIG_LIMIT, -2e6))
    assert (e.atan(inf), e.atan(-inf), e.atan(1.0)) == (math.pi / 2, -math.pi / 2, math.pi / 4)
    assert math.copysign(1.0, e.atan(-0.0)) == -1.0 and math.isnan(e.atan(nan))


def test_complex_functions_are_cmaths_within_a_last_bit():
    """complex_exp and complex_sqrt are cmath's algorithms on these exp, cos, sin and hypot"""
    import cmath

    rng = random.Random(3)
    for _ in range(5000):
        z = complex(rng.uniform(-50, 50), rng.uniform(-50, 50))
        for ours, theirs in ((elementary.complex_exp(z), cmath.exp(z)), (elementary.complex_sqrt(z), cmath.sqrt(z))):
            assert abs(ours - theirs) <= 4 * 2.0 ** -52 * abs(theirs), z
    assert elementary.complex_sqrt(complex(-4.0, -0.0)) == cmath.sqrt(complex(-4.0, -0.0)) == complex(0.0, -2.0)


def test_square_is_one_rounded_product():
    x = 1.0000000000000002
    assert elementary.square(x) == x * x and elementary.square(-3.0) == 9.0
