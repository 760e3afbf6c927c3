"""The elementary functions the physics calls: exp, log, sin, cos, atan, and cmath's exp and sqrt,
computed here rather than by the platform's C library (native/traction_physics/elementary.c is
the C twin, operation for operation).

Why. Every C library rounds these functions its own way in the last bit: glibc differs from
itself between CPUs with and without fused multiply-add, Windows' runtime from glibc in 3 to 14 %
of arguments, ARM64 glibc's hypot in 1 pair in 8 (docs/native.md). A last bit is enough to send a
closed loop with a golden-section refit elsewhere, so the Python reference and every native build
would give a result of their own platform. Computed here in IEEE double arithmetic, each
operation rounded once (CPython's floats; the C built with -ffp-contract=off), the functions give
the same bits on every platform and CPU, in Python and in C.

How. The textbook algorithms, each with an error below one unit in the last place (measured
against high-precision values: tests/native/test_elementary.py):

- exp: Tang's table method (P. T. P. Tang, ACM TOMS 15(2), 1989): x = (32 m + j) ln2/32 + r,
  |r| <= ln2/64, exp(x) = 2^m 2^(j/32) (1 + p(r)), p the Taylor polynomial to r^6; the
  reduction in Cody and Waite's two parts.
- log: x = 2^k (1 + f), sqrt(1/2) <= 1 + f < sqrt(2); log(1 + f) = 2 atanh(s) with
  s = f / (2 + f), the series in s^2 to s^22, written as f - (f^2/2 - s (f^2/2 + R)) so that the
  largest term is exact (the scheme of Sun's fdlibm, 1993).
- sin, cos (cos_sin: both at once): x = n pi/2 + r, |r| <= pi/4, r as a head and a tail from pi/2 in up to three
  33-bit parts (Cody and Waite; more parts where the first cancels), then the Taylor series of
  sin to r^19 and cos to r^18. Defined for |x| < 2^20 pi/2 (about 1.6e6): beyond, where the
  reduction would need pi to more bits, they return NaN, which the FMUs' checks report; the
  physics' angles are wrapped to [-pi, pi].
- atan: atan(x) = atan(c) + atan((x - c) / (1 + x c)) with c = j/16 the nearest to x, and
  atan(x) = pi/2 - atan(1/x) above 2.4375; the series to t^19 for |t| < 1/8.

The constants are in elementary_tables.py.
"""
from __future__ import annotations

from math import copysign, frexp, ldexp, sqrt

from .elementary_tables import (ATAN_COMPLEMENT_HI, ATAN_COMPLEMENT_LO, ATAN_SERIES, ATAN_TABLE_HI, ATAN_TABLE_LO,
                                COS_TAYLOR, EXP_INV_STEP, EXP_STEP_HEAD, EXP_STEP_TAIL, EXP_TABLE_HI, EXP_TABLE_LO,
                                EXP_TAYLOR, LOG_LN2_HEAD, LOG_LN2_TAIL, LOG_SERIES, LOG_SQRT_HALF, PIO2_HEAD1,
                                PIO2_HEAD2, PIO2_HEAD3, PIO2_TAIL1, PIO2_TAIL2, PIO2_TAIL3, SIN_TAYLOR, TWO_OVER_PI)

INF = float("inf")
NAN = float("nan")
#: the largest x whose exp is finite (ln of the largest double is 709.78271289338399673...)
EXP_LARGEST = 709.782712893384
#: at and below this exp(x) is 0 (ln of half the smallest subnormal is -745.1332...)
EXP_ZERO_BELOW = -746.0
#: sin and cos are defined for |x| below 2^20 pi/2, where n pi/2's head is exact
TRIG_LIMIT = 1647099.3291652855

_E3, _E4, _E5, _E6 = EXP_TAYLOR
_L1, _L2, _L3, _L4, _L5, _L6, _L7, _L8, _L9, _L10, _L11 = LOG_SERIES
_S3, _S5, _S7, _S9, _S11, _S13, _S15, _S17, _S19 = SIN_TAYLOR
_C4, _C6, _C8, _C10, _C12, _C14, _C16, _C18 = COS_TAYLOR
_A3, _A5, _A7, _A9, _A11, _A13, _A15, _A17, _A19 = ATAN_SERIES


