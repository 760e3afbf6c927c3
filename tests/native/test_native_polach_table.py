"""The C twins of polach.py's Polach force, eq. 4-2's optimum force and the friction
interpolation over Table 1, bit for bit against the Python on random arguments."""
import ctypes
import math
import random

import pytest

from native_lib import compile_physics
from traction_physics.parameters import ContactParams
from traction_physics.polach import TABLE1, CreepLaw, FrictionInterpolation, polach_force

WRAPPER = r"""
#include "traction_physics/polach.h"
static const ContactParams contact = {CONTACT};
double force_(double mu0, double A, double B, double k_A, double k_S, double F_N, double gamma, double V) {
    const PolachCondition c = {mu0, A, B, k_A, k_S};
    return tp_polach_force(&c, &contact, F_N, gamma, V);
}
double optimum_(double mu0, double A, double B, double F_N, double mu, double gamma) {
    const PolachCondition c = {mu0, A, B, 1.0, 0.4};
    CreepLaw law;
    tp_creep_law_init(&law, &contact, F_N);
    return tp_creep_law_optimum_force(&law, &c, mu, gamma);
}
static FrictionInterpolation table;
static int ready = 0;
void condition_(double mu0, double* out) {
    if (!ready) { tp_friction_interpolation_init(&table, TP_TABLE1_BY_MU0, TP_TABLE1_SIZE); ready = 1; }
    const PolachCondition c = tp_friction_interpolation(&table, mu0);
    out[0] = c.mu0; out[1] = c.A; out[2] = c.B; out[3] = c.k_A; out[4] = c.k_S;
}
"""


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    c = ContactParams()
    wrapper = WRAPPER.replace("CONTACT", ", ".join(repr(getattr(c, f)) for f in
                                                    ("G", "a", "b", "C11", "creep_speed_floor")))
    library = compile_physics(tmp_path_factory.mktemp("polach"), ("errors", "parameters", "polach"), wrapper)
    for name in ("force_", "optimum_"):
        getattr(library, name).restype = ctypes.c_double
    return library


def test_the_polach_force_and_the_optimum_force_are_pythons_bit_for_bit(lib):
    rng = random.Random(7)
    contact = ContactParams()
    d = ctypes.c_double
    for _ in range(3000):
        cond = rng.choice(list(TABLE1.values()))
        F_N, gamma, V = rng.uniform(1e3, 2e4), rng.uniform(-1, 1) * 10.0 ** rng.uniform(-6, 0), rng.uniform(0.01, 40)
        expected = polach_force(cond, contact, F_N, gamma, V)
        assert lib.force_(d(cond.mu0), d(cond.A), d(cond.B), d(cond.k_A), d(cond.k_S), d(F_N), d(gamma),
                          d(V)) == expected
        mu, gamma_opt = cond.mu0 * rng.uniform(0.4, 1.0), rng.uniform(1e-4, 0.3)
        expected = CreepLaw(contact, F_N).optimum_force(cond, mu, gamma_opt)
        assert lib.optimum_(d(cond.mu0), d(cond.A), d(cond.B), d(F_N), d(mu), d(gamma_opt)) == expected


def test_the_friction_interpolation_over_table_1_is_pythons_bit_for_bit(lib):
    rng = random.Random(8)
    python = FrictionInterpolation(TABLE1)
    out = (ctypes.c_double * 5)()
    values = [0.03, 0.06, 0.3, 0.55, 0.01, 0.9, 0.045] + [rng.uniform(0.005, 1.2) for _ in range(2000)]
    for mu0 in values:
        lib.condition_(ctypes.c_double(mu0), out)
        c = python(mu0)
        assert tuple(out) == (c.mu0, c.A, c.B, c.k_A, c.k_S), mu0
    lib.condition_(ctypes.c_double(math.nan), out)
    assert math.isnan(out[0])
