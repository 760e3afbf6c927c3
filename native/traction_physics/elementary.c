/* The elementary functions, twin of traction_physics/elementary.py (the algorithms, their
 * sources and their accuracy are described there): the same operations in the same order, each
 * rounded once (the build keeps a*b + c unfused: -ffp-contract=off), Python's round() as
 * nearbyint (ties to even), frexp and ldexp exact as in Python. */
#include "unfused.h" /* first: no fused multiply-add in this file */
#include "elementary.h"

#include <math.h>

#include "elementary_tables.h"

static const double EXP_LARGEST = 709.782712893384, EXP_ZERO_BELOW = -746.0;

double tpm_exp(double x)
{
    if (!(EXP_ZERO_BELOW < x && x <= EXP_LARGEST)) {
        if (x != x) return x;
        return x < 0.0 ? 0.0 : INFINITY;
    }
    const int n = (int)nearbyint(x * EXP_INV_STEP);
    const int j = n & 31, m = (n - j) / 32; /* n = 32 m + j, 0 <= j < 32 */
    const double nf = (double)n;
    const double r = (x - nf * EXP_STEP_HEAD) - nf * EXP_STEP_TAIL;
    const double p = r + r * r * (0.5 + r * (EXP_TAYLOR[0] + r * (EXP_TAYLOR[1] + r * (EXP_TAYLOR[2] + r * EXP_TAYLOR[3]))));
    const double hi = EXP_TABLE_HI[j];
    return ldexp(hi + (EXP_TABLE_LO[j] + hi * p), m);
}

double tpm_log(double x)
{
    if (!(0.0 < x && x < INFINITY)) {
        if (x == 0.0) return -INFINITY;
        return x == INFINITY ? x : NAN;
    }
    int e;
    double m = frexp(x, &e);
    if (m < LOG_SQRT_HALF) m = m + m, e = e - 1;
    const double f = m - 1.0, k = (double)e;
    const double s = f / (2.0 + f), z = s * s;
    const double* L = LOG_SERIES;
    const double R = z * (L[0] + z * (L[1] + z * (L[2] + z * (L[3] + z * (L[4] + z * (L[5] + z * (L[6] + z * (
        L[7] + z * (L[8] + z * (L[9] + z * L[10]))))))))));
    const double half_f2 = 0.5 * f * f;
    return k * LOG_LN2_HEAD + (f - (half_f2 - (s * (half_f2 + R) + k * LOG_LN2_TAIL)));
}

static int exponent_of(double x)
{
    int e;
    frexp(x, &e);
    return e;
}

void tpm_cos_sin(double x, double* cos_x, double* sin_x)
{
    if (!(fabs(x) < TP_TRIG_LIMIT)) {
        *cos_x = *sin_x = NAN;
        return;
    }
    const double n = nearbyint(x * TWO_OVER_PI);
    double t = x - n * PIO2_HEAD1, w = n * PIO2_TAIL1, r = t - w;
    const int e = exponent_of(x);
    if (e - exponent_of(r) > 16) { /* r cancelled much of x: take pi/2 to 33 more bits */
        double t0 = t;
        w = n * PIO2_HEAD2;
        t = t0 - w;
        w = n * PIO2_TAIL2 - ((t0 - t) - w);
        r = t - w;
        if (e - exponent_of(r) > 49) {
            t0 = t;
            w = n * PIO2_HEAD3;
            t = t0 - w;
            w = n * PIO2_TAIL3 - ((t0 - t) - w);
            r = t - w;
        }
    }
    const double tail = (t - r) - w, z = r * r;
    const double* S = SIN_TAYLOR;
    const double p = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * (S[5] + z * (S[6] + z * (S[7] + z * S[8])))))));
    const double s = x != 0.0 ? r + (z * r * p + tail * (1.0 - 0.5 * z)) : x; /* sin(r + tail); keeps -0.0 */
    const double half_z = 0.5 * z;
    const double* C = COS_TAYLOR;
    const double q = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * (C[5] + z * (C[6] + z * C[7]))))));
    double c = 1.0 - half_z; /* cos(r + tail): 1 - r^2/2 rounded, then its rounding error and the rest */
    c = c + (((1.0 - c) - half_z) + (z * z * q - r * tail));
    switch ((int)n & 3) {
    case 0: *cos_x = c, *sin_x = s; break;
    case 1: *cos_x = -s, *sin_x = c; break;
    case 2: *cos_x = -c, *sin_x = -s; break;
    default: *cos_x = s, *sin_x = -c; break;
    }
}

double tpm_sin(double x)
{
    double c, s;
    tpm_cos_sin(x, &c, &s);
    return s;
}

double tpm_cos(double x)
{
    double c, s;
    tpm_cos_sin(x, &c, &s);
    return c;
}

double tpm_atan(double x)
{
    if (x != x) return x;
    const double a = fabs(x);
    double t, hi, lo, sign;
    if (a <= 2.4375) {
        const int j = a >= 0.125 ? (int)nearbyint(16.0 * a) : 0;
        const double c = j * 0.0625;
        t = (a - c) / (1.0 + a * c); /* atan(a) = atan(c) + atan(t); a - c exact */
        hi = ATAN_TABLE_HI[j], lo = ATAN_TABLE_LO[j], sign = 1.0;
    } else {
        const double u = 1.0 / a; /* atan(a) = pi/2 - atan(u) */
        const int j = (int)nearbyint(16.0 * u);
        const double c = j * 0.0625;
        t = (u - c) / (1.0 + u * c);
        hi = ATAN_COMPLEMENT_HI[j], lo = ATAN_COMPLEMENT_LO[j], sign = -1.0;
    }
    const double z = t * t;
    const double* A = ATAN_SERIES;
    const double series = t + t * z * (A[0] + z * (A[1] + z * (A[2] + z * (A[3] + z * (A[4] + z * (A[5] + z * (
        A[6] + z * (A[7] + z * A[8]))))))));
    return copysign(hi + (lo + sign * series), x);
}
