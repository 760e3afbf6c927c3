"""The oracle: a reference controller that sees the rig's true contact, a loop delay late
(docs/robustness.md, "The oracle").

No controller measures the creepage or the friction; the oracle is given both, so its peak
creepage after an unannounced drop of friction is the lowest any controller with the same
loop delay can reach: the physical bound a controller under test is judged against. It
sees the rig's true creepage gamma and traction coefficient mu (eq. 2-10, 2-12) ``lag``
samples after they happen, and

1. commands what the speed loop asks until the contact it sees is **saturated** (Polach's
   epsilon of eq. 2-9 at least ``saturation_epsilon``: 3, 75 % of mu F_N, where the
   friction shows in the motor's behaviour) under a command beyond the creep curve's peak,
   which makes the wheel run away at any creepage;
2. then **cuts** the command to 0 N.m until the wheel it sees re-adheres: its creepage
   falling and back at the creepage the rail carries its load at;
3. then **holds what the rail carries**: the torque of eq. 4-1 for the creep force of
   eq. 4-2 at the creepage where the true creep curve reaches ``force_share`` of its peak,
   at most ``creepage_cap`` (the robust limiter's gamma*, docs/estimator.md, at the true
   friction). The rail shows its friction only while the contact is saturated, so that is
   when the oracle learns it; it remembers it after the wheel re-adheres (rail conditions
   persist, and the next manoeuvre meets the limit the rail has shown), and a drop of
   friction it has not seen saturate is met by the remembered limit.

The creep curve is read at the traction coefficient mu seen (eq. 2-8 with mu held): at the
rig's speeds mu hardly falls over the creepage the rail carries its load at (0.2 % at
0.2 m/s and 3 % creepage, B = 0.2 s/m).

With ``lag`` 1 the oracle cuts one sample after the slip shows, which a controller that
sees the slip in the motor's speed can reach; with 0, in the very sample (the stretch).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .elementary import atan, exp, log
from .parameters import ContactParams, ParameterError, RigParams, param

#: why the command is limited (the controller FMU's ``limit_reason``)
NO_LIMIT, CUT, RAIL_LIMIT = 0, 2, 3
#: the friction the oracle reports before the rail has shown its own: a dry rail (the robust
#: controller's prior, slip_observer.SlipObserverTuning.mu0_start)
DRY_RAIL = 0.55


@dataclass(frozen=True)
class OracleParams:
    """lag [samples]: how late the oracle sees the contact; saturation_epsilon [1]: Polach's
    epsilon from which the contact counts as saturated; force_share, creepage_cap [1]: the
    rail carries its load at the creepage where the creep curve reaches force_share of its
    peak, at most creepage_cap; k_A, k_S [1]: Polach's reduction factors of the contact."""

    lag: int = param(1, unit="1", description="Samples between the contact the oracle sees and its command "
                     "(0: the very sample)")
    saturation_epsilon: float = param(3.0, unit="1", description="Polach's epsilon (eq. 2-9) from which the "
                                      "contact counts as saturated (3: 75 % of mu F_N)")
    force_share: float = param(0.97, unit="1", description="The rail carries its load where the creep force "
                               "reaches this share of its peak")
    creepage_cap: float = param(0.03, unit="1", description="Largest creepage the rail carries its load at")
    k_A: float = param(1.0, unit="1", description="Polach reduction factor in the adhesion area of the rig's "
                       "contact (eq. 2-8)")
    k_S: float = param(0.4, unit="1", description="Polach reduction factor in the slip area of the rig's "
                       "contact (eq. 2-8)")

    def __post_init__(self):
        if isinstance(self.lag, bool) or not isinstance(self.lag, int) or not 0 <= self.lag <= MAX_LAG:
            raise ParameterError(f"OracleParams.lag must be an integer from 0 to {MAX_LAG} samples, "
                                 f"got {self.lag!r}")
        for name, ok, expected in (
                ("saturation_epsilon", self.saturation_epsilon > 0, "> 0"),
                ("force_share", 0 < self.force_share < 1, "in (0, 1)"),
                ("creepage_cap", 0 < self.creepage_cap <= 1, "in (0, 1]"),
                ("k_A", self.k_A > 0, "> 0"), ("k_S", self.k_S > 0, "> 0")):
            value = getattr(self, name)
            if not (math.isfinite(value) and ok):
                raise ParameterError(f"OracleParams.{name} must be {expected}, got {value!r}")


#: the longest delay the oracle keeps samples for, and the samples it keeps (one more: is the
#: creepage it sees falling?)
MAX_LAG = 8
HISTORY = MAX_LAG + 2


def creep_shape(k_A: float, k_S: float, eps: float) -> float:
    """The bracket of eq. 2-8: k_A eps / (1 + (k_A eps)^2) + arctan(k_S eps)."""
    ka_eps = k_A * eps
    return ka_eps / (1.0 + ka_eps * ka_eps) + atan(k_S * eps)


def carried_epsilon(k_A: float, k_S: float, force_share: float) -> tuple[float, float]:
    """(the smallest epsilon at which the bracket of eq. 2-8 reaches ``force_share`` of its
    peak, the peak's value) over epsilon in (1e-3, 1e6]: golden section for the peak in log
    epsilon (the bracket rises to it and falls after), then bisection on the rising side."""
    lo, hi = log(1e-3), log(1e6)
    a, b = lo, hi
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    for _ in range(60):
        m1, m2 = b - golden * (b - a), a + golden * (b - a)
        if creep_shape(k_A, k_S, exp(m1)) < creep_shape(k_A, k_S, exp(m2)):
            a = m1
        else:
            b = m2
    peak_at = 0.5 * (a + b)
    peak = creep_shape(k_A, k_S, exp(peak_at))
    a, b = lo, peak_at
    for _ in range(60):
        m = 0.5 * (a + b)
        a, b = (m, b) if creep_shape(k_A, k_S, exp(m)) < force_share * peak else (a, m)
    return exp(b), peak


