"""The rig as one rigid body at the motor shaft, J d(omega_c)/dt = T_e, with its
inertia and the torque's timing learnt from the measurements (docs/estimator.md).

omega_c is the momentum speed of ``slip_observer``: the creep force is internal to
the rig, so J d(omega_c)/dt = T_e holds whether the wheel adheres or slips. Two
things about it are not known well enough from the model's parameters:

- the inertia J: the model's inertias may be off (10 % is common), and a scale
  error of the torque estimate (a wrong L_m or t_r) looks the same;
- the timing: how the torque of the samples k, k-1, k-2, k-3 reaches the
  mechanics over the interval (t_k-1, t_k]. A host that couples by Jacobi, another
  order of the FMUs, a controller in its own process or a plant stepping at another
  rate delay it or spread it over the interval.

The timing is a delay d [samples] of the torque, linear between samples: the
interval's mean torque is sum_j w_j(d) T_k-j, with (for 0 <= d <= 1, and shifted by
whole samples beyond)

    w(d) = ((1 - d)^2 / 2, 1/2 + d - d^2, d^2 / 2)

and for -1/2 <= d < 0 (a torque that rises faster than linearly, as a current loop
much faster than the sample does) w = (1/2 - d, 1/2 + d, 0). d = 0 is the trapezoid.

Both are learnt from what cannot be a slip:

- J by momentum balance between quiet spells (|T_e| below ``quiet_torque`` for
  ``quiet_samples``, the wheel settled): the speed at the quiet samples next to a
  manoeuvre, the last ``quiet_samples`` before it and the first after it, regressed
  on the torque impulse summed since an origin, has slope 1 / J, whatever slipped in
  between (a creep force moves momentum only inside the rig). Only the samples next
  to the manoeuvre: over a long spell a small bias of the torque estimate (about
  0.1 N.m after a transient) adds up to an impulse that is not there;
- d at manoeuvre onsets, where the torque leaves a quiet spell and reaches
  ``onset_torque``: the speed's first three increments, against what each d on a
  grid predicts with the learnt J; the log-likelihoods add over onsets, d is their
  The first interval of an onset carries most of it, and no wheel has slipped far in
  it yet. A new d takes effect at the next quiet spell: changed in a
  manoeuvre, the weights would count a sample's torque twice or not at all.

The impulse J is regressed on is the plain sum of the sampled torques times the
interval, which over a manoeuvre from quiet to quiet does not depend on the timing;
it misses about 1 % of a fast transient's impulse (the torque between samples). The
intervals' mean torques from the stator's volt-seconds (``flux_observer``) give the
exact impulse when the voltage is the mean over exactly the interval and the speed in
its rotor term is the plant's, which not every host gives (a plant stepping at
another rate; a motor stepped after the rig, which takes the speed at the interval's
end); a manoeuvre's J from them is taken when it is below the samples' J by at most
``voltage_agreement`` (the samples' impulse runs high over a manoeuvre's transients:
measured +1.1 % for a dry step, +0.3 % for a low-adhesion one), else the samples' J.

``gain_variance`` is what the model does not know of an interval's gain: J's
variance, d's (through the gain's slope in d: a torque step of an unknown delay
is an unknown share of the interval's impulse) and the shape error ``model_error``.
Before the first manoeuvre it is large, and a slip observer built on this model is
as lenient as it must be; after a few manoeuvres it is the shape error alone.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .elementary import square
from .parameters import ParameterError

#: the delays d considered [samples]
DELAYS = tuple(k / 8.0 for k in range(-4, 17))  # -0.5 to 2 by 1/8
ONSET_INTERVALS = 3


def timing_weights(d: float) -> tuple[float, float, float, float]:
    """(w_0, w_1, w_2, w_3): the interval's mean torque is sum w_j T_k-j for delay d."""
    if d < 0.0:
        return 0.5 - d, 0.5 + d, 0.0, 0.0
    whole = min(int(d), 2)
    f = d - whole
    w = [square(1.0 - f) / 2.0, 0.5 + f - f * f, f * f / 2.0]
    shifted = [0.0] * whole + w
    return tuple((shifted + [0.0, 0.0, 0.0, 0.0])[:4])


