"""Polach creep force and creepage, eq. 2-8 to 2-12.

Notation is Polach's (Wear 258, 2005): mu = mu0 ((1 - A) exp(-B w) + A) with
w the slip velocity [m/s], A = mu_inf / mu0 and B [s/m]. The paper's Table 1
labels these "D" and "B" the other way round; ``TABLE1`` is Polach's reading,
``TABLE1_LITERAL`` the paper's literal one (docs/physics.md).

Sign convention (docs/physics.md): creepage is negative while the wheel drives
(wheel surface faster than the roller) and the creep force is positive when it
accelerates the roller.
"""
from __future__ import annotations

import math

from .elementary import atan, exp, log
from .parameters import ContactParams, ParameterError, PolachCondition

#: The paper's Table 1 in Polach's notation: its "B" (0.4 throughout) is
#: Polach's A, its "D" is Polach's B [s/m] (Polach 2005, Table 2).
TABLE1 = {
    "dry": PolachCondition(mu0=0.55, A=0.40, B=0.60),
    "wet": PolachCondition(mu0=0.30, A=0.40, B=0.20),
    "low": PolachCondition(mu0=0.06, A=0.40, B=0.20),
    "very_low": PolachCondition(mu0=0.03, A=0.40, B=0.10),
}

#: Table 1 read literally against eq. 2-10: A = "D", B = "B" = 0.4 s/m.
TABLE1_LITERAL = {
    "dry": PolachCondition(mu0=0.55, A=0.60, B=0.40),
    "wet": PolachCondition(mu0=0.30, A=0.20, B=0.40),
    "low": PolachCondition(mu0=0.06, A=0.20, B=0.40),
    "very_low": PolachCondition(mu0=0.03, A=0.10, B=0.40),
}

READINGS = {"polach": TABLE1, "literal": TABLE1_LITERAL}


def table1(name: str, reading: str = "polach") -> PolachCondition:
    """A named Table 1 condition ('dry', 'wet', 'low', 'very_low') in a given reading."""
    if reading not in READINGS:
        raise ParameterError(f"Table 1 reading must be one of {sorted(READINGS)}, got {reading!r}")
    table = READINGS[reading]
    if name not in table:
        raise ParameterError(f"Table 1 condition must be one of {sorted(table)}, got {name!r}")
    return table[name]


def creepage(v_roller: float, v_wheel: float, speed_floor: float = 0.0) -> float:
    """Longitudinal creepage, eq. 2-12: 2 (v_roller - v_wheel) / (v_roller + v_wheel).

    Written as (v_roller - v_wheel) / max(|V|, speed_floor) with V of eq. 2-11, so it
    keeps its meaning when running backwards and stays finite at standstill.
    """
    V = 0.5 * (v_roller + v_wheel)
    return (v_roller - v_wheel) / max(abs(V), speed_floor)


def traction_coefficient(cond: PolachCondition, slip_velocity: float) -> float:
    """Traction coefficient mu, eq. 2-10 in Polach's notation; w = |gamma| V [m/s]."""
    return cond.mu0 * ((1.0 - cond.A) * exp(-cond.B * abs(slip_velocity)) + cond.A)


def _shape(cond: PolachCondition, eps: float) -> float:
    """The bracket of eq. 2-8: k_A eps / (1 + (k_A eps)^2) + arctan(k_S eps)."""
    ka_eps = cond.k_A * eps
    return ka_eps / (1.0 + ka_eps * ka_eps) + atan(cond.k_S * eps)


def polach_force(cond: PolachCondition, contact: ContactParams, F_N: float,
                 gamma: float, V: float) -> float:
    """Polach's creep force magnitude-with-sign of gamma, eq. 2-8 and 2-9 [N].

    Odd in gamma; the force on the roller is ``-polach_force`` (see creep_force).
    """
    mu = traction_coefficient(cond, gamma * V)
    eps = contact.stiffness * gamma / (F_N * mu)  # eq. 2-9
    return 2.0 * F_N * mu / math.pi * _shape(cond, eps)  # eq. 2-8


