"""native/traction_physics/optimum.c's port of scipy's bounded scalar minimiser
(``minimize_scalar(method="bounded")``, scipy's private ``_minimize_scalar_bounded``) against
the scipy installed here, on functions of every kind the algorithm branches on: smooth with one
minimum, two minima, a kink, a minimum at a bound, a plateau, a NaN (status 2) and too few
evaluations (status 1). ``pyproject.toml`` allows any scipy >= 1.10: this test is what says the
port still matches the installed one (the Polach curve's case is
tests/controller/test_native_paper_limits.py::test_the_bounded_minimiser_takes_scipys_iterates). Equality
is exact: the port is statement by statement, so its iterates are scipy's to the bit."""
import ctypes
import math

import pytest

from native_lib import compile_physics

WRAPPER = r"""
#include <math.h>
#include "traction_physics/optimum.h"

static double f(double x, const void* context)
{
    switch (*(const int*)context) {
    case 0: return (x - 0.3) * (x - 0.3);
    case 1: return cos(x);
    case 2: return pow(fabs(x - 1.0), 1.5);
    case 3: return x;
    case 4: return x * x * x * x - 3.0 * x * x + x;
    case 5: return x > 0.5 ? NAN : x * x;
    case 6: return sin(5.0 * x) + x / 3.0;
    default: return fabs(x) < 1.0 ? 1.0 : x * x;
    }
}

int bounded(int which, double x1, double x2, double xatol, int maxiter, double* out)
{
    TpBoundedResult r;
    tp_error err;
    if (tp_minimize_scalar_bounded(f, &which, x1, x2, xatol, maxiter, &r, &err)) return -1;
    out[0] = r.x; out[1] = r.fun; out[2] = r.status; out[3] = r.nfev;
    return 0;
}
"""

#: the wrapper's functions, in Python (math's functions are the C library's, as in C)
FUNCTIONS = [
    lambda x: (x - 0.3) * (x - 0.3),
    math.cos,
    lambda x: abs(x - 1.0) ** 1.5,
    lambda x: x,
    lambda x: x * x * x * x - 3.0 * x * x + x,
    lambda x: math.nan if x > 0.5 else x * x,
    lambda x: math.sin(5.0 * x) + x / 3.0,
    lambda x: 1.0 if abs(x) < 1.0 else x * x,
]
BRACKETS = [(-2.0, 2.0), (0.0, 7.0), (-1.0, 0.25), (0.29, 0.31)]
SETTINGS = [(1e-5, 500), (1e-10, 500), (1e-3, 500), (1e-8, 5)]


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    library = compile_physics(tmp_path_factory.mktemp("optimum"), ("errors", "parameters", "polach", "optimum"),
                              WRAPPER, "optimum")
    library.bounded.argtypes = [ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_int,
                                ctypes.POINTER(ctypes.c_double)]
    return library


@pytest.mark.parametrize("which", range(len(FUNCTIONS)))
def test_the_port_takes_the_installed_scipys_iterates(lib, which):
    from scipy.optimize import minimize_scalar

    statuses = set()
    for x1, x2 in BRACKETS:
        for xatol, maxiter in SETTINGS:
            expected = minimize_scalar(FUNCTIONS[which], bounds=(x1, x2), method="bounded",
                                       options={"xatol": xatol, "maxiter": maxiter})
            out = (ctypes.c_double * 4)()
            assert lib.bounded(which, x1, x2, xatol, maxiter, out) == 0
            got = (out[0], out[1], int(out[2]), int(out[3]))
            want = (float(expected.x), float(expected.fun), int(expected.status), int(expected.nfev))
            assert got == want or (math.isnan(got[1]) and math.isnan(want[1]) and got[::2] == want[::2]
                                   and got[3] == want[3]), (x1, x2, xatol, maxiter)
            statuses.add(got[2])
    assert 1 in statuses  # the five-evaluation runs stop at maxfun
    if which == 5:
        assert 2 in statuses


def test_bad_bounds_are_refused_as_scipy_refuses_them(lib):
    from scipy.optimize import minimize_scalar

    out = (ctypes.c_double * 4)()
    for x1, x2 in ((1.0, 0.0), (-math.inf, 1.0), (0.0, math.nan)):
        with pytest.raises(ValueError):
            minimize_scalar(FUNCTIONS[0], bounds=(x1, x2), method="bounded")
        assert lib.bounded(0, x1, x2, 1e-5, 500, out) == -1
