/* Python's float operations where C's differ, for the twins of the Python models:
 * max(a, b) and min(a, b) return the first argument unless the second is strictly larger
 * (smaller), and math.hypot(x, y) is CPython's own vector norm (x ** 2 is elementary.h's tpm_square). */
#ifndef TRACTION_PHYSICS_PYFLOAT_H
#define TRACTION_PHYSICS_PYFLOAT_H

#include <math.h>

static inline double py_min(double a, double b) { return b < a ? b : a; }
static inline double py_max(double a, double b) { return b > a ? b : a; }

/* Python's math.hypot(x, y): CPython's vector_norm (Modules/mathmodule.c, 3.10 and 3.11) for two
 * coordinates, not libm's hypot, which rounds differently in about 1 case in 200 (glibc 2.36).
 * Lossless scaling by a power of two, Veltkamp-Dekker splitting of each scaled coordinate into
 * halves whose squares are exact, compensated (Neumaier) summation with the fractions in three
 * accumulators, and the square root's differential correction. Exactly CPython's operations in
 * CPython's order (the build keeps a*b + c unfused: -ffp-contract=off). */
static inline double py_hypot(double x, double y)
{
    const double T27 = 134217729.0; /* ldexp(1.0, 27) + 1.0, the Veltkamp constant */
    const double vec[2] = {fabs(x), fabs(y)};
    double max = 0.0;
    int found_nan = 0;
    for (int i = 0; i < 2; ++i) {
        found_nan |= isnan(vec[i]);
        if (vec[i] > max) max = vec[i];
    }
    if (isinf(max)) return max;
    if (found_nan) return NAN;
    if (max == 0.0) return max;
    int max_e;
    double csum = 1.0, frac1 = 0.0, frac2 = 0.0, frac3 = 0.0, oldcsum, t, hi, lo, h, v;
    frexp(max, &max_e);
    if (max_e >= -1023) {
        const double scale = ldexp(1.0, -max_e);
        for (int i = 0; i < 2; ++i) {
            v = vec[i] * scale;
            t = v * T27;
            hi = t - (t - v);
            lo = v - hi;
            v = hi * hi;
            oldcsum = csum;
            csum += v;
            frac1 += (oldcsum - csum) + v;
            v = 2.0 * hi * lo;
            oldcsum = csum;
            csum += v;
            frac2 += (oldcsum - csum) + v;
            frac3 += lo * lo;
        }
        h = sqrt(csum - 1.0 + (frac1 + frac2 + frac3));
        v = h;
        t = v * T27;
        hi = t - (t - v);
        lo = v - hi;
        v = -hi * hi;
        oldcsum = csum;
        csum += v;
        frac1 += (oldcsum - csum) + v;
        v = -2.0 * hi * lo;
        oldcsum = csum;
        csum += v;
        frac2 += (oldcsum - csum) + v;
        v = -lo * lo;
        oldcsum = csum;
        csum += v;
        frac3 += (oldcsum - csum) + v;
        v = csum - 1.0 + (frac1 + frac2 + frac3);
        return (h + v / (2.0 * h)) / scale;
    }
    /* max_e < -1023: ldexp(1.0, -max_e) would overflow, so divide by max instead */
    for (int i = 0; i < 2; ++i) {
        v = vec[i] / max;
        v = v * v;
        oldcsum = csum;
        csum += v;
        frac1 += (oldcsum - csum) + v;
    }
    return max * sqrt(csum - 1.0 + frac1);
}

#endif
