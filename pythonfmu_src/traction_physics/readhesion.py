"""Re-adhesion controller of section 4.1 and Fig. 9.

1. The optimum creepage gamma_opt of each Table 1 condition at the paper's Fig. 2
   conditions (F_N, reference speed 10 m/s), interpolated linearly in the
   estimated mu0 ("determined using linear interpolation", 4.1).
2. F_opt, eq. 4-2: the creep force at gamma_opt with the estimated traction
   coefficient.
3. The torque limit, eq. 4-1, T_limit = (R_wheel / i) F_opt + J_eqv d(omega)/dt,
   read with the two contacts of the consistent torque balance (docs/physics.md)
   and with d(omega)/dt the motor acceleration at which the roller follows when
   both contacts carry F_opt: d(omega_roller)/dt = 2 R_roller F_opt / J_roller,
   d(omega_motor)/dt = (i R_roller / R_wheel) d(omega_roller)/dt. So
   T_limit = 2 F_opt (R_wheel / i + J_eqv i R_roller^2 / (R_wheel J_roller)),
   the largest torque at which the wheel need not slip.
4. The command saturator clamps the speed loop's T_e* to +-T_limit (it is the
   speed PI's own limit, so its anti-windup sees it), and a PI on the error
   between that command and the estimated torque trims the command to the motor.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .elementary import square
from .parameters import ContactParams, ParameterError, RigParams, param
from .polach import TABLE1, CreepLaw, FrictionInterpolation, optimum_creepage


@dataclass(frozen=True)
class ReadhesionParams:
    """reference_speed [m/s]: where gamma_opt is read off the creep curves (Fig. 2);
    torque_kp [1], torque_ki [1/s]: the PI on the torque error (Fig. 9);
    torque_rate [N.m/s]: how fast the command's magnitude may rise (it may fall at
    once), so that the estimator sees a slip begin before the torque has run far
    past what the rail carries; 0 (default): no ramp; sample_time [s]."""

    reference_speed: float = param(10.0, unit="m/s", description="Speed at which the optimum creepage is read (Fig. 2)")
    torque_kp: float = param(0.0, unit="1", description="Proportional gain of the torque PI (Fig. 9)")
    torque_ki: float = param(20.0, unit="1/s", description="Integral gain of the torque PI (Fig. 9)")
    torque_rate: float = param(0.0, unit="N.m/s", description="Largest rise rate of the torque command's magnitude "
                               "(0: no ramp)")
    sample_time: float = 1e-4

    def __post_init__(self):
        if not self.reference_speed > 0:
            raise ParameterError(f"ReadhesionParams.reference_speed must be > 0 m/s, got {self.reference_speed!r}")
        if not (math.isfinite(self.torque_rate) and self.torque_rate >= 0):
            raise ParameterError(f"ReadhesionParams.torque_rate must be >= 0 N.m/s (0: no ramp), got "
                                 f"{self.torque_rate!r}")
        if not (self.torque_kp >= 0 and self.torque_ki >= 0):
            raise ParameterError(f"ReadhesionParams.torque_kp and torque_ki must be >= 0, got "
                                 f"{self.torque_kp!r}, {self.torque_ki!r}")
        if not self.sample_time > 0:
            raise ParameterError(f"ReadhesionParams.sample_time must be > 0 s, got {self.sample_time!r}")


class TorqueLimit:
    """gamma_opt(mu0), F_opt (eq. 4-2) and T_limit (eq. 4-1) for the estimator's rig."""

    def __init__(self, rig: RigParams, contact: ContactParams, params: ReadhesionParams,
                 table: dict = TABLE1):
        self._friction = FrictionInterpolation(table)
        self._law = CreepLaw(contact, rig.F_N)
        points = sorted((c.mu0, optimum_creepage(c, contact, rig.F_N, params.reference_speed)[0])
                        for c in table.values())
        self.mu0_points = [p[0] for p in points]
        self.gamma_points = [p[1] for p in points]
        # (upper mu0, lower mu0, gamma_opt there, its slope in mu0) of each interval
        self._segments = [(x1, x0, y0, (y1 - y0) / (x1 - x0))
                          for (x0, y0), (x1, y1) in zip(points, points[1:])]
        r = rig
        self._torque_per_force = 2.0 * (r.R_wheel / r.gear_ratio
                                        + r.J_eqv * r.gear_ratio * square(r.R_roller) / (r.R_wheel * r.J_roller))

    def gamma_opt(self, mu0: float) -> float:
        """Optimum creepage interpolated linearly in mu0 between the Table 1 conditions."""
        if mu0 <= self.mu0_points[0]:
            return self.gamma_points[0]
        for upper, lower, gamma, slope in self._segments:
            if mu0 <= upper:
                return gamma + slope * (mu0 - lower)
        return self.gamma_points[-1]

    def limit(self, mu: float, mu0: float, creepage: float = 0.0,
              creep_force: float = 0.0) -> tuple[float, float, float]:
        """(T_limit [N.m], F_opt [N], gamma_opt [1]) for the estimated traction and friction
        coefficients.

        Beyond the optimum creepage the limit is also held at the torque the estimated
        creep force carries (eq. 4-1 with |F| for F_opt): a wheel that slips further
        than gamma_opt gets no more torque than the rail is giving, whatever mu0 the
        estimator has learnt so far.
        """
        gamma_opt = self.gamma_opt(mu0)
        F_opt = self._law.optimum_force(self._friction(mu0), mu, gamma_opt)  # eq. 4-2
        if abs(creepage) > gamma_opt:
            F_opt = min(F_opt, abs(creep_force))
        return self._torque_per_force * F_opt, F_opt, gamma_opt  # eq. 4-1


class TorqueTrim:
    """The smoothing of Fig. 9: the PI on the error between the limited command and the
    estimated torque, then a ramp on the rise of the command's magnitude."""

    def __init__(self, params: ReadhesionParams):
        self.params = params
        self.integ = 0.0
        self.last = 0.0

    def sample(self, command: float, estimated: float, limit: float) -> float:
        p = self.params
        error = command - estimated
        unlimited = command + p.torque_kp * error + self.integ
        limited = max(-limit, min(limit, unlimited))
        if limited == unlimited:  # integrate only while inside the limit (anti-windup)
            self.integ += p.torque_ki * p.sample_time * error
        rise = p.torque_rate * p.sample_time
        if rise and abs(limited) > abs(self.last) + rise:  # a larger magnitude, at most one ramp step
            limited = math.copysign(abs(self.last) + rise, limited) if limited * self.last >= 0 \
                else math.copysign(rise, limited)
        self.last = limited
        return limited