@dataclass(frozen=True)
class RigidBodyTuning:
    """quiet_torque [N.m], quiet_samples: a quiet spell (adhesion certain, the wheel
    settled); inertia_sigma [1]: prior relative standard deviation of J;
    speed_variance [(rad/s)^2]: of one speed measurement; model_error [1]: relative
    standard deviation of a speed increment's prediction (the torque's shape inside a
    sample), added to the noise in the onsets' likelihood, and the relative standard
    deviation of one manoeuvre's J (the impulse summed from samples misses about 1 %
    of a fast torque transient); manoeuvre_speed [rad/s]: the least speed change of a
    manoeuvre that J is learnt from; onset_torque [N.m]: the least torque an onset
    reaches for its timing to count; voltage_agreement [1], voltage_error [1]: a
    manoeuvre's J from the volt-seconds is taken when it is within this share of the
    samples' J, with this relative standard deviation."""

    quiet_torque: float = 10.0
    quiet_samples: int = 20
    inertia_sigma: float = 0.15
    speed_variance: float = 1e-6
    model_error: float = 0.03
    manoeuvre_speed: float = 0.2
    onset_torque: float = 50.0
    voltage_agreement: float = 0.03
    voltage_error: float = 0.002

    def __post_init__(self):
        for name in ("quiet_torque", "inertia_sigma", "speed_variance", "model_error", "manoeuvre_speed",
                     "onset_torque", "voltage_agreement", "voltage_error"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"RigidBodyTuning.{name} must be > 0, got {value!r}")
        if not (isinstance(self.quiet_samples, int) and self.quiet_samples >= 2):
            raise ParameterError(f"RigidBodyTuning.quiet_samples must be an integer >= 2, "
                                 f"got {self.quiet_samples!r}")


