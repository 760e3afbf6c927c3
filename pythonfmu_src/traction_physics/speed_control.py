"""Discrete speed PI that turns the speed error into the torque command T_e* (Fig. 8)."""
from __future__ import annotations

from .parameters import SpeedLoopParams


class SpeedController:
    """T_e* = K_p e + K_i sum(e T_s), limited to +-T_max, e = omega* - omega_motor.

    Anti-windup by back-calculation with gain 1/K_p: while the output is limited
    the integrator tracks the value that keeps the output at the limit.
    """

    def __init__(self, params: SpeedLoopParams):
        self.params = params
        self.integ = 0.0
        #: the command the last sample would have given without any limit [N.m]
        self.unlimited = 0.0

    def sample(self, omega_ref: float, omega_motor: float, limit=None) -> float:
        """One sample: speed command and measured motor speed [rad/s] -> T_e* [N.m].

        ``limit`` [N.m], if given, replaces T_max for this sample (the re-adhesion
        controller's command saturator): one magnitude, or (braking, driving)
        magnitudes; the anti-windup works against it. ``unlimited`` is then the
        command before the limit.
        """
        p = self.params
        if limit is None:
            low, high = -p.T_max, p.T_max
        elif isinstance(limit, tuple):
            low, high = -limit[0], limit[1]
        else:
            low, high = -limit, limit
        error = omega_ref - omega_motor
        self.unlimited = unlimited = p.K_p * error + self.integ
        limited = max(low, min(high, unlimited))
        self.integ += p.K_i * p.sample_time * (error + (limited - unlimited) / p.K_p)
        return limited