class RailCapacity:
    """What the rig's true contact carries: the creepage it carries its load at and the
    torque of eq. 4-1 for the creep force there (eq. 4-2), both contacts, the roller
    following (T = k F / (1 - rho), k = 2 R_wheel / i, rho = J_eqv / J; docs/estimator.md);
    and the torque of the creep curve's peak, beyond which the wheel runs away at any
    creepage."""

    def __init__(self, rig: RigParams, contact: ContactParams, params: OracleParams):
        self.params = params
        self._eps_per_creepage_mu = contact.stiffness / rig.F_N  # eq. 2-9: eps = (k_c / F_N) gamma / mu
        self._eps_carried, self._peak_shape = carried_epsilon(params.k_A, params.k_S, params.force_share)
        rho = rig.J_eqv / rig.J_total
        self._torque_per_force = 2.0 * rig.R_wheel / rig.gear_ratio / (1.0 - rho)  # eq. 4-1
        self._force_per_mu = 2.0 * rig.F_N / math.pi  # eq. 2-8

    def epsilon(self, creepage: float, mu: float) -> float:
        """Polach's epsilon of eq. 2-9 at |creepage| and the traction coefficient mu."""
        return self._eps_per_creepage_mu * abs(creepage) / mu

    def saturated(self, creepage: float, mu: float) -> bool:
        return self.epsilon(creepage, mu) >= self.params.saturation_epsilon

    def creepage(self, mu: float) -> float:
        """The creepage the rail carries its load at, for the traction coefficient mu."""
        return min(self._eps_carried * mu / self._eps_per_creepage_mu, self.params.creepage_cap)

    def torque(self, mu: float) -> float:
        """The motor torque the rail carries at that creepage [N.m] (eq. 4-1, 4-2)."""
        eps = self.epsilon(self.creepage(mu), mu)
        force = self._force_per_mu * mu * creep_shape(self.params.k_A, self.params.k_S, eps)  # eq. 2-8
        return self._torque_per_force * force

    def peak_torque(self, mu: float) -> float:
        """The motor torque of the creep curve's peak for mu [N.m] (eq. 4-1, 2-8)."""
        return self._torque_per_force * self._force_per_mu * mu * self._peak_shape


@dataclass(frozen=True)
class OracleLimit:
    """One sample's limit on the command's magnitude and why."""

    torque: float  # [N.m]; inf: none
    reason: int  # NO_LIMIT, CUT or RAIL_LIMIT
    creepage_seen: float  # the true creepage the oracle acts on [1]


class Oracle:
    """The oracle's limit, one sample at a time: it sees the contact ``lag`` samples late."""

    STATE_SIZE = 4 + 2 * HISTORY

    def __init__(self, rig: RigParams, contact: ContactParams, params: OracleParams):
        self.capacity = RailCapacity(rig, contact, params)
        self.lag = params.lag
        self.memory = math.inf  # the torque the rail has shown it carries [N.m]; inf: not seen yet
        self.friction = DRY_RAIL  # the traction coefficient the rail last showed (saturated)
        self.cutting = False
        self.count = 0  # samples in the history
        self._history = [(0.0, 1.0)] * HISTORY  # (creepage, mu) of the last samples, newest first

    def sample(self, creepage: float, mu: float, command: float) -> OracleLimit:
        """The limit for this sample's command, from the true ``creepage`` and traction
        coefficient ``mu`` of this sample; ``command``: the oracle's command of the last sample."""
        self._history = [(creepage, mu), *self._history[:HISTORY - 1]]
        self.count = min(self.count + 1, HISTORY)
        k = min(self.lag, self.count - 1)  # lag samples ago (at the start, the oldest there is)
        gamma, mu_seen = self._history[k]
        before = self._history[k + 1][0] if k + 1 < self.count else gamma  # the sample before it
        capacity = self.capacity
        if capacity.saturated(gamma, mu_seen):  # the rail shows its friction: learn what it carries
            # a command beyond the curve's peak makes the wheel run away at any creepage: cut it
            self.cutting = self.cutting or abs(command) > capacity.peak_torque(mu_seen)
            self.memory = capacity.torque(mu_seen)
            self.friction = mu_seen
        if self.cutting and abs(gamma) < abs(before) and abs(gamma) <= capacity.creepage(mu_seen):
            self.cutting = False  # re-adhering, back at the creepage the rail carries its load at
        if self.cutting:
            return OracleLimit(0.0, CUT, gamma)
        return OracleLimit(self.memory, RAIL_LIMIT if math.isfinite(self.memory) else NO_LIMIT, gamma)

    # ---- FMU state: every value as a float -------------------------------------------
    def get_state(self) -> list[float]:
        """The memory (-1: none yet), the friction, cutting, the samples in the history, then the history."""
        flat = [value for pair in self._history for value in pair]
        return [self.memory if math.isfinite(self.memory) else -1.0, self.friction, float(self.cutting),
                float(self.count), *flat]

    def set_state(self, values) -> None:
        self.memory = values[0] if values[0] >= 0.0 else math.inf
        self.friction, self.cutting, self.count = values[1], bool(values[2]), int(values[3])
        flat = list(values[4:])
        self._history = [(flat[2 * k], flat[2 * k + 1]) for k in range(HISTORY)]