class RigidBodyModel:
    """J and d, learnt; ``gain`` is the momentum speed's increment over the last interval."""

    def __init__(self, J_model: float, tuning: RigidBodyTuning = RigidBodyTuning()):
        self.tuning = tuning
        self.J_model = J_model
        self.inverse_J = 1.0 / J_model  # b = 1 / J, learnt
        self.inverse_J_var = square(tuning.inertia_sigma / J_model)
        self.delay = 0.0
        self.delay_var = _uniform_variance(DELAYS)  # before any onset: any delay of the grid
        self._pending_delay = None  # (delay, variance) learnt in a manoeuvre, applied at the next quiet spell
        self._scores = [0.0] * len(DELAYS)  # log-likelihood of each delay, summed over onsets
        self.torques = [0.0] * (4 + ONSET_INTERVALS - 1)  # T_k, T_k-1, ...
        self._weights = timing_weights(0.0)
        self.impulse = 0.0  # sum of the sampled torques times the interval [N.m.s]
        self.impulse_v = 0.0  # sum of the intervals' mean torques (volt-seconds) times the interval
        self._gain, self._dt = 0.0, 0.0  # the last interval's gain and length
        self._quiet_run = 0  # consecutive quiet samples
        self._recent = []  # (impulse, omega) of the last quiet samples, at most quiet_samples
        self._before = None  # the last quiet samples before the last manoeuvre
        self._after = None  # the first quiet samples after it
        self._last_omega = None
        self._onset = None  # the speeds of an onset being collected
        self.onsets = 0
        self.manoeuvres = 0

    @property
    def J(self) -> float:
        return 1.0 / self.inverse_J

    def rescale(self, factor: float) -> None:
        """The torques are from now on ``factor`` times smaller (a new torque scale): J too."""
        if factor != 1.0:
            self.inverse_J *= factor
            self.inverse_J_var *= factor * factor

    def start(self, torque: float) -> None:
        self.torques = [torque] * len(self.torques)

    def gain(self, torque: float, dt: float, interval_torque: float = math.nan) -> float:
        """Shift in the torque of this sample (and the interval's mean torque from the
        volt-seconds, if known); the momentum speed's increment over the interval."""
        self.torques = [torque, *self.torques[:-1]]
        self.impulse += dt * torque
        self.impulse_v += dt * interval_torque
        self._dt = dt
        self._gain = dt * self.inverse_J * _mean(self._weights, self.torques)
        return self._gain

    def gain_variance(self) -> float:
        """The variance of the last interval's gain (J's, d's and the shape's)."""
        T, t, b = self.torques, self.tuning, self.inverse_J
        step = 1.0 / 64.0
        slope = (_mean(timing_weights(self.delay + step), T) - _mean(timing_weights(self.delay - step), T)) / (
            2.0 * step)
        return square(self._gain * math.sqrt(self.inverse_J_var) / b) + self.delay_var * square(self._dt * b * slope) \
            + square(t.model_error * self._gain)

    def observe(self, omega: float, settled: bool, dt: float) -> None:
        """The measured speed at the sample ``gain`` was last called for; ``settled``: the
        slip estimate says the wheel does not slip."""
        if self._onset is not None:
            self._onset.append(omega)
            if len(self._onset) == ONSET_INTERVALS + 1:
                self._score_onset([b - a for a, b in zip(self._onset, self._onset[1:])], dt)
                self._onset = None
        if abs(self.torques[0]) < self.tuning.quiet_torque and settled:
            self._quiet_run += 1
            if self._pending_delay is not None and self._quiet_run >= ONSET_INTERVALS:
                (self.delay, self.delay_var), self._pending_delay = self._pending_delay, None
                self._weights = timing_weights(self.delay)
            self._recent.append((self.impulse, self.impulse_v, omega))
            if len(self._recent) > self.tuning.quiet_samples:
                del self._recent[0]
            if self._quiet_run == self.tuning.quiet_samples:  # the first samples after a manoeuvre
                self._after = _Spell.of(self._recent)
        else:
            if self._quiet_run >= self.tuning.quiet_samples:  # a quiet spell just ended: an onset
                self._close_manoeuvre(_Spell.of(self._recent))
                if self._last_omega is not None:
                    self._onset = [self._last_omega, omega]
            self._quiet_run = 0
            self._recent = []
        self._last_omega = omega

    # ---- the inertia: momentum balance between quiet spells -------------------------
    def _close_manoeuvre(self, last: "_Spell") -> None:
        """A quiet spell has ended (``last``: its last samples): the manoeuvre before it, between
        the quiet samples next to it, fixes 1/J (the slope of speed on impulse)."""
        before, after = self._before, self._after
        self._before, self._after = last, None
        if before is None or after is None:
            return
        t = self.tuning
        both = before.merged(after)
        change = abs(after.mean_impulse - before.mean_impulse) * self.inverse_J
        if change < max(t.manoeuvre_speed, 20.0 * math.sqrt(t.speed_variance)) or both.c_ii <= 0.0:
            return  # too small a manoeuvre to tell J
        slope = both.c_iw / both.c_ii
        if not 0.5 < slope * self.J_model < 2.0:
            return  # not the rigid body: a spell was not settled
        relative_error = t.model_error
        if both.c_vv > 0.0 and math.isfinite(both.c_vv):
            slope_v = both.c_vw / both.c_vv
            if 0.0 <= slope_v / slope - 1.0 < t.voltage_agreement:
                slope, relative_error = slope_v, t.voltage_error
        variance = t.speed_variance / both.c_ii + square(relative_error * slope)
        information = 1.0 / self.inverse_J_var + 1.0 / variance
        self.inverse_J = (self.inverse_J / self.inverse_J_var + slope / variance) / information
        self.inverse_J_var = 1.0 / information
        self.manoeuvres += 1

    # ---- the timing: manoeuvre onsets -------------------------------------------------
    def _score_onset(self, increments: list[float], dt: float) -> None:
        """Add each delay's log-likelihood of the onset's speed increments; take the best.
        Interval j of the onset ended ONSET_INTERVALS - 1 - j samples ago."""
        t, T = self.tuning, self.torques
        if max(abs(x) for x in T[:ONSET_INTERVALS]) < t.onset_torque:
            return  # the torque only strayed from quiet: not a manoeuvre, nothing to tell the timing
        for i, d in enumerate(DELAYS):
            w = timing_weights(d)
            score = 0.0
            for j, observed in enumerate(increments):
                lag = ONSET_INTERVALS - 1 - j
                predicted = dt * self.inverse_J * (w[0] * T[lag] + w[1] * T[lag + 1] + w[2] * T[lag + 2]
                                                   + w[3] * T[lag + 3])
                variance = 2.0 * t.speed_variance + square(t.model_error * predicted)
                score -= 0.5 * square(observed - predicted) / variance
            self._scores[i] += score
        self._pending_delay = _peak(DELAYS, self._scores)  # (delay, variance), applied when quiet
        self.onsets += 1

    # ---- state ------------------------------------------------------------------------
    def extras(self) -> dict:
        """The rest of the state, JSON-able: the quiet spells and the onset in progress."""
        return {"quiet_run": self._quiet_run, "recent": [list(r) for r in self._recent],
                "before": _Spell.to_list(self._before), "after": _Spell.to_list(self._after),
                "last_omega": self._last_omega, "onset": self._onset,
                "pending": list(self._pending_delay) if self._pending_delay else None,
                "gain": [self._gain, self._dt]}

    def restore_extras(self, extras: dict) -> None:
        self._quiet_run = extras["quiet_run"]
        self._recent = [tuple(r) for r in extras["recent"]]
        self._before, self._after = _Spell.from_list(extras["before"]), _Spell.from_list(extras["after"])
        self._last_omega, self._onset = extras["last_omega"], extras["onset"]
        self._pending_delay = tuple(extras["pending"]) if extras["pending"] else None
        self._gain, self._dt = extras["gain"]

    STATE_SIZE = 8 + len(DELAYS) + 4 + ONSET_INTERVALS - 1

    def get_state(self) -> list[float]:
        return [self.inverse_J, self.inverse_J_var, self.delay, self.delay_var, self.impulse,
                float(self.onsets), float(self.manoeuvres), *self._scores, *self.torques, self.impulse_v]

    def set_state(self, values) -> None:
        """Restore what ``get_state`` gave; a quiet spell or onset in progress starts afresh."""
        self.inverse_J, self.inverse_J_var, self.delay, self.delay_var, self.impulse = values[0:5]
        self.onsets, self.manoeuvres = int(values[5]), int(values[6])
        n = len(DELAYS)
        self._scores = list(values[7:7 + n])
        self.torques = list(values[7 + n:-1])
        self.impulse_v = values[-1]
        self._weights = timing_weights(self.delay)
        self._pending_delay = None
        self._quiet_run, self._recent, self._before, self._after, self._onset = 0, [], None, None, None
        self._last_omega = None


