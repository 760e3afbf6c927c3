"""Extended Kalman filter of the wheelset's slip, in momentum coordinates (the robust
estimator; the paper's EKF of section 3.1 is ``estimator``).

Eq. 2-1 and 2-3 (with the consistent torque balance, docs/physics.md) say, with the
roller referred to the motor shaft (omega_R = omega_roller i R_roller / R_wheel,
J_R = J_roller (R_wheel / (i R_roller))^2, J = J_eqv + J_R, rho = J_eqv / J):

    J_eqv d(omega_motor)/dt = T_e - k F,   J_R d(omega_R)/dt = k F,   k = 2 R_wheel / i

Two combinations of the speeds separate what the filter knows from what it must learn:

- the momentum speed omega_c = rho omega_motor + (1 - rho) omega_R obeys
  J d(omega_c)/dt = T_e: the creep force, an internal force of the rig, drops out.
  It is friction-free: a rigid body driven by the torque, whatever the rail does;
- the slip velocity s = omega_motor - omega_R (eq. 2-12: gamma = -s R_wheel / (i V))
  obeys ds/dt = T_e / (rho J) - k F(s, mu0) / (rho (1 - rho) J), with F the Polach
  force of eq. 2-8 to 2-11.

The motor speed, the one speed measured, is omega_motor = omega_c + (1 - rho) s.

State x = [omega_c, s, mu0]. The torque enters through the momentum speed's gain
over the interval, a = the interval's torque impulse / J, from ``rigid_body``, which
learns the inertia J and the torque's timing from what cannot be a slip. The slip
equation takes that J, and rho, k from the model.

Prediction (eq. 3-5, 3-6): omega_c += a; s by backward Euler of its equation (the
creep force is stiff at small creepage, docs/numerics.md: L-stable for any step);
mu0 a random walk that relaxes toward its prior, mean and variance, while the
contact is not saturated (friction is unobservable then, and a rail that has dried
must not stay "wet" in the estimate). Correction (eq. 3-7 to 3-9): the measured
motor speed, z = omega_c + (1 - rho) s.

Innovations that the model cannot explain, one sample beyond ``innovation_gate``
standard deviations or a few samples whose sum is, starting where the contact
adhered, mean that the friction changed unannounced. The friction that explains
them is then found directly (``_refit_window``: least squares over the window, the
slip propagated from the window's first posterior, then the filter run again over
the window from that friction). An EKF linearised at the old friction would need
several samples to get there, and a wheel gains several percent of creepage a
sample. What the model still misses raises the slip's variance.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .elementary import exp, log, square
from . import plain_products as plain
from .parameters import ContactParams, ParameterError, PolachCondition, RigParams
from .polach import TABLE1, CreepLaw, FrictionInterpolation
from .slip_observer_data import SlipEstimates, SlipObserverTuning

STATE = ("omega_c", "slip", "mu0")
N = len(STATE)
C, S, MU0 = 0, 1, 2
NEWTON_ITERATIONS = 30
WINDOW = 3  # samples of the onset test (``update``)


@dataclass(frozen=True)
class _Record:
    """One prediction's inputs and the posterior it started from (for a replay)."""

    start: list
    P: np.ndarray
    gain: float
    dt: float
    gain_variance: float
    torque: float


