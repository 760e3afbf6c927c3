"""The sensors' random numbers: Python's Mersenne Twister (random.Random, whose random() the C twin
random.c reproduces bit for bit) with Python's own gauss() algorithm (the Box-Muller transform as
Lib/random.py writes it, two normal deviates from two uniform ones, the second kept for the next
call) on the project's log, cos and sin (elementary.py), not the C library's: so the noise is the
same on every platform, in Python and in C (tp_random_gauss)."""
from __future__ import annotations

import math
import random

from .elementary import cos_sin, log

TWO_PI = 2.0 * 3.141592653589793  # Lib/random.py's TWOPI


class SensorNoise(random.Random):
    """random.Random whose gauss() calls elementary.py's functions; state as random.Random's."""

    def gauss(self, mu: float = 0.0, sigma: float = 1.0) -> float:
        z = self.gauss_next
        self.gauss_next = None
        if z is None:
            x2pi = self.random() * TWO_PI
            g2rad = math.sqrt(-2.0 * log(1.0 - self.random()))
            cos_x, sin_x = cos_sin(x2pi)
            z = cos_x * g2rad
            self.gauss_next = sin_x * g2rad
        return mu + z * sigma
