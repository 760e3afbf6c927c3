"""The robust re-adhesion limiter: eq. 4-1 and 4-2 at a creepage target read off the
creep curve at the current speed, a memory of the adhesion the rail has shown, and a
creepage feedback that pulls a slipping wheel back (docs/estimator.md).

1. Target creepage gamma*: the smallest creepage at which the creep force of eq.
   2-8 to 2-10, at the estimated speed V and friction mu0, reaches ``force_share``
   of the curve's peak, and at most ``creepage_cap``. At line speed (the paper's
   Fig. 2, 10 m/s) the peak is sharp and gamma* lies just on its stable side; at the
   rig's 0.2-0.3 m/s the curve is flat and rises to large creepage (the peak's
   creepage means nothing there), and gamma* is where it has levelled off.
   The paper reads gamma_opt off the 10 m/s curves whatever the speed (4.1); that
   stays in the paper method (``readhesion.TorqueLimit``).
2. F_opt, eq. 4-2: the creep force at gamma*; the torque limit of eq. 4-1 read with
   both contacts and the acceleration at which the roller follows (as
   ``readhesion.TorqueLimit``): T_adh = k F_opt / (1 - rho), k = 2 R_wheel / i,
   rho = J_eqv / J.
3. The adhesion memory: while the contact is saturated (the friction is observable,
   ``saturated``) the limit is T_adh of the estimated friction, and it is remembered
   after the wheel has re-adhered, for either direction: rail conditions persist, and
   the next manoeuvre, braking or driving, meets the limit the rail has shown. A
   remembered limit that holds the command while the motor gives it (90 %) and the
   wheel adheres well below gamma* (``probe_share``) is raised by ``probe_growth`` a
   sample, until the wheel slips or the limit passes the drive's own: the rail has
   dried. The drive's torque rises
   only some 250 N.m a sample, so a probe that grows threefold a sample costs a dry
   manoeuvre about a sample. Before any slip there is no memory and no limit: the
   friction is unknown, and a limit from the prior would cut a dry rail's torque for
   nothing (an unannounced slip is met by the estimator's refit and point 4).
4. Creepage feedback: beyond gamma*, in the direction the torque drives, the limit
   falls by K (gamma_ahead - gamma*). The creepage obeys d(gamma)/dt = (T_e - T_adh) /
   (rho J omega) (slip_observer), so K = rho J |omega| / (n h) closes a first-order
   loop with a time constant of n samples (``response_samples``): a wheel that
   slips past the target gets less torque than the rail carries until it is back.
   gamma_ahead is the creepage one sample ahead at the torque the motor gives now:
   the drive takes about a sample to follow a new command, and in that sample a
   wheel driven far past the adhesion limit gains several percent of creepage.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .elementary import exp, log
from .parameters import ContactParams, ParameterError, RigParams, param
from .polach import TABLE1, FrictionInterpolation, polach_force

#: why the torque is limited (the controller FMU's ``limit_reason``)
NO_LIMIT, DRIVE_LIMIT, ADHESION_LIMIT, CREEPAGE_FEEDBACK = 0, 1, 2, 3


@dataclass(frozen=True)
class AdhesionLimitParams:
    """force_share [1]: gamma* is where the creep force reaches this share of the curve's
    peak; creepage_cap [1]: gamma* is at most this; response_samples [1]: the creepage
    feedback's time constant in samples; probe_share [1], probe_growth [1]: a
    remembered limit grows by probe_growth a sample while it holds the command and the
    creepage stays below probe_share of gamma*."""

    force_share: float = param(0.97, unit="1", description="The optimum creepage is where the creep force "
                               "reaches this share of its peak")
    creepage_cap: float = param(0.03, unit="1", description="Largest optimum creepage")
    response_samples: float = param(2.0, unit="1", description="Time constant of the creepage feedback, in samples")
    probe_share: float = 0.5
    probe_growth: float = 3.0

    def __post_init__(self):
        for name, low, high in (("force_share", 0.0, 1.0), ("creepage_cap", 0.0, 1.0), ("probe_share", 0.0, 1.0)):
            value = getattr(self, name)
            if not low < value <= high or (name == "force_share" and value == 1.0):
                raise ParameterError(f"AdhesionLimitParams.{name} must be in ({low:g}, {high:g}), got {value!r}")
        for name in ("response_samples", "probe_growth"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 1):
                raise ParameterError(f"AdhesionLimitParams.{name} must be >= 1, got {value!r}")


@dataclass(frozen=True)
class Limit:
    positive: float  # largest torque command [N.m]
    negative: float  # largest braking torque command, as a magnitude [N.m]
    creepage_target: float  # gamma* [1]
    adhesion_torque: float  # T_adh at gamma*, eq. 4-1 [N.m]
    reason: int  # NO_LIMIT, DRIVE_LIMIT, ADHESION_LIMIT, CREEPAGE_FEEDBACK


class AdhesionLimit:
    """gamma*, T_adh (eq. 4-1, 4-2), the adhesion memory and the creepage feedback."""

    #: gamma* is computed at the centre of a bin of V and mu0, bins 2 % wide in each: a
    #: function of (V, mu0) alone (so a restored state gives the same limit), computed
    #: again only when a bin changes
    BIN = log(1.02)

    def __init__(self, rig: RigParams, contact: ContactParams, params: AdhesionLimitParams,
                 h: float, table: dict = TABLE1):
        self.rig, self.contact, self.params, self.h = rig, contact, params, h
        self._friction = FrictionInterpolation(table)
        self._rho = rig.J_eqv / rig.J_total
        self._torque_per_force = 2.0 * rig.R_wheel / rig.gear_ratio / (1.0 - self._rho)  # eq. 4-1
        self._cache = None  # (bin of V, bin of mu0, gamma*)
        self.memory = math.inf  # the remembered adhesion limit [N.m]; inf: none

    def target(self, V: float, mu0: float) -> tuple[float, float]:
        """(gamma*, F_opt at gamma* [N], eq. 4-2): gamma* for the centre of V's and mu0's bins,
        F_opt at V and mu0 themselves."""
        V = max(abs(V), self.contact.creep_speed_floor)
        bins = (round(log(V) / self.BIN), round(log(mu0) / self.BIN))
        if self._cache is None or bins != self._cache[:2]:
            self._cache = (*bins, self._target_creepage(exp(bins[0] * self.BIN), exp(bins[1] * self.BIN)))
        gamma = self._cache[2]
        return gamma, polach_force(self._friction(mu0), self.contact, self.rig.F_N, gamma, V)

    def _target_creepage(self, V: float, mu0: float) -> float:
        """The smallest creepage with force_share of the peak force, at most creepage_cap."""
        cond, F_N = self._friction(mu0), self.rig.F_N

        def force(log_gamma: float) -> float:
            return polach_force(cond, self.contact, F_N, exp(log_gamma), V)

        lo, hi = log(1e-5), 0.0  # gamma in (1e-5, 1]
        a, b = lo, hi
        golden = (math.sqrt(5.0) - 1.0) / 2.0
        for _ in range(40):  # golden section for the peak (the curve is unimodal in log gamma)
            m1, m2 = b - golden * (b - a), a + golden * (b - a)
            if force(m1) < force(m2):
                a = m1
            else:
                b = m2
        peak_at = 0.5 * (a + b)
        wanted = self.params.force_share * force(peak_at)
        a, b = lo, peak_at
        for _ in range(40):  # bisection on the rising side
            m = 0.5 * (a + b)
            a, b = (m, b) if force(m) < wanted else (a, m)
        return min(exp(b), self.params.creepage_cap)

    def limit(self, creepage: float, slip: float, V: float, mu0: float, saturated: bool, limited: bool,
              omega_motor: float, inertia: float, torque: float, T_max: float) -> Limit:
        """The torque limits for the estimated state. ``slip`` > 0: the wheel runs ahead in the
        direction a positive torque drives it; ``saturated``: the contact is saturated
        (the friction estimate is the rail's); ``limited``: the last command was held by
        the adhesion limit; ``torque``: the motor's torque now."""
        p = self.params
        gamma_target, F_opt = self.target(V, mu0)
        T_adh = self._torque_per_force * F_opt  # eq. 4-1 with eq. 4-2
        probing = limited and abs(torque) >= 0.9 * self.memory and abs(creepage) < p.probe_share * gamma_target
        self._remember(T_adh, saturated, probing, T_max)
        positive = negative = min(self.memory, T_max)
        reason = ADHESION_LIMIT if self.memory < T_max else DRIVE_LIMIT
        scale = self._rho * inertia * max(abs(omega_motor), 1e-3)  # rho J omega: torque per creepage rate
        driving = torque if slip > 0.0 else -torque
        excess = abs(creepage) + max(driving - T_adh, 0.0) * self.h / scale - gamma_target
        if excess > 0.0:
            cut = scale / (p.response_samples * self.h) * excess
            if slip > 0.0:
                positive = max(positive - cut, 0.0)
            else:
                negative = max(negative - cut, 0.0)
            reason = CREEPAGE_FEEDBACK
        return Limit(positive, negative, gamma_target, T_adh, reason)

    def _remember(self, T_adh: float, saturated: bool, probing: bool, T_max: float) -> None:
        if saturated:
            self.memory = T_adh
        elif probing:
            self.memory *= self.params.probe_growth
        if self.memory >= T_max:
            self.memory = math.inf