def creep_force(cond: PolachCondition, contact: ContactParams, F_N: float,
                v_roller: float, v_wheel: float) -> float:
    """Creep force on one wheel-roller contact, positive when it accelerates the roller [N]."""
    V = 0.5 * (v_roller + v_wheel)
    gamma = creepage(v_roller, v_wheel, contact.creep_speed_floor)
    return -polach_force(cond, contact, F_N, gamma, max(abs(V), contact.creep_speed_floor))


class CreepLaw:
    """Eq. 2-8 to 2-10 for one contact and normal force: the creep force on the roller
    and its partials, with the contact's constants computed once (the rig's Newton solve
    and the estimator ask for them several times a step)."""

    def __init__(self, contact: ContactParams, F_N: float):
        self.contact, self.F_N = contact, F_N
        self.stiffness = contact.stiffness  # k_c of eq. 2-9
        self.speed_floor = contact.creep_speed_floor
        self._eps_scale = self.stiffness / F_N  # eq. 2-9: eps = (k_c / F_N) gamma / mu
        self._force_scale = -2.0 * F_N / math.pi  # eq. 2-8, the force on the roller
        self._slope_scale = -2.0 * self.stiffness / math.pi

    def partials(self, cond: PolachCondition, dv: float,
                 V: float) -> tuple[float, float, float, float]:
        """(F, dF/d(dv) at fixed V, dF/dV at fixed dv, dF/d(mu0) at fixed A, B) [N, N.s/m, N.s/m, N].

        dv = v_roller - v_wheel [m/s], V the mean surface speed of eq. 2-11 [m/s]; below
        the creep speed floor |V| is held at the floor (and dF/dV = 0). The bracket of
        eq. 2-8 and its slope in eps are written out here (the bracket alone: ``_shape``).
        """
        floor = self.speed_floor
        V_eff = max(abs(V), floor)
        gamma = dv / V_eff
        A, mu0 = cond.A, cond.mu0
        decay = exp(-cond.B * abs(dv))  # slip velocity w = |gamma| V = |dv|
        shape_factor = (1.0 - A) * decay + A  # mu / mu0, eq. 2-10
        mu = mu0 * shape_factor
        eps = self._eps_scale * gamma / mu  # eq. 2-9
        k_A, k_S = cond.k_A, cond.k_S
        ka_eps = k_A * eps
        ka_eps2 = ka_eps * ka_eps
        ks_eps = k_S * eps
        q = 1.0 + ka_eps2
        h = ka_eps / q + atan(ks_eps)  # the bracket of eq. 2-8
        h_slope = k_A * (1.0 - ka_eps2) / (q * q) + k_S / (1.0 + ks_eps * ks_eps)
        force = self._force_scale * mu * h  # eq. 2-8
        dforce_dgamma = self._slope_scale * h_slope
        dforce_dmu = self._force_scale * (h - eps * h_slope)
        dmu_ddv = -mu0 * (1.0 - A) * cond.B * decay * math.copysign(1.0, dv)
        slope_dv = dforce_dgamma / V_eff + dforce_dmu * dmu_ddv
        slope_V = -dforce_dgamma * gamma / V_eff if abs(V) > floor else 0.0
        if V < 0.0:
            slope_V = -slope_V
        return force, slope_dv, slope_V, dforce_dmu * shape_factor

    def optimum_force(self, cond: PolachCondition, mu: float, gamma_opt: float) -> float:
        """F_opt of eq. 4-2: the creep force at gamma_opt for the traction coefficient mu [N]."""
        eps = self.stiffness * gamma_opt / (self.F_N * mu)  # eq. 2-9 at gamma_opt
        return 2.0 * self.F_N * mu / math.pi * _shape(cond, eps)


