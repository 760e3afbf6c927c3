"""Wheelset-roller mechanics, eq. 2-1 to 2-3, with the consistent torque balance.

    J_eqv d(omega_motor)/dt = T_e - 2 R_wheel F / i      (eq. 2-1, corrected: docs/physics.md)
    omega_wheel = omega_motor / i                          (eq. 2-2)
    J_roller d(omega_roller)/dt = 2 R_roller F            (eq. 2-3)

With a train load (``LoadParams``, docs/physics.md) the roller's load motor adds the
vehicle mass m carried by the wheelset as inertia and its running resistance F_res:
(J_roller + m R_roller^2) d(omega_roller)/dt = 2 R_roller F - R_roller F_res(v_roller).

F is the creep force of one wheel-roller contact (two contacts), positive
when it accelerates the roller.

The creep force is very stiff at small creepage (dF/dgamma ~ 4e5 N, growing
as 1/V), so explicit integrators need microsecond steps and fail near
standstill (docs/numerics.md). ``step`` integrates the rig with a method
that is stable for this mode at any speed: referred to the contact surfaces,
the rig has a momentum P = M_w v_w + M_r v_r, whose rate (i / R_wheel) T_e is
independent of F and is integrated exactly, and a creep velocity
dv = v_roller - v_wheel, which carries the stiff mode and is integrated by
the two-stage, L-stable, stiffly accurate SDIRK method of Alexander (1977),
each stage a safeguarded scalar Newton solve.
"""
from __future__ import annotations

import math
from typing import NamedTuple

from .elementary import square
from .parameters import ContactParams, LoadParams, PolachCondition, RigParams
from .polach import CreepLaw, creepage, traction_coefficient

#: Alexander's SDIRK2 diagonal coefficient, 1 - 1/sqrt(2)
_GAMMA = 1.0 - 1.0 / math.sqrt(2.0)


class SolverError(ArithmeticError):
    """An internal solve failed; the message names the quantity and the time."""


def derivatives(rig: RigParams, T_e: float, F: float, load: LoadParams = LoadParams(),
                omega_roller: float = 0.0) -> tuple[float, float]:
    """(d omega_motor/dt, d omega_roller/dt) from T_e [N.m] and the creep force F [N], eq. 2-1, 2-3
    (with ``load``: the vehicle's inertia and running resistance at ``omega_roller``)."""
    domega_motor = (T_e - 2.0 * rig.R_wheel * F / rig.gear_ratio) / rig.J_eqv
    resistance = load.resistance(rig.R_roller * omega_roller)
    J_roller = rig.J_roller + load.vehicle_mass * square(rig.R_roller)
    domega_roller = rig.R_roller * (2.0 * F - resistance) / J_roller
    return domega_motor, domega_roller


class RigOutputs(NamedTuple):
    """Everything a rig state implies: speeds, creepage, creep force, traction coefficient."""

    omega_motor: float
    omega_wheel: float
    omega_roller: float
    v_wheel: float
    v_roller: float
    V: float
    creepage: float
    creep_force: float
    mu: float
    adhesion: float


class ContactState(NamedTuple):
    """The creep force at a rig state and its slopes: where the implicit stages linearise."""

    dv: float  # creep velocity v_roller - v_wheel [m/s]
    V: float  # mean surface speed, eq. 2-11 [m/s]
    F: float  # creep force on the roller [N]
    slope_dv: float  # dF/d(dv) at fixed V
    slope_V: float  # dF/dV at fixed dv


def outputs(rig: RigParams, contact: ContactParams, cond: PolachCondition,
            omega_motor: float, omega_roller: float, force: float | None = None) -> RigOutputs:
    """Derived rig quantities (eq. 2-2, 2-8 to 2-12) at a state (``force``: the creep force
    there, if the caller has it: RigIntegrator.contact_state)."""
    omega_wheel = omega_motor / rig.gear_ratio  # eq. 2-2
    v_wheel = rig.R_wheel * omega_wheel
    v_roller = rig.R_roller * omega_roller
    V = 0.5 * (v_roller + v_wheel)  # eq. 2-11
    gamma = creepage(v_roller, v_wheel, contact.creep_speed_floor)  # eq. 2-12
    F = force if force is not None else CreepLaw(contact, rig.F_N).partials(cond, v_roller - v_wheel, V)[0]
    mu = traction_coefficient(cond, v_roller - v_wheel)  # eq. 2-10
    return RigOutputs(omega_motor, omega_wheel, omega_roller, v_wheel, v_roller, V,
                      gamma, F, mu, F / rig.F_N)