def exp(x: float) -> float:
    """e^x (Tang's method); 0 at and below EXP_ZERO_BELOW, inf above EXP_LARGEST, NaN for NaN."""
    if not EXP_ZERO_BELOW < x <= EXP_LARGEST:
        if x != x:
            return x
        return 0.0 if x < 0.0 else INF
    n = round(x * EXP_INV_STEP)  # ties to even, as C's nearbyint
    j, m = n & 31, n >> 5  # n = 32 m + j, 0 <= j < 32
    nf = float(n)
    r = (x - nf * EXP_STEP_HEAD) - nf * EXP_STEP_TAIL  # the head's product and difference exact
    p = r + r * r * (0.5 + r * (_E3 + r * (_E4 + r * (_E5 + r * _E6))))  # e^r - 1
    hi = EXP_TABLE_HI[j]
    return ldexp(hi + (EXP_TABLE_LO[j] + hi * p), m)


def log(x: float) -> float:
    """The natural logarithm; -inf at 0, NaN below 0 and for NaN."""
    if not 0.0 < x < INF:
        if x == 0.0:
            return -INF
        return x if x == INF else NAN
    m, e = frexp(x)  # x = m 2^e, 1/2 <= m < 1, exact
    if m < LOG_SQRT_HALF:
        m, e = m + m, e - 1
    f = m - 1.0  # exact: sqrt(1/2) <= m < sqrt(2)
    k = float(e)
    s = f / (2.0 + f)
    z = s * s
    R = z * (_L1 + z * (_L2 + z * (_L3 + z * (_L4 + z * (_L5 + z * (_L6 + z * (_L7 + z * (
        _L8 + z * (_L9 + z * (_L10 + z * _L11))))))))))  # 2 atanh(s) = 2 s + s R
    half_f2 = 0.5 * f * f
    return k * LOG_LN2_HEAD + (f - (half_f2 - (s * (half_f2 + R) + k * LOG_LN2_TAIL)))


def cos_sin(x: float) -> tuple[float, float]:
    """(cos x, sin x), |x| < TRIG_LIMIT (NaN beyond and for inf and NaN): x = n pi/2 + r + tail
    with |r| <= pi/4 (Cody and Waite, pi/2 in 33-bit heads, more of them where r cancelled
    much of x), then the kernels sin(r + tail) and cos(r + tail) and the quadrant n mod 4."""
    if not abs(x) < TRIG_LIMIT:
        return NAN, NAN
    n = round(x * TWO_OVER_PI)
    nf = float(n)
    t = x - nf * PIO2_HEAD1  # exact
    w = nf * PIO2_TAIL1
    r = t - w
    e = frexp(x)[1]
    if e - frexp(r)[1] > 16:  # r cancelled much of x: take pi/2 to 33 more bits
        t0, w = t, nf * PIO2_HEAD2
        t = t0 - w
        w = nf * PIO2_TAIL2 - ((t0 - t) - w)
        r = t - w
        if e - frexp(r)[1] > 49:
            t0, w = t, nf * PIO2_HEAD3
            t = t0 - w
            w = nf * PIO2_TAIL3 - ((t0 - t) - w)
            r = t - w
    tail = (t - r) - w
    z = r * r
    p = _S3 + z * (_S5 + z * (_S7 + z * (_S9 + z * (_S11 + z * (_S13 + z * (_S15 + z * (_S17 + z * _S19)))))))
    s = r + (z * r * p + tail * (1.0 - 0.5 * z)) if x != 0.0 else x  # sin(r + tail); keeps -0.0
    half_z = 0.5 * z
    c = 1.0 - half_z  # cos(r + tail): 1 - r^2/2 rounded, then its rounding error and the rest
    q = _C4 + z * (_C6 + z * (_C8 + z * (_C10 + z * (_C12 + z * (_C14 + z * (_C16 + z * _C18))))))
    c = c + (((1.0 - c) - half_z) + (z * z * q - r * tail))
    quadrant = n & 3
    if quadrant == 0:
        return c, s
    if quadrant == 1:
        return -s, c
    if quadrant == 2:
        return -c, -s
    return s, -c


def sin(x: float) -> float:
    """The sine (cos_sin's)."""
    return cos_sin(x)[1]


def cos(x: float) -> float:
    """The cosine (cos_sin's)."""
    return cos_sin(x)[0]