@dataclass
class SlipObserver:
    """x, P: the prior after ``predict``, the posterior after ``update``. ``J``: the rig's
    inertia at the motor the slip equation uses (the rigid-body model's, learnt)."""

    rig: RigParams
    contact: ContactParams
    h: float
    tuning: SlipObserverTuning = field(default_factory=SlipObserverTuning)
    friction_table: dict = field(default_factory=lambda: TABLE1)

    def __post_init__(self):
        r = self.rig
        if not (math.isfinite(self.h) and self.h > 0):
            raise ParameterError(f"SlipObserver.h must be > 0 s, got {self.h!r}")
        self.J = r.J_total
        self._rho = r.J_eqv / r.J_total
        self._k = 2.0 * r.R_wheel / r.gear_ratio  # torque at the motor per creep force, both wheels
        self._surface = r.R_wheel / r.gear_ratio  # wheel surface speed per motor speed [m]
        self._roller_per_R = r.R_wheel / (r.gear_ratio * r.R_roller)  # omega_roller per omega_R
        self._law = CreepLaw(self.contact, r.F_N)
        self._friction = FrictionInterpolation(self.friction_table)
        self._eps_scale = self.contact.stiffness / r.F_N
        self._speed_floor = self.contact.creep_speed_floor
        self._H = np.array([1.0, 1.0 - self._rho, 0.0])
        self._H_reference = np.array([1.0, -self._rho, 0.0])  # a measured roller speed, omega_R
        self.x = np.zeros(N)
        self.P = np.zeros((N, N))
        self.reset(0.0)

    # ---- set-up ---------------------------------------------------------------------
    def reset(self, omega_motor: float) -> None:
        """No slip, the friction prior; the speed as measured."""
        t = self.tuning
        self.x[:] = (omega_motor, 0.0, t.mu0_start)
        self.P[...] = np.diag((t.r_speed, t.q_slip, square(t.mu0_std)))
        self._gain, self._dt = 0.0, self.h
        self._record = None
        self._history = []  # (record, measured speed, normalised innovation) of the last samples
        self._replaying = False
        self.innovation = 0.0
        self.innovation_std = math.sqrt(t.r_speed)
        self.refitted = False  # the last update found the friction afresh
        self.driven = False  # the wheel is driven hard enough to saturate the contact
        self.unobserved = math.inf  # time the friction has been unobservable [s]

    def condition(self, mu0: float) -> PolachCondition:
        return self._friction(mu0)

    # ---- geometry of the slip --------------------------------------------------------
    def _speeds(self, omega_c: float, s: float) -> tuple[float, float, float]:
        """(dv = v_roller - v_wheel, V of eq. 2-11, dV/ds) for the state [m/s, m/s, m]."""
        rho, surface = self._rho, self._surface
        return -surface * s, surface * (omega_c + (0.5 - rho) * s), surface * (0.5 - rho)

    def force(self, omega_c: float, s: float, mu0: float):
        """Creep force on the roller (eq. 2-8 to 2-11) and its partials in (omega_c, s, mu0)."""
        dv, V, dV_ds = self._speeds(omega_c, s)
        F, F_dv, F_V, F_mu0 = self._law.partials(self.condition(mu0), dv, V)
        surface = self._surface
        return F, F_V * surface, -surface * F_dv + F_V * dV_ds, F_mu0

    def epsilon(self, omega_c: float, s: float, mu0: float) -> float:
        """Polach's epsilon (eq. 2-9) at the state, at the traction coefficient mu0 (its upper bound)."""
        dv, V, _ = self._speeds(omega_c, s)
        return self._eps_scale * abs(dv) / max(abs(V), self._speed_floor) / mu0

    # ---- prediction, eq. 3-5 and 3-6 ------------------------------------------------
    def predict(self, gain: float, dt: float | None = None, gain_variance: float = 0.0,
                torque: float = math.inf) -> None:
        """Advance over one interval (``dt``, default h: the time since the last fresh
        measurement) in which the momentum speed gains ``gain`` (rigid_body), known to
        ``gain_variance`` (plus the relative ``momentum_error``); ``torque``: the motor's
        torque at the interval's end (below idle_torque the friction relaxes)."""
        self._gain, self._dt = gain, (self.h if dt is None else dt)
        x = self.x.tolist()
        # what the onset test may replay (``_refit_window``): the posterior this prediction starts from
        self._record = _Record(x, self.P.copy(), gain, self._dt, gain_variance, torque)
        t, rho = self.tuning, self._rho
        mu0 = min(max(x[MU0], t.mu0_range[0]), t.mu0_range[1])
        omega_c, s1, c = self._propagate(x, mu0)
        _, F_c, F_s, F_mu0 = self.force(omega_c, s1, mu0)
        D = 1.0 / (1.0 + c * F_s)
        self.driven = abs(torque) >= t.idle_torque and \
            (1.0 - rho) * abs(torque) / self._k >= t.driven_share * mu0 * self.rig.F_N
        relax = self._relaxation(omega_c, s1, mu0, not self.driven)
        self.x[:] = (omega_c, s1, mu0 + relax * (t.mu0_start - mu0))
        Fm = np.array(((1.0, 0.0, 0.0),  # the Jacobian of the prediction
                       (-c * F_c * D, D, -c * F_mu0 * D),
                       (0.0, 0.0, 1.0 - relax)))
        P = np.array(plain.sandwich(Fm.tolist(), self.P.tolist()))  # eq. 3-6 (plain_products: in C's order)
        # an error of the gain moves omega_c by itself and s by it / rho (through the slip
        # equation's relaxation D): one noise, correlated
        g_var = gain_variance + square(t.momentum_error * gain)
        P[C, C] += t.q_momentum + g_var
        P[C, S] += g_var * D / rho
        P[S, C] += g_var * D / rho
        P[S, S] += t.q_slip + g_var * square(D / rho)
        # mu0: a random walk, and while it relaxes an Ornstein-Uhlenbeck process whose
        # stationary variance is the prior's (friction unobservable: back to the prior)
        P[MU0, MU0] += t.q_mu0 + relax * (2.0 - relax) * square(t.mu0_std)
        self.P[...] = P

    def _propagate(self, x, mu0: float, gain: float | None = None,
                   dt: float | None = None) -> tuple[float, float, float]:
        """(omega_c, s) after the interval from state ``x`` with friction ``mu0`` (eq. 3-5), and
        the stiffness c of the slip equation: omega_c gains a; backward Euler of
        ds/dt = T/(rho J) - k F/(rho (1 - rho) J): s1 + c F(s1) = s0 + a / rho. The gain
        and interval are the last prediction's unless given."""
        rho = self._rho
        a = self._gain if gain is None else gain
        c = (self._dt if dt is None else dt) * self._k / (rho * (1.0 - rho) * self.J)
        omega_c = x[C] + a
        return omega_c, self._slip_root(omega_c, x[S], x[S] + a / rho, mu0, c), c

    def _slip_root(self, omega_c: float, s0: float, target: float, mu0: float, c: float) -> float:
        """The root of g(s) = s + c F(s) - target, Newton from the slip at the sample's start,
        kept inside the bracket of the root (g is increasing: F rises with s wherever
        c |dF/ds| < 1, which holds on every creep curve at these steps)."""
        lo, hi = -math.inf, math.inf
        s = s0
        for _ in range(NEWTON_ITERATIONS):
            F, _, F_s, _ = self.force(omega_c, s, mu0)
            g = s + c * F - target
            if g > 0.0:
                hi = s
            else:
                lo = s
            step = g / (1.0 + c * F_s)
            s_new = s - step
            if not lo < s_new < hi:  # Newton left the bracket: bisect it (or widen it)
                s_new = s - 2.0 * step if math.isinf(lo) or math.isinf(hi) else 0.5 * (lo + hi)
            if abs(s_new - s) <= 1e-12 * (1.0 + abs(s)):
                return s_new
            s = s_new
        return s

    def _relaxation(self, omega_c: float, s: float, mu0: float, idle: bool) -> float:
        """The share of the way back to the friction prior this interval: 1 - e^{-dt/tau}
        once the friction has been unobservable (eps below saturation_eps, or ``idle``:
        not driven to saturation) for mu0_hold, else 0."""
        if not idle and self.epsilon(omega_c, s, mu0) >= self.tuning.saturation_eps:
            self.unobserved = 0.0
            return 0.0
        self.unobserved += self._dt
        if self.unobserved < self.tuning.mu0_hold:
            return 0.0
        return 1.0 - exp(-self._dt / self.tuning.mu0_relax_time)

    # ---- correction, eq. 3-7 to 3-9 -------------------------------------------------
    def update(self, omega_motor: float) -> None:
        """The measured motor speed, z = omega_c + (1 - rho) s (eq. 3-7 to 3-9), after the
        onset test: the last samples' normalised innovations, summed over windows of 1 to
        WINDOW samples, beyond sqrt(innovation_gate) in any window that started in adhesion
        say the friction changed unannounced; it is then refitted to the window."""
        residual, S_var = self._innovation(omega_motor)
        self._history.append((self._record, omega_motor, residual / math.sqrt(S_var)))
        del self._history[:-WINDOW]
        self.refitted = False
        if not self._replaying:
            window = self._suspicious_window()
            if window and self._refit_window(window):
                self.refitted = True
                return
        self._correct(omega_motor)

    def update_reference(self, omega_roller: float, r_roller: float) -> None:
        """A measured roller (vehicle) speed [rad/s] of variance ``r_roller``, after ``update``:
        a second correction, z = omega_R = omega_c - rho s (omega_R = omega_roller i R_roller /
        R_wheel). With it the slip is measured, not only inferred from the torque through the
        inertia: an inertia or torque-scale error of the model no longer reads as a slip
        (docs/line-speed.md)."""
        R = r_roller / (self._roller_per_R * self._roller_per_R)  # in motor-shaft units
        self._correct(omega_roller / self._roller_per_R, self._H_reference, R)

    def _correct(self, z: float, H=None, R: float | None = None) -> None:
        """The EKF correction proper (eq. 3-7 to 3-9) of the measurement z = H x (default: the
        motor speed) of variance R."""
        H = self._H if H is None else H
        R = self.tuning.r_speed if R is None else R
        P, x, t = self.P, self.x, self.tuning
        residual, S_var = self._innovation(z, H, R)
        if residual * residual > t.innovation_gate * S_var:
            # the model missed this sample: raise a variance just enough to explain it. Driven,
            # the slip's (the friction moved); idle, the momentum's: a wheel without torque
            # re-adheres within samples (the creep force), so a lasting miss is the torque
            # integral's error (a transient the torque model got wrong), not a slip
            excess = residual * residual / t.innovation_gate - S_var
            if abs(self._record.torque) < t.idle_torque:
                P[C, C] += excess
            else:
                P[S, S] += excess / square(float(H[S]))
            residual, S_var = self._innovation(z, H, R)
        PHt = np.array(plain.matvec(P.tolist(), H.tolist()))
        K = PHt / S_var  # eq. 3-7
        if self.driven or self._replaying:
            P -= np.outer(K, PHt)  # eq. 3-9
        else:  # mu0 a consider state: not corrected; P by the Joseph form for the gain used
            K[MU0] = 0.0
            A = np.eye(N) - np.outer(K, H)
            P[...] = np.array(plain.sandwich(A.tolist(), P.tolist())) + R * np.outer(K, K)
        x += K * residual  # eq. 3-8
        P += P.T
        P *= 0.5
        lo, hi = t.mu0_range
        x[MU0] = min(max(x[MU0], lo), hi)
        self.innovation = residual
        self.innovation_std = math.sqrt(S_var)

    def _innovation(self, z: float, H=None, R: float | None = None) -> tuple[float, float]:
        """(z - H x, H P H^T + R), by default of the motor speed."""
        h = (self._H if H is None else H).tolist()
        R = self.tuning.r_speed if R is None else R
        return z - plain.dot(h, self.x.tolist()), plain.quadratic(h, self.P.tolist()) + R

    def _suspicious_window(self) -> int:
        """The longest window of the last samples whose normalised innovations sum beyond
        sqrt(innovation_gate) sqrt(its length), and that started in adhesion; 0 if none."""
        limit = math.sqrt(self.tuning.innovation_gate)
        total, found = 0.0, 0
        for j, (record, _, normalised) in enumerate(reversed(self._history), start=1):
            total += normalised
            if abs(total) > limit * math.sqrt(j) and \
                    self.epsilon(*record.start) < self.tuning.saturation_eps:
                found = j
        return found

    def _refit_window(self, j: int) -> bool:
        """The friction that best explains the window's speeds, the slip and momentum speed
        propagated from the window's first posterior (least squares, golden section in
        log mu0); if it explains them significantly better (by more than innovation_gate
        in squared normalised residuals) than the friction the filter had, the filter is
        run again over the window from that friction, its variance the fit's. True if so."""
        window = self._history[-j:]
        start = window[0][0].start
        lo, hi = self.tuning.mu0_range

        def cost(mu0: float) -> float:
            x, total = start, 0.0
            for record, z, _ in window:
                omega_c, s1, _c = self._propagate(x, mu0, record.gain, record.dt)
                x = (omega_c, s1, mu0)
                variance = self.tuning.r_speed + record.gain_variance
                total += square(z - omega_c - (1.0 - self._rho) * s1) / variance
            return total

        a, b = log(lo), log(hi)
        golden = (math.sqrt(5.0) - 1.0) / 2.0
        for _ in range(30):
            m1, m2 = b - golden * (b - a), a + golden * (b - a)
            if cost(exp(m1)) < cost(exp(m2)):
                b = m2
            else:
                a = m1
        mu0 = exp(0.5 * (a + b))
        best, before = cost(mu0), cost(min(max(start[MU0], lo), hi))
        if before - best < self.tuning.innovation_gate:
            return False
        step = 0.01 * mu0
        curvature = (cost(mu0 + step) - 2.0 * best + cost(max(mu0 - step, 0.5 * lo))) / (step * step)
        variance = 2.0 / curvature if curvature > 0 else square(self.tuning.mu0_std)
        # a fit of a few samples knows its friction no better than its own scatter says
        # (the residual's reduced chi-square) nor than refit_std of its value: the
        # samples after it, which the friction must also explain, correct it then
        variance = max(variance * max(1.0, best / j), square(self.tuning.refit_std * mu0))
        self._replay(window, mu0, min(variance, square(self.tuning.mu0_std)))
        return True

    def _replay(self, window, mu0: float, variance: float) -> None:
        """Run the filter again over the window from its first posterior, with friction mu0."""
        first = window[0][0]
        self.x[:] = (first.start[C], first.start[S], mu0)
        self.P[...] = first.P
        self.P[MU0, :] = 0.0
        self.P[:, MU0] = 0.0
        self.P[MU0, MU0] = variance
        self._history = []
        self._replaying = True
        try:
            for record, z, _ in window:
                self.predict(record.gain, record.dt, record.gain_variance, record.torque)
                self.update(z)
        finally:
            self._replaying = False

    # ---- what it knows ------------------------------------------------------------
    def estimates(self) -> SlipEstimates:
        omega_c, s, mu0 = self.x.tolist()
        dv, V, _ = self._speeds(omega_c, s)
        F, _, _, _ = self.force(omega_c, s, mu0)
        V_eff = max(abs(V), self._speed_floor)
        cond = self.condition(mu0)
        mu = cond.mu0 * ((1.0 - cond.A) * exp(-cond.B * abs(dv)) + cond.A)
        return SlipEstimates(
            omega_motor=omega_c + (1.0 - self._rho) * s,
            omega_roller=(omega_c - self._rho * s) * self._roller_per_R,
            creepage=dv / V_eff, creep_force=F, mu=mu, mu0=mu0,
            mu0_std=math.sqrt(max(self.P[MU0, MU0], 0.0)),
            epsilon=self._eps_scale * abs(dv) / V_eff / mu, inertia=self.J, V=V)

    def is_finite(self) -> bool:
        return math.isfinite(float(self.x.sum()) + float(self.P.sum()) + self.J)

    def extras(self) -> dict:
        """The rest of the state, JSON-able: the onset test's window."""
        return {"history": [[*record.start, *record.P.ravel().tolist(), record.gain, record.dt,
                             record.gain_variance, record.torque, z, normalised]
                            for record, z, normalised in self._history]}

    def restore_extras(self, extras: dict) -> None:
        self._history = []
        for row in extras["history"]:
            start, P, rest = row[:N], np.reshape(row[N:N + N * N], (N, N)), row[N + N * N:]
            record = _Record(list(start), P, rest[0], rest[1], rest[2], rest[3])
            self._history.append((record, rest[4], rest[5]))

    STATE_SIZE = N + N * N + 2

    def get_state(self) -> list[float]:
        return [*self.x.tolist(), *self.P.ravel().tolist(), self.J, min(self.unobserved, 1e9)]

    def set_state(self, values) -> None:
        self.x[:] = values[:N]
        self.P[...] = np.reshape(values[N:N + N * N], (N, N))
        self.J = float(values[N + N * N])
        self.unobserved = float(values[N + N * N + 1])
        self._history = []
