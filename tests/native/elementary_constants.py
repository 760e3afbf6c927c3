"""The constants of the elementary functions (traction_physics/elementary.py and its C twin
native/traction_physics/elementary.h) derived anew from decimal arithmetic at 80 digits: pi by
Machin's formula, ln 2 by decimal's ln, 2^(j/32) by decimal's exp and atan(j/16) by its series.
``python tests/native/elementary_constants.py`` prints them as the two files write them; the
tests compare the files against them, so a mistyped digit cannot hide."""
from __future__ import annotations

import math
from decimal import Decimal, getcontext

getcontext().prec = 80
_TINY = Decimal(10) ** -78  # relative


def decimal_atan(x: Decimal) -> Decimal:
    """atan(x): halved with atan(x) = 2 atan(x / (1 + sqrt(1 + x^2))) to |x| <= 0.1, then the series."""
    halvings = 0
    while abs(x) > Decimal("0.1"):
        x = x / (1 + (1 + x * x).sqrt())
        halvings += 1
    total, power, k = Decimal(0), x, 0
    while abs(power) > _TINY * abs(x):
        total += (power if k % 2 == 0 else -power) / (2 * k + 1)
        power *= x * x
        k += 1
    return total * 2 ** halvings


PI = 16 * decimal_atan(Decimal(1) / 5) - 4 * decimal_atan(Decimal(1) / 239)  # Machin
LN2 = Decimal(2).ln()


def truncated(v: Decimal, bits: int) -> float:
    """v's first ``bits`` significant bits, the rest dropped (toward zero): a head whose
    products with small integers are exact."""
    _, e = math.frexp(float(v))
    shift = bits - e
    return math.ldexp(float(int(v * Decimal(2) ** shift)), -shift)


def head_tail(v: Decimal, bits: int) -> tuple[float, float]:
    """v as a head of ``bits`` bits and the nearest double to the rest."""
    head = truncated(v, bits)
    return head, float(v - Decimal(head))


def hi_lo(v: Decimal) -> tuple[float, float]:
    """v as the nearest double and the nearest double to the rest."""
    hi = float(v)
    return hi, float(v - Decimal(hi))


def constants() -> dict[str, tuple[float, ...]]:
    """Every constant by its name in elementary.py, each a tuple of doubles."""
    c = {}
    c["EXP_INV_STEP"] = (float(32 / LN2),)
    c["EXP_STEP_HEAD"], c["EXP_STEP_TAIL"] = ((x,) for x in head_tail(LN2 / 32, 32))
    two_j = [hi_lo((Decimal(j) / 32 * LN2).exp()) for j in range(32)]
    c["EXP_TABLE_HI"] = tuple(hi for hi, _ in two_j)
    c["EXP_TABLE_LO"] = tuple(lo for _, lo in two_j)
    c["EXP_TAYLOR"] = tuple(float(Decimal(1) / math.factorial(n)) for n in range(3, 7))
    c["LOG_LN2_HEAD"], c["LOG_LN2_TAIL"] = ((x,) for x in head_tail(LN2, 42))
    c["LOG_SQRT_HALF"] = (float((Decimal(1) / 2).sqrt()),)
    c["LOG_SERIES"] = tuple(float(Decimal(2) / (2 * i + 1)) for i in range(1, 12))
    for n in (1, 2, 3):  # pi/2 in three heads of 33 bits and the tail after each
        rest = PI / 2 - sum(Decimal(c[f"PIO2_HEAD{k}"][0]) for k in range(1, n))
        c[f"PIO2_HEAD{n}"], c[f"PIO2_TAIL{n}"] = ((x,) for x in head_tail(rest, 33))
    c["TWO_OVER_PI"] = (float(2 / PI),)
    c["SIN_TAYLOR"] = tuple(float(Decimal((-1) ** k) / math.factorial(2 * k + 1)) for k in range(1, 10))
    c["COS_TAYLOR"] = tuple(float(Decimal((-1) ** k) / math.factorial(2 * k)) for k in range(2, 10))
    c["ATAN_SERIES"] = tuple(float(Decimal((-1) ** k) / (2 * k + 1)) for k in range(1, 10))
    atan_j = [hi_lo(decimal_atan(Decimal(j) / 16)) for j in range(40)]
    c["ATAN_TABLE_HI"] = tuple(hi for hi, _ in atan_j)
    c["ATAN_TABLE_LO"] = tuple(lo for _, lo in atan_j)
    complement = [hi_lo(PI / 2 - decimal_atan(Decimal(j) / 16)) for j in range(8)]
    c["ATAN_COMPLEMENT_HI"] = tuple(hi for hi, _ in complement)
    c["ATAN_COMPLEMENT_LO"] = tuple(lo for _, lo in complement)
    return c


if __name__ == "__main__":
    for name, values in constants().items():
        print(name, " ".join(v.hex() for v in values))