def optimum_creepage(cond: PolachCondition, contact: ContactParams, F_N: float,
                     V: float, gamma_max: float = 1.0) -> tuple[float, float]:
    """Creepage gamma_opt > 0 that maximises eq. 2-8 at forward speed V, and that peak force.

    The curve is searched on a logarithmic grid in (1e-6, gamma_max], then refined
    by bounded Brent minimisation around the best grid point. If the curve still
    rises at gamma_max (slow speeds, see docs/physics.md) gamma_max is returned.
    Returns (gamma_opt [1], F_max [N]).
    """
    if not V > 0:
        raise ParameterError(f"optimum_creepage needs forward speed V > 0 m/s, got {V!r}")
    if not 0 < gamma_max <= 2:
        raise ParameterError(f"optimum_creepage needs 0 < gamma_max <= 2, got {gamma_max!r}")
    from scipy.optimize import minimize_scalar

    def force(log_gamma: float) -> float:
        return polach_force(cond, contact, F_N, exp(log_gamma), V)

    lo, hi = log(1e-6), log(gamma_max)
    n = 400
    grid = [lo + (hi - lo) * k / n for k in range(n + 1)]
    k_best = max(range(n + 1), key=lambda k: force(grid[k]))
    if k_best == n:
        return gamma_max, force(hi)
    bracket = (grid[max(k_best - 1, 0)], grid[k_best + 1])
    result = minimize_scalar(lambda x: -force(x), bounds=bracket, method="bounded",
                             options={"xatol": 1e-10})
    return exp(result.x), -result.fun


class FrictionInterpolation:
    """The Polach condition for a friction coefficient mu0, interpolated linearly in mu0
    between the conditions of a table (Table 1) and held beyond its ends, for callers
    that ask every sample.

    The table is sorted once into segments (lower mu0, the other values there and
    their slopes in mu0), and the last answer is kept (the estimator asks for the
    same mu0 several times a sample). An interpolated condition is built without
    PolachCondition's checks: A, B, k_A and k_S are convex combinations of (or equal
    to) a checked condition's, which keeps every bound, so only mu0 needs checking
    (positive and finite).
    """

    def __init__(self, table: dict):
        self._ordered = ordered = sorted(table.values(), key=lambda c: c.mu0)
        self._segments = []  # (upper mu0, lower mu0, (A, B, k_A, k_S) there, their slopes in mu0)
        for lo, hi in zip(ordered, ordered[1:]):
            span = hi.mu0 - lo.mu0
            values = (lo.A, lo.B, lo.k_A, lo.k_S)
            slopes = tuple((b - a) / span for a, b in zip(values, (hi.A, hi.B, hi.k_A, hi.k_S)))
            self._segments.append((hi.mu0, lo.mu0, values, slopes))
        self._last_mu0, self._last = None, None

    def __call__(self, mu0: float) -> PolachCondition:
        if mu0 != self._last_mu0:
            self._last = self._interpolate(mu0)
            self._last_mu0 = mu0
        return self._last

    def _interpolate(self, mu0: float) -> PolachCondition:
        ordered = self._ordered
        if not (mu0 > 0.0 and math.isfinite(mu0)):
            first = ordered[0]
            return PolachCondition(mu0, first.A, first.B, first.k_A, first.k_S)  # raises, naming mu0
        if mu0 <= ordered[0].mu0:
            return _held(mu0, ordered[0])
        for upper, lower, (A, B, k_A, k_S), (dA, dB, dk_A, dk_S) in self._segments:
            if mu0 <= upper:
                w = mu0 - lower
                return _trusted_condition(mu0, A + w * dA, B + w * dB, k_A + w * dk_A, k_S + w * dk_S)
        return _held(mu0, ordered[-1])


def _held(mu0: float, end: PolachCondition) -> PolachCondition:
    """The condition at a table's end, with another mu0 (held beyond the end)."""
    return _trusted_condition(mu0, end.A, end.B, end.k_A, end.k_S)


def _trusted_condition(mu0: float, A: float, B: float, k_A: float, k_S: float) -> PolachCondition:
    """A PolachCondition whose values are known to pass its checks (see FrictionInterpolation)."""
    cond = object.__new__(PolachCondition)
    object.__setattr__(cond, "__dict__", {"mu0": mu0, "A": A, "B": B, "k_A": k_A, "k_S": k_S})
    return cond
