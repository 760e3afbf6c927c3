/* Complex arithmetic as CPython 3 does it (Objects/complexobject.c, Modules/cmathmodule.c),
 * so that the C models agree with the Python models to the last bit: the Python
 * physics writes i and psi as Python complex numbers (machine.py, flux_observer.py).
 *
 * C99 <complex.h> is not used on purpose: gcc's complex division (__divdc3) scales
 * differently from CPython's, and its csqrt differs from cmath.sqrt. A float that
 * Python mixes with a complex becomes complex(x, 0.0) first (cplx_real). */
#ifndef TRACTION_PHYSICS_CPLX_H
#define TRACTION_PHYSICS_CPLX_H

#include <float.h>
#include <math.h>
#include "elementary.h"

#define CPLX_E 2.718281828459045 /* Py_MATH_E */

typedef struct {
    double re, im;
} cplx;

static inline cplx cplx_of(double re, double im) { cplx z = {re, im}; return z; }
static inline cplx cplx_real(double x) { return cplx_of(x, 0.0); }
static inline cplx cplx_add(cplx a, cplx b) { return cplx_of(a.re + b.re, a.im + b.im); }
static inline cplx cplx_sub(cplx a, cplx b) { return cplx_of(a.re - b.re, a.im - b.im); }
static inline cplx cplx_neg(cplx a) { return cplx_of(-a.re, -a.im); }
static inline cplx cplx_conj(cplx a) { return cplx_of(a.re, -a.im); }

/* _Py_c_prod */
static inline cplx cplx_mul(cplx a, cplx b)
{
    return cplx_of(a.re * b.re - a.im * b.im, a.re * b.im + a.im * b.re);
}

/* _Py_c_quot (Smith's method, as CPython writes it) */
static inline cplx cplx_div(cplx a, cplx b)
{
    const double abs_breal = fabs(b.re), abs_bimag = fabs(b.im);
    if (abs_breal >= abs_bimag) {
        if (abs_breal == 0.0) return cplx_of(0.0, 0.0); /* CPython raises ZeroDivisionError */
        const double ratio = b.im / b.re;
        const double denom = b.re + b.im * ratio;
        return cplx_of((a.re + a.im * ratio) / denom, (a.im - a.re * ratio) / denom);
    }
    if (abs_bimag >= abs_breal) {
        const double ratio = b.re / b.im;
        const double denom = b.re * ratio + b.im;
        return cplx_of((a.re * ratio + a.im) / denom, (a.im * ratio - a.re) / denom);
    }
    return cplx_of(NAN, NAN); /* b has a NaN */
}

/* cmath.exp for finite z (cmath_exp_impl) */
static inline cplx cplx_exp(cplx z)
{
    if (z.re > 708.3964185322641) { /* CM_LOG_LARGE_DOUBLE */
        const double l = tpm_exp(z.re - 1.0);
        double c, s;
        tpm_cos_sin(z.im, &c, &s);
        return cplx_of(l * c * CPLX_E, l * s * CPLX_E);
    }
    const double l = tpm_exp(z.re);
    double c, s;
    tpm_cos_sin(z.im, &c, &s);
    return cplx_of(l * c, l * s);
}

/* hypot(x, y) as x86-64 glibc (2.35 and later) computes it, whatever the platform's libm: the
 * rounded sqrt(x^2 + y^2) with Borges's correction, the variant without fused multiply-add
 * (C. F. Borges, "Algorithm 1014: An Improved Algorithm for hypot(x, y)", ACM TOMS 47(1), 2021),
 * huge and tiny arguments scaled by 2^-600 as glibc does. CPython's cmath.sqrt calls libm's hypot,
 * so the Python models round as this does on x86-64; ARM64 glibc takes the fused variant, which
 * rounds otherwise in 1 case in 8 (tests/native/test_native_arithmetic.py, docs/third-party.md). */
static inline double cplx_hypot_kernel(double ax, double ay) /* ax >= ay >= 0, squares in range */
{
    double h = sqrt(ax * ax + ay * ay), t1, t2;
    if (h <= 2.0 * ay) {
        const double delta = h - ay;
        t1 = ax * (2.0 * delta - ax);
        t2 = (delta - 2.0 * (ax - ay)) * delta;
    } else {
        const double delta = h - ax;
        t1 = 2.0 * delta * (ax - 2.0 * ay);
        t2 = (4.0 * delta - ay) * ay + delta * delta;
    }
    return h - (t1 + t2) / (2.0 * h);
}

static inline double cplx_hypot(double x, double y)
{
    if (!isfinite(x) || !isfinite(y)) return isinf(x) || isinf(y) ? INFINITY : x + y;
    x = fabs(x), y = fabs(y);
    const double ax = x < y ? y : x, ay = x < y ? x : y;
    const double scale = 0x1p-600, eps = 0x1p-54;
    if (ax > 0x1p+511) return ay <= ax * eps ? ax + ay : cplx_hypot_kernel(ax * scale, ay * scale) / scale;
    if (ay < 0x1p-511) return ax >= ay / eps ? ax + ay : cplx_hypot_kernel(ax / scale, ay / scale) * scale;
    return ay <= ax * eps ? ax + ay : cplx_hypot_kernel(ax, ay);
}

/* cmath.sqrt (cmath_sqrt_impl), with cplx_hypot for libm's hypot */
static inline cplx cplx_sqrt(cplx z)
{
    if (z.re == 0.0 && z.im == 0.0) return cplx_of(0.0, z.im);
    double ax = fabs(z.re);
    const double ay = fabs(z.im);
    double s;
    if (ax < DBL_MIN && ay < DBL_MIN) {
        ax = ldexp(ax, 53);
        s = ldexp(sqrt(ax + cplx_hypot(ax, ldexp(ay, 53))), -27);
    } else {
        ax /= 8.0;
        s = 2.0 * sqrt(ax + cplx_hypot(ax, ay / 8.0));
    }
    const double d = ay / (2.0 * s);
    if (z.re >= 0.0) return cplx_of(s, copysign(d, z.im));
    return cplx_of(d, copysign(s, z.im));
}

#endif