def _mean(weights, torques) -> float:
    """The interval's mean torque: sum w_j T_k-j."""
    return weights[0] * torques[0] + weights[1] * torques[1] + weights[2] * torques[2] + weights[3] * torques[3]


def _uniform_variance(grid) -> float:
    """Variance of a uniform distribution over the grid's range."""
    return square(grid[-1] - grid[0]) / 12.0


def _peak(grid, scores) -> tuple[float, float]:
    """(maximum, variance) of a log-likelihood sampled on an even grid: the parabola through
    the best point and its neighbours (at an end of the grid, the end and a grid step's
    variance)."""
    best = max(range(len(grid)), key=scores.__getitem__)
    step = grid[1] - grid[0]
    if best in (0, len(grid) - 1):
        return grid[best], step * step
    left, mid, right = scores[best - 1], scores[best], scores[best + 1]
    curvature = (left - 2.0 * mid + right) / (step * step)
    if curvature >= 0.0:
        return grid[best], step * step
    offset = -0.5 * (right - left) / step / curvature
    return grid[best] + max(-step, min(step, offset)), -1.0 / curvature


class _Spell:
    """Means and co-moments of the two impulses and the speed over a quiet spell (Welford:
    stable however large the impulse has grown). The volt-second impulse may be nan (no
    voltage known): its co-moments are then nan too."""

    def __init__(self):
        self.n = 0
        self.mean_impulse = self.mean_v = self.mean_omega = 0.0
        self.c_ii = self.c_iw = self.c_vv = self.c_vw = 0.0

    @classmethod
    def of(cls, samples) -> "_Spell":
        spell = cls()
        for impulse, impulse_v, omega in samples:
            spell.add(impulse, impulse_v, omega)
        return spell

    def add(self, impulse: float, impulse_v: float, omega: float) -> None:
        self.n += 1
        di, dv = impulse - self.mean_impulse, impulse_v - self.mean_v
        self.mean_impulse += di / self.n
        self.mean_v += dv / self.n
        self.mean_omega += (omega - self.mean_omega) / self.n
        dw = omega - self.mean_omega
        self.c_ii += di * (impulse - self.mean_impulse)
        self.c_iw += di * dw
        self.c_vv += dv * (impulse_v - self.mean_v)
        self.c_vw += dv * dw

    FIELDS = ("n", "mean_impulse", "mean_v", "mean_omega", "c_ii", "c_iw", "c_vv", "c_vw")

    @classmethod
    def to_list(cls, spell: "_Spell | None"):
        return None if spell is None else [getattr(spell, f) for f in cls.FIELDS]

    @classmethod
    def from_list(cls, values):
        if values is None:
            return None
        spell = cls()
        for name, value in zip(cls.FIELDS, values):
            setattr(spell, name, value)
        return spell

    def merged(self, other: "_Spell") -> "_Spell":
        m = _Spell()
        m.n = self.n + other.n
        di, dv = other.mean_impulse - self.mean_impulse, other.mean_v - self.mean_v
        dw = other.mean_omega - self.mean_omega
        share = self.n * other.n / m.n
        m.mean_impulse = self.mean_impulse + di * other.n / m.n
        m.mean_v = self.mean_v + dv * other.n / m.n
        m.mean_omega = self.mean_omega + dw * other.n / m.n
        m.c_ii = self.c_ii + other.c_ii + di * di * share
        m.c_iw = self.c_iw + other.c_iw + di * dw * share
        m.c_vv = self.c_vv + other.c_vv + dv * dv * share
        m.c_vw = self.c_vw + other.c_vw + dv * dw * share
        return m