def atan(x: float) -> float:
    """The arctangent, in [-pi/2, pi/2]: atan(c) + atan(t) with the series to t^19 for |t| < 1/8."""
    if x != x:
        return x
    a = abs(x)
    if a <= 2.4375:
        j = round(16.0 * a) if a >= 0.125 else 0
        c = j * 0.0625
        t = (a - c) / (1.0 + a * c)  # atan(a) = atan(c) + atan(t); a - c exact
        hi, lo, sign = ATAN_TABLE_HI[j], ATAN_TABLE_LO[j], 1.0
    else:
        u = 1.0 / a  # atan(a) = pi/2 - atan(u)
        j = round(16.0 * u)
        c = j * 0.0625
        t = (u - c) / (1.0 + u * c)
        hi, lo, sign = ATAN_COMPLEMENT_HI[j], ATAN_COMPLEMENT_LO[j], -1.0
    z = t * t
    series = t + t * z * (_A3 + z * (_A5 + z * (_A7 + z * (_A9 + z * (_A11 + z * (_A13 + z * (
        _A15 + z * (_A17 + z * _A19))))))))
    return copysign(hi + (lo + sign * series), x)


def complex_exp(z: complex) -> complex:
    """cmath.exp for finite z, as CPython computes it (cmath_exp_impl), on these exp, cos, sin; where
    the result overflows it is inf (cmath.exp raises OverflowError), as in the C twin."""
    if z.real > 708.3964185322641:  # CM_LOG_LARGE_DOUBLE: e^re would overflow before the product
        scale = exp(z.real - 1.0)
        c, s = cos_sin(z.imag)
        return complex(scale * c * 2.718281828459045, scale * s * 2.718281828459045)
    scale = exp(z.real)
    c, s = cos_sin(z.imag)
    return complex(scale * c, scale * s)


def hypot(x: float, y: float) -> float:
    """sqrt(x^2 + y^2) as x86-64 glibc 2.35 computes it (Borges's correction, no fused
    multiply-add; C. F. Borges, ACM TOMS 47(1), 2021), which cmath.sqrt calls; huge and tiny
    arguments scaled by 2^-600 (the C twin is cplx.h's cplx_hypot)."""
    if x != x or y != y or abs(x) == INF or abs(y) == INF:
        return INF if abs(x) == INF or abs(y) == INF else x + y
    x, y = abs(x), abs(y)
    ax, ay = (y, x) if x < y else (x, y)
    scale, eps = 2.409919865102884e-181, 5.551115123125783e-17  # 2^-600, 2^-54
    if ax > 6.703903964971299e+153:  # 2^511
        return ax + ay if ay <= ax * eps else _hypot_kernel(ax * scale, ay * scale) / scale
    if ay < 1.4916681462400413e-154:  # 2^-511
        return ax + ay if ax >= ay / eps else _hypot_kernel(ax / scale, ay / scale) * scale
    return ax + ay if ay <= ax * eps else _hypot_kernel(ax, ay)


def _hypot_kernel(ax: float, ay: float) -> float:
    """ax >= ay >= 0 with squares in range: the rounded root and Borges's correction."""
    h = sqrt(ax * ax + ay * ay)
    if h <= 2.0 * ay:
        delta = h - ay
        t1 = ax * (2.0 * delta - ax)
        t2 = (delta - 2.0 * (ax - ay)) * delta
    else:
        delta = h - ax
        t1 = 2.0 * delta * (ax - 2.0 * ay)
        t2 = (4.0 * delta - ay) * ay + delta * delta
    return h - (t1 + t2) / (2.0 * h)


def complex_sqrt(z: complex) -> complex:
    """cmath.sqrt as CPython computes it (cmath_sqrt_impl), on this hypot."""
    if z.real == 0.0 and z.imag == 0.0:
        return complex(0.0, z.imag)
    ax, ay = abs(z.real), abs(z.imag)
    if ax < 2.2250738585072014e-308 and ay < 2.2250738585072014e-308:  # DBL_MIN: hypot would be subnormal
        ax = ldexp(ax, 53)
        s = ldexp(sqrt(ax + hypot(ax, ldexp(ay, 53))), -27)
    else:
        ax /= 8.0
        s = 2.0 * sqrt(ax + hypot(ax, ay / 8.0))
    d = ay / (2.0 * s)
    if z.real >= 0.0:
        return complex(s, copysign(d, z.imag))
    return complex(d, copysign(s, z.imag))


def square(x: float) -> float:
    """x^2 as one rounded product. Python's x ** 2 calls the C library's pow, which is not
    correctly rounded (glibc's gives another last bit than x * x for about 1 square in 1000)."""
    return x * x
