"""The C physics' arithmetic against Python's, function by function: the complex
operations of cplx.h (CPython's algorithms, on elementary.h's exp, cos and sin and x86-64
glibc's hypot on every platform, as traction_physics/elementary.py computes them) and
repr(float) of errors.c, compiled into a small library of their own and called through ctypes."""
import ctypes
import math
import platform
import random
import shutil
import subprocess
from pathlib import Path

import pytest

from cosim.fmu.native_build import native_source_dir
from traction_physics.elementary import TRIG_LIMIT, complex_exp, complex_sqrt

WRAPPER = r"""
#include "traction_physics/cplx.h"
#include "traction_physics/errors.h"
#define BINARY(name) void name##_(const double* a, const double* b, double* r) { \
    cplx z = cplx_##name(cplx_of(a[0], a[1]), cplx_of(b[0], b[1])); r[0] = z.re; r[1] = z.im; }
#define UNARY(name) void name##_(const double* a, double* r) { \
    cplx z = cplx_##name(cplx_of(a[0], a[1])); r[0] = z.re; r[1] = z.im; }
BINARY(mul) BINARY(div) UNARY(exp) UNARY(sqrt)
const char* repr_(double x, char* buf, size_t n) { return tp_repr(x, buf, n); }
#include <stdint.h>
#include <string.h>
static uint64_t state;
static uint64_t next_(void) { state ^= state << 13; state ^= state >> 7; state ^= state << 17; return state; }
/* of n pairs, in turn of the size of a motor's numbers, of any exponent, and of any bits: how many
   cplx_hypot rounds otherwise than libm's hypot (NaN as NaN) */
long hypot_mismatches_(long n, uint64_t seed) {
    long bad = 0;
    state = seed;
    for (long i = 0; i < n; ++i) {
        double x, y;
        uint64_t a = next_(), b = next_();
        if (i % 3 == 0) { x = (double)(a >> 11) * 0x1p-49 - 8.0; y = (double)(b >> 11) * 0x1p-50; }
        else if (i % 3 == 1) { x = ldexp((double)(a >> 11) * 0x1p-53, (int)(a % 240) - 120);
                               y = ldexp((double)(b >> 11) * 0x1p-53, (int)(b % 240) - 120); }
        else { memcpy(&x, &a, sizeof x); memcpy(&y, &b, sizeof y); }
        double ours = cplx_hypot(x, y), libm = hypot(x, y);
        bad += memcmp(&ours, &libm, sizeof ours) != 0 && !(isnan(ours) && isnan(libm));
    }
    return bad;
}
"""


@pytest.fixture(scope="module")
def arithmetic(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    folder = tmp_path_factory.mktemp("arith")
    (folder / "wrapper.c").write_text(WRAPPER)
    library = folder / "arith.so"
    source = native_source_dir()
    subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared", "-ffp-contract=off", "-Wall", "-Wextra",
                    "-Werror", f"-I{source}", str(folder / "wrapper.c"), str(source / "traction_physics" / "errors.c"),
                    str(source / "traction_physics" / "elementary.c"),
                    "-o", str(library), "-lm"], check=True)
    return ctypes.CDLL(str(library))


def _samples(n=4000):
    rng = random.Random(20261216)
    values = [0.0, -0.0, 1.0, -1.0, 1e-300, 3.7e5, -2.2e-3, 6.06e1]
    values += [rng.uniform(-1, 1) * 10.0 ** rng.randint(-8, 8) for _ in range(n)]
    return values


def test_complex_operations_round_as_cpythons(arithmetic):
    values = _samples()
    pairs = list(zip(values[::2], values[1::2]))
    out = (ctypes.c_double * 2)()
    for k, (a, b) in enumerate(zip(pairs, pairs[1:] + pairs[:1])):
        za, zb = complex(*a), complex(*b)
        ca, cb = (ctypes.c_double * 2)(*a), (ctypes.c_double * 2)(*b)
        arithmetic.mul_(ca, cb, out)
        assert complex(out[0], out[1]) == za * zb, (za, zb)
        if zb != 0:
            arithmetic.div_(ca, cb, out)
            assert complex(out[0], out[1]) == za / zb, (za, zb)
        arithmetic.sqrt_(ca, out)
        assert complex(out[0], out[1]) == complex_sqrt(za), za
        if abs(za.real) < 700 and abs(za.imag) < TRIG_LIMIT:
            arithmetic.exp_(ca, out)
            assert complex(out[0], out[1]) == complex_exp(za), za