class RigIntegrator:
    """Advances the rig state (omega_motor, omega_roller) over a step with T_e held.

    ``step`` may be called with any h > 0; the integration is stable for any h
    (L-stable in the stiff creep mode) and second-order accurate.

    Each stage's Newton solve starts from the root of the stage equation with the creep
    force linearised at a nearby ``ContactState`` (the step's start, given by the caller
    as ``near``, then the previous stage's last evaluation), rather than from the explicit
    guess: in adhesion the first Newton step is then within the tolerance, and a stage
    costs one evaluation of the creep force instead of two. The guess changes where
    Newton starts, never what it converges to (within ``newton_tol``); the start state
    is a function of the rig state, so a restored state steps as the original did.
    """

    def __init__(self, rig: RigParams, contact: ContactParams, newton_tol: float = 1e-12,
                 max_iterations: int = 50, load: LoadParams = LoadParams()):
        self.rig = rig
        self.contact = contact
        self.load = load
        self._loaded = load != LoadParams()  # (no load: the paper's rig, not a term added as 0)
        self.newton_tol = newton_tol
        self.max_iterations = max_iterations
        self.law = CreepLaw(contact, rig.F_N)
        self.last: ContactState | None = None  # the last evaluation of the last step
        self._M_w = rig.M_wheel
        self._M_r = rig.M_roller + load.vehicle_mass  # the vehicle at the roller surface
        self._M = self._M_w + self._M_r
        self._c = 2.0 * (1.0 / self._M_r + 1.0 / self._M_w)  # d(dv)/dt per unit F
        self._dV_ddv = (self._M_w - self._M_r) / (2.0 * self._M)
        self._wheel_speed_per_omega = rig.R_wheel / rig.gear_ratio
        self._force_per_torque = rig.gear_ratio / rig.R_wheel

    def contact_state(self, cond: PolachCondition, omega_motor: float, omega_roller: float) -> ContactState:
        """The creep force and its slopes at a rig state (the ``near`` of the next step)."""
        v_w = self._wheel_speed_per_omega * omega_motor
        v_r = self.rig.R_roller * omega_roller
        dv, V = v_r - v_w, 0.5 * (v_r + v_w)  # eq. 2-11
        F, slope_dv, slope_V, _ = self.law.partials(cond, dv, V)
        return ContactState(dv, V, F, slope_dv, slope_V)

    def step(self, cond: PolachCondition, T_e: float, omega_motor: float,
             omega_roller: float, h: float, time: float = float("nan"),
             T_rate: float = 0.0, T_curvature: float = 0.0,
             near: ContactState | None = None) -> tuple[float, float]:
        """New (omega_motor, omega_roller) after h seconds [rad/s].

        The torque over the step is T_e + T_rate s + T_curvature s^2 (s from the step's
        start; constant by default). Each stage sees the torque at its own time, and
        the momentum takes the torque's exact integral. ``near``: the contact state at
        the start (``contact_state``), for the first stage's initial guess.
        """
        v_w = self._wheel_speed_per_omega * omega_motor
        v_r = self.rig.R_roller * omega_roller
        P0 = self._M_w * v_w + self._M_r * v_r
        dv0 = v_r - v_w
        k_T = self._force_per_torque  # dP/dt = (i / R_wheel) T_e - F_res
        # the running resistance, held at its value at the step's start: it changes over
        # hundreds of seconds (m / (B + 2 C v)), a step lasts microseconds (docs/physics.md)
        F_res = self.load.resistance(v_r) if self._loaded else 0.0
        roller_decel = F_res / self._M_r

        def impulse(s):
            return k_T * s * (T_e + s * (0.5 * T_rate + s * T_curvature / 3.0)) - F_res * s

        def forcing(s):  # the part of d(dv)/dt that T_e and the resistance drive
            return k_T * (T_e + s * (T_rate + s * T_curvature)) / self._M_w + roller_decel

        gh = _GAMMA * h
        # stage 1 at t + gamma h
        dv1 = self._solve_stage(cond, dv0, P0 + impulse(gh), gh, forcing(gh), time, near)
        k1 = (dv1 - dv0) / gh
        # stage 2 at t + h (stiffly accurate: the stage value is the result)
        base = dv0 + (1.0 - _GAMMA) * h * k1
        P1 = P0 + impulse(h)
        dv2 = self._solve_stage(cond, base, P1, gh, forcing(h), time, self.last)
        v_w1 = (P1 - self._M_r * dv2) / self._M
        v_r1 = v_w1 + dv2
        return v_w1 / self._wheel_speed_per_omega, v_r1 / self.rig.R_roller

    def _solve_stage(self, cond, base: float, P: float, gh: float, forcing: float,
                     time: float, near: ContactState | None) -> float:
        """Solve x = base + gh (c F(x, V(x)) - forcing) for the creep velocity x.

        g(x) = x - base - gh (c F - forcing) is increasing for |gamma| < 2, and
        |F| < (1 + 1/pi) mu0 F_N bounds the root: Newton steps that leave the
        bracket are replaced by bisection. The first guess: the root with F
        linearised at ``near`` (explicit, ``base``, without one).
        """
        F_N = self.rig.F_N
        bound = gh * self._c * (1.0 + 1.0 / math.pi) * cond.mu0 * F_N * 1.0001
        lo = base - gh * forcing - bound
        hi = base - gh * forcing + bound
        P_over_M = P / self._M
        x = base
        if near is not None:
            gain = gh * self._c  # g(x) = x - base - gain F(x) + gh forcing, F linear about near:
            dg = 1.0 - gain * (near.slope_dv + near.slope_V * self._dV_ddv)
            if dg > 0.0:
                x = (base - gh * forcing + gain * (near.F - near.slope_dv * near.dv
                                                   + near.slope_V * (P_over_M - near.V))) / dg
        x = min(max(x, lo), hi)
        partials = self.law.partials
        for _ in range(self.max_iterations):
            V = P_over_M + x * self._dV_ddv
            F, slope_dv, slope_V, _ = partials(cond, x, V)
            g = x - base - gh * (self._c * F - forcing)
            if g > 0.0:
                hi = x
            else:
                lo = x
            dg = 1.0 - gh * self._c * (slope_dv + slope_V * self._dV_ddv)
            x_new = x - g / dg if dg > 0.0 else 0.5 * (lo + hi)
            if not lo <= x_new <= hi:
                x_new = 0.5 * (lo + hi)
            if abs(x_new - x) <= self.newton_tol * (1.0 + abs(P_over_M)):
                self.last = ContactState(x, V, F, slope_dv, slope_V)
                return x_new
            x = x_new
        raise SolverError(
            f"rig creep velocity Newton solve did not converge at t={time:.9g} s "
            f"(dv={x!r} m/s, bracket [{lo!r}, {hi!r}])"
        )
