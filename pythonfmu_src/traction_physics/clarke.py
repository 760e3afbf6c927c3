"""Phase (a, b, c) <-> stationary (alpha, beta) transforms, amplitude invariant.

Amplitude invariant (the factor 2/3) so that a balanced phase current of peak
I gives |i_alpha + j i_beta| = I, and the torque carries the factor 3/2
(docs/physics.md). The zero-sequence component is dropped: the machine is
star-connected with an isolated neutral.
"""
from __future__ import annotations

import math

_SQRT3_2 = math.sqrt(3.0) / 2.0
_INV_SQRT3 = 1.0 / math.sqrt(3.0)


def abc_to_alpha_beta(x_a: float, x_b: float, x_c: float) -> tuple[float, float]:
    """Clarke transform: (2/3)(x_a - (x_b + x_c)/2), (x_b - x_c)/sqrt(3)."""
    return (2.0 * x_a - x_b - x_c) / 3.0, (x_b - x_c) * _INV_SQRT3


def alpha_beta_to_abc(x_alpha: float, x_beta: float) -> tuple[float, float, float]:
    """Inverse Clarke transform (zero sequence zero)."""
    return (
        x_alpha,
        -0.5 * x_alpha + _SQRT3_2 * x_beta,
        -0.5 * x_alpha - _SQRT3_2 * x_beta,
    )


def park(x_alpha: float, x_beta: float, cos_t: float, sin_t: float) -> tuple[float, float]:
    """Stationary -> synchronous frame at angle theta (given as cos, sin)."""
    return cos_t * x_alpha + sin_t * x_beta, -sin_t * x_alpha + cos_t * x_beta


def inverse_park(x_d: float, x_q: float, cos_t: float, sin_t: float) -> tuple[float, float]:
    """Synchronous -> stationary frame at angle theta (given as cos, sin)."""
    return cos_t * x_d - sin_t * x_q, sin_t * x_d + cos_t * x_q