def _glibc_x86_64_since_2_35() -> bool:
    libc, version = platform.libc_ver()
    return platform.machine() == "x86_64" and libc == "glibc" and tuple(map(int, version.split("."))) >= (2, 35)


@pytest.mark.skipif(not _glibc_x86_64_since_2_35(), reason="cplx_hypot is x86-64 glibc's hypot (2.35 and later)")
def test_cplx_hypot_rounds_as_x86_64_glibcs_hypot(arithmetic):
    """cmath.sqrt calls libm's hypot, so the Python models round as the platform's; cplx.h carries
    x86-64 glibc's algorithm, so the C models round so on every platform (ARM64 glibc's fused one
    rounds otherwise in 1 case in 8: docs/third-party.md)."""
    arithmetic.hypot_mismatches_.restype = ctypes.c_long
    arithmetic.hypot_mismatches_.argtypes = [ctypes.c_long, ctypes.c_uint64]
    assert arithmetic.hypot_mismatches_(3_000_000, 20261222) == 0


def test_repr_writes_floats_as_python_does(arithmetic):
    arithmetic.repr_.restype = ctypes.c_char_p
    buffer = ctypes.create_string_buffer(40)
    specials = [math.nan, math.inf, -math.inf, 1e16, 1e-5, 1e-4, 123456789012345.0, 1e22, 5e-324, 0.1, 2.0]
    for x in specials + _samples(3000):
        assert arithmetic.repr_(ctypes.c_double(x), buffer, 40).decode() == repr(x), x


LOCALE_HOST = r"""
#include <locale.h>
#include <stdio.h>
#include "traction_physics/errors.h"
int main(void)
{
    char a[40], b[40], c[40], d[40], e[40];
    setlocale(LC_ALL, "");
    printf("%s|%g\n", localeconv()->decimal_point, 0.5);
    printf("%s %s %s %s %s\n", tp_repr(0.5, a, 40), tp_repr(1e-05, b, 40), tp_repr(-123.25, c, 40),
           tp_format_g(0.25, 9, d, 40), tp_format_g(1.0000000000000002, 17, e, 40));
    return 0;
}
"""


def test_numbers_in_messages_are_written_with_a_point_in_a_decimal_comma_locale(tmp_path):
    """A host may set a locale whose decimal point is a comma (setlocale(LC_ALL, "")); the FMUs'
    messages still write numbers as the Python's do (repr, and f"{t:.9g}")."""
    if shutil.which("gcc") is None or shutil.which("localedef") is None \
            or not Path("/usr/share/i18n/locales/de_DE").exists():
        pytest.skip("needs gcc, localedef and the de_DE locale's source")
    subprocess.run(["localedef", "-i", "de_DE", "-f", "UTF-8", str(tmp_path / "de_DE.UTF-8")], check=True,
                   capture_output=True)
    (tmp_path / "host.c").write_text(LOCALE_HOST)
    source = native_source_dir()
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", f"-I{source}", str(tmp_path / "host.c"),
                    str(source / "traction_physics" / "errors.c"), "-o", str(tmp_path / "host"), "-lm"], check=True)
    out = subprocess.run([str(tmp_path / "host")], capture_output=True, text=True, check=True,
                         env={"PATH": "/nonexistent", "LOCPATH": str(tmp_path), "LC_ALL": "de_DE.UTF-8"}).stdout
    assert out.splitlines()[0] == ",|0,5"  # (the locale took)
    assert out.splitlines()[1] == f"0.5 1e-05 -123.25 {0.25:.9g} {1.0000000000000002:.17g}"
