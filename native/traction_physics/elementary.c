/* The elementary functions, twin of traction_physics/elementary.py (the algorithms, their
 * sources and their accuracy are described there): the same operations in the same order, each
 * rounded once (the build keeps a*b + c unfused: -ffp-contract=off), Python's round() as
 * nearbyint (ties to even), frexp and ldexp exact as in Python. */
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

/* n mod 4 and *r + *tail = x - n pi/2, |r| <= pi/4 (_reduce_pio2) */
static int reduce_pio2(double x, double* r_out, double* tail)
{
    const double n = nearbyint(x * TWO_OVER_PI);
    double t = x - n * PIO2_HEAD1, w = n * PIO2_TAIL1, r = t - w;
    const int e = exponent_of(x);
    if (e - exponent_of(r) > 16) {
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
    *r_out = r;
    *tail = (t - r) - w;
    return (int)n & 3;
}

static double sin_kernel(double r, double tail)
{
    const double z = r * r;
    const double* S = SIN_TAYLOR;
    const double p = S[0] + z * (S[1] + z * (S[2] + z * (S[3] + z * (S[4] + z * (S[5] + z * (S[6] + z * (S[7] + z * S[8])))))));
    return r + (z * r * p + tail * (1.0 - 0.5 * z));
}

static double cos_kernel(double r, double tail)
{
    const double z = r * r, half_z = 0.5 * z, w = 1.0 - half_z;
    const double* C = COS_TAYLOR;
    const double q = C[0] + z * (C[1] + z * (C[2] + z * (C[3] + z * (C[4] + z * (C[5] + z * (C[6] + z * C[7]))))));
    return w + (((1.0 - w) - half_z) + (z * z * q - r * tail));
}

double tpm_sin(double x)
{
    if (!(fabs(x) < TP_TRIG_LIMIT)) return NAN;
    if (fabs(x) < 0x1p-27) return x;
    double r, tail;
    switch (reduce_pio2(x, &r, &tail)) {
    case 0: return sin_kernel(r, tail);
    case 1: return cos_kernel(r, tail);
    case 2: return -sin_kernel(r, tail);
    default: return -cos_kernel(r, tail);
    }
}

double tpm_cos(double x)
{
    if (!(fabs(x) < TP_TRIG_LIMIT)) return NAN;
    double r, tail;
    switch (reduce_pio2(x, &r, &tail)) {
    case 0: return cos_kernel(r, tail);
    case 1: return -sin_kernel(r, tail);
    case 2: return -cos_kernel(r, tail);
    default: return sin_kernel(r, tail);
    }
}

static double atan_series(double t)
{
    const double z = t * t;
    const double* A = ATAN_SERIES;
    return t + t * z * (A[0] + z * (A[1] + z * (A[2] + z * (A[3] + z * (A[4] + z * (A[5] + z * (
        A[6] + z * (A[7] + z * A[8]))))))));
}

double tpm_atan(double x)
{
    if (x != x) return x;
    const double a = fabs(x);
    double result;
    if (a <= 2.4375) {
        const int j = a >= 0.125 ? (int)nearbyint(16.0 * a) : 0;
        const double c = j * 0.0625, t = (a - c) / (1.0 + a * c);
        result = ATAN_TABLE_HI[j] + (ATAN_TABLE_LO[j] + atan_series(t));
    } else {
        const double u = 1.0 / a;
        const int j = (int)nearbyint(16.0 * u);
        const double c = j * 0.0625, t = (u - c) / (1.0 + u * c);
        result = ATAN_COMPLEMENT_HI[j] - (atan_series(t) - ATAN_COMPLEMENT_LO[j]);
    }
    return copysign(result, x);
}
