/* Python's float operations where C's differ, for the twins of the Python models:
 * max(a, b) and min(a, b) return the first argument unless the second is strictly larger
 * (smaller), and x ** y is CPython's float_pow. */
#ifndef TRACTION_PHYSICS_PYFLOAT_H
#define TRACTION_PHYSICS_PYFLOAT_H

#include <math.h>

static inline double py_min(double a, double b) { return b < a ? b : a; }
static inline double py_max(double a, double b) { return b > a ? b : a; }

/* Python's x ** y for floats (CPython's float_pow): libm's pow, a negative x with an integral y
 * by its magnitude. Not pow(x, 2) as such: gcc folds a constant exponent 2 into x * x, and
 * glibc's pow is not correctly rounded (about 1 square in 1000 differs from x * x in the last
 * bit); the exponent read through a volatile keeps the call. Finite x >= 0, or y integral. */
static inline double py_pow(double x, double y)
{
    volatile double exponent = y;
    const double e = exponent;
    if (x < 0.0) {
        const double r = pow(-x, e);
        return fmod(fabs(e), 2.0) == 1.0 ? -r : r;
    }
    return pow(x, e);
}

#endif
