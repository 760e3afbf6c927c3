"""Extended Kalman filter of section 3.1: creepage, creep force and friction from
the motor's voltages, currents and speed.

State (a variant of eq. 3-3, docs/estimator.md):

    x = [i_alpha, i_beta, psi_alpha, psi_beta, omega_motor, omega_roller, F, mu0]

Measurements: the currents and the motor speed of eq. 3-4, z = [i_alpha, i_beta,
omega_motor], and one pseudo-measurement, the creep law itself: 0 = F - F_Polach(
gamma(omega_motor, omega_roller), mu0) (eq. 2-8 to 2-12). The measured stator
voltages are the machine model's inputs, as in any drive observer, rather than
random-walk states measured directly (eq. 3-3, 3-4): the same information, two
states fewer.

Why the creep force is a state (as F_gamma is in eq. 3-3) and the creep law a
constraint rather than part of the dynamics: the creep force is about 4 % of the
motor's torque at the rig (300 N gives 20 N.m at the motor), so the motor speed
says little about whether the light roller follows; with the stiff creep law in
the prediction the filter tied the roller speed to the motor speed and never saw
slip. With F a state, the roller speed is dead-reckoned from F (eq. 2-3), the
motor speed pins F (eq. 2-1), and the constraint pins the creepage where the
creep curve is steep (adhesion) and mu0 where it is flat (saturation), which is
the paper's observation that mu0 is seen only when large creepage occurs.

Prediction (eq. 3-5, 3-6) over one sample h, inputs held: the machine by its exact
zero-order-hold solution (``machine.step_exact``); the speeds by eq. 2-1 and 2-3
with the trapezoidal means of torque and force over the sample; the force follows
the torque in the ratio of the inertias while the contact adheres (and holds as it
saturates), plus a random walk; mu0 a random walk. Correction (eq. 3-7 to 3-9): the
three measurements (linear, one 3x3 batch), then the pseudo-measurement
(linearised, a scalar), each with the optimal gain and P -= K (P H^T)^T; P is made
exactly symmetric again every SYMMETRISE_EVERY samples (the Joseph form costs a
dense 8x8 triple product per update and gave the same estimate to 1e-9 here).

The filter's own parameters (machine, rig, contact, friction family) are given
separately from the plant's, so a mismatch is explicit.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from . import machine
from .parameters import ContactParams, MachineParams, ParameterError, PolachCondition, RigParams, param
from .polach import TABLE1, CreepLaw, FrictionInterpolation, traction_coefficient

STATE = ("i_alpha", "i_beta", "psi_alpha", "psi_beta", "omega_motor", "omega_roller",
         "creep_force", "mu0")
N = len(STATE)
MEASURED = (0, 1, 4)  # i_alpha, i_beta, omega_motor
F_STATE, MU0_STATE = 6, 7
_BEFORE_MU0 = (0.0,) * MU0_STATE  # mu0 is a random walk: its row of the Jacobian is a unit row
SYMMETRISE_EVERY = 64  # samples between making P exactly symmetric again
_MATRIX = struct.Struct(f"{N * N}d")  # the Jacobian's 64 floats, packed for numpy in one call


@dataclass(frozen=True)
class EkfTuning:
    """Noise covariances of the filter, per sample (diagonal, as in the paper).

    q: process noise variances of the eight states; r: measurement noise
    variances of i_alpha, i_beta [A^2] and omega_motor [(rad/s)^2]; r_creep_law:
    variance of the creep-law pseudo-measurement [N^2]; p0: initial state
    variances; mu0_start: the friction the filter assumes before it has seen any
    slip; mu0_range: the bounds its estimate is kept in; mu0_variance_max: the
    variance of mu0 is capped there, since mu0 is unobservable in adhesion;
    saturation_gate: the creep law may move mu0 only where Polach's epsilon
    (eq. 2-9) exceeds it, i.e. near saturation (3: 75 % of mu F_N), evaluated at
    the creepage's lower bound |gamma| - gate_sigmas * sigma_gamma: only when the
    filter is confident that the contact is saturated, and only while the creepage
    is at least half its peak in the current slip episode: as the wheel re-adheres
    the estimated creepage lags the true one, and the creep law would read that
    lag as friction falling. innovation_gate: when the
    motor speed's normalised innovation squared exceeds it (25: five standard
    deviations), the creep force changed faster than its process noise allows
    (a slip begins or ends), and its variance is raised just enough to explain
    the innovation (innovation-based adaptation, as for manoeuvres in tracking).
    """

    q: tuple = (1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 10.0, 1e-4)
    r: tuple = (1e-2, 1e-2, 1e-6)
    r_creep_law: float = param(1e4, unit="N2", description="EKF variance of the creep-law pseudo-measurement [N^2]")
    p0: tuple = (1e-2, 1e-2, 1e-2, 1e-2, 1e-4, 1e-4, 1e2, 1e-2)
    mu0_start: float = param(0.55, unit="1", description="Friction the estimator assumes before it has seen slip")
    mu0_range: tuple = (0.01, 1.0)
    mu0_variance_max: float = 0.25
    saturation_gate: float = param(3.0, unit="1",
                                   description="Polach epsilon above which the creep law may move mu0")
    gate_sigmas: float = param(1.0, unit="1", description="Standard deviations of creepage the gate must clear")
    innovation_gate: float = 25.0

    def __post_init__(self):
        for name, size in (("q", N), ("r", 3), ("p0", N), ("mu0_range", 2)):
            values = getattr(self, name)
            if len(values) != size or not all(math.isfinite(v) for v in values):
                raise ParameterError(f"EkfTuning.{name} must be {size} finite numbers, got {values!r}")
        for name in ("q", "r", "p0"):
            if not all(v > 0 for v in getattr(self, name)):
                raise ParameterError(f"EkfTuning.{name} must be > 0, got {getattr(self, name)!r}")
        if not (math.isfinite(self.gate_sigmas) and self.gate_sigmas >= 0):
            raise ParameterError(f"EkfTuning.gate_sigmas must be >= 0, got {self.gate_sigmas!r}")
        for name in ("r_creep_law", "mu0_variance_max", "saturation_gate", "innovation_gate"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ParameterError(f"EkfTuning.{name} must be > 0, got {getattr(self, name)!r}")
        lo, hi = self.mu0_range
        if not 0 < lo < hi:
            raise ParameterError(f"EkfTuning.mu0_range must satisfy 0 < low < high, got {self.mu0_range!r}")
        if not lo <= self.mu0_start <= hi:
            raise ParameterError(f"EkfTuning.mu0_start must lie in mu0_range, got {self.mu0_start!r}")


class Estimates(NamedTuple):
    """What the filter knows after a correction."""

    T_e: float  # eq. 3-12 with the measured currents and the estimated flux [N.m]
    creepage: float  # eq. 2-12 from the estimated speeds [1]
    creep_force: float  # eq. 2-8 per wheel [N]
    mu: float  # eq. 2-10 at the estimated slip velocity [1]
    mu0: float  # friction coefficient [1]
    omega_roller: float  # [rad/s]


@dataclass
class ExtendedKalmanFilter:
    """x / P: the prior after ``predict``, the posterior after ``update``."""

    machine_params: MachineParams
    rig: RigParams
    contact: ContactParams
    tuning: EkfTuning = field(default_factory=EkfTuning)
    friction_table: dict = field(default_factory=lambda: TABLE1)

    def __post_init__(self):
        self._k = machine.MachineCoefficients.of(self.machine_params)
        self._Q = np.diag(self.tuning.q)
        self._q_mu0 = float(self.tuning.q[MU0_STATE])
        self._R = np.diag(self.tuning.r)
        self._r = tuple(float(v) for v in self.tuning.r)
        r = self.rig
        self._kF = r.gear_ratio / r.R_wheel  # omega_motor per wheel surface speed
        self._motor_per_force = 2.0 * r.R_wheel / (r.gear_ratio * r.J_eqv)  # eq. 2-1
        self._roller_per_force = 2.0 * r.R_roller / r.J_roller  # eq. 2-3
        # force per torque while the contact adheres: the roller's share of the inertia
        self._force_per_torque_stuck = r.J_roller * r.R_wheel / (
            2.0 * (r.R_roller * r.R_roller) * r.gear_ratio * r.J_total)
        self._J_eqv = r.J_eqv
        self._law = CreepLaw(self.contact, r.F_N)
        # the mu0 bounds and the rig's and contact's values every sample reads, as plain attributes
        self._mu0_low, self._mu0_high = self.tuning.mu0_range
        self._R_roller, self._F_N, self._speed_floor = r.R_roller, r.F_N, self.contact.creep_speed_floor
        self._friction = FrictionInterpolation(self.friction_table)
        self._force_column = None
        self._posterior_mu = None  # mu of ``estimates`` at the current posterior (None: not taken)
        # x and P are views of one buffer, updated in place: no array per sample, one sum to test
        self._state = np.zeros(N + N * N)
        self.x, self.P = self._state[:N], self._state[N:].reshape(N, N)
        self.P[...] = np.diag(self.tuning.p0)
        self.episode_peak = 0.0  # largest |creepage| of the current slip episode
        self._samples = 0

    def start(self, i_alpha: float, i_beta: float, psi_alpha: float, psi_beta: float,
              omega_motor: float) -> None:
        """Initial state: the drive's flux (it magnetised the machine), no slip, no force, mu0_start."""
        ratio = self.rig.R_wheel / (self.rig.gear_ratio * self.rig.R_roller)
        self.x[:] = (i_alpha, i_beta, psi_alpha, psi_beta, omega_motor, omega_motor * ratio, 0.0,
                     self.tuning.mu0_start)
        self.P[...] = np.diag(self.tuning.p0)
        self.episode_peak = 0.0
        self._posterior_mu = None

    def condition(self, mu0: float) -> PolachCondition:
        """The filter's friction model: Table 1 interpolated in mu0."""
        return self._friction(mu0)

    # ---- prediction, eq. 3-5 and 3-6 ------------------------------------------------
    def predict(self, u_alpha: float, u_beta: float, h: float) -> None:
        """Eq. 3-5 and 3-6, with mu0's variance capped (mu0_variance_max): mu0 is unobservable
        in adhesion, where its variance would grow without end. Its predicted variance is
        P[mu0, mu0] + q (its row of F is a unit row); past the cap, mu0's row and column of
        the predicted P are scaled by s = sqrt(cap / that), which is mu0's row of F scaled by
        s and its process noise by s^2: the variance is then the cap."""
        cap = self.tuning.mu0_variance_max
        predicted = self.P.item(MU0_STATE, MU0_STATE) + self._q_mu0
        scale = math.sqrt(cap / predicted) if predicted > cap else 1.0
        x_new, F = self.transition(self.x, u_alpha, u_beta, h, scale)
        self.x[:] = x_new
        P = self.P
        np.dot(np.dot(F, P), F.T, out=P)  # eq. 3-6
        P += self._Q
        if scale != 1.0:
            P[MU0_STATE, MU0_STATE] = cap
        # how the prior force moved this prediction: column F_STATE of F (eq. 2-1, 2-3 rows)
        self._force_column = (0.0, 0.0, 0.0, 0.0, -h * self._motor_per_force, h * self._roller_per_force,
                              1.0, 0.0)

    def transition(self, x, u_alpha: float, u_beta: float, h: float, mu0_row: float = 1.0):
        """The model's state after h (eq. 3-5) and its Jacobian with respect to x (its mu0 row
        scaled by ``mu0_row``: the variance cap, ``predict``).

        The speeds take the torque's trapezoidal mean over the sample, from the
        machine states at both ends: the current loop moves the torque within one
        sample, and the start value alone reads a torque rise as a creep force.
        Computed in plain floats (small, structured matrices): the state a tuple, the Jacobian
        one array.
        """
        xs = x.tolist()
        electrical, phi, d_e, dT1_dx = self._electrical_step(xs, u_alpha, u_beta, h)
        T0, dT0 = self._torque(xs)
        T1 = self._k.k_T * (electrical[2] * electrical[1] - electrical[3] * electrical[0])  # eq. 3-12
        a_m, a_r, J = self._motor_per_force, self._roller_per_force, self._J_eqv
        # the force follows the torque while the contact adheres and holds while it slips
        share = self._force_per_torque_stuck * self._adhesion_share(xs)
        force = xs[F_STATE] + share * (T1 - T0)
        F_mean = 0.5 * (xs[F_STATE] + force)
        omega_motor = xs[4] + h * (0.5 * (T0 + T1) / J - a_m * F_mean)  # eq. 2-1
        omega_roller = xs[5] + h * a_r * F_mean  # eq. 2-3
        # rows of the Jacobian: the force, then the speeds through F_mean = F + share (T1 - T0) / 2;
        # dT1_dx: d T1 / d(i_alpha, i_beta, psi_alpha, psi_beta, omega_motor) through the step
        force_row = [share * (a - b) for a, b in zip(dT1_dx, dT0)]
        hm, hr, hJ = -h * a_m, h * a_r, 0.5 * h / J
        motor_row = [0.5 * hm * f + hJ * (a + b) for f, a, b in zip(force_row, dT0, dT1_dx)]
        motor_row[4] += 1.0
        roller_row = [0.5 * hr * f for f in force_row]
        e0, e1, e2, e3 = d_e
        F = np.frombuffer(_MATRIX.pack(*phi[0], e0, 0.0, 0.0, 0.0, *phi[1], e1, 0.0, 0.0, 0.0,
                                       *phi[2], e2, 0.0, 0.0, 0.0, *phi[3], e3, 0.0, 0.0, 0.0,
                                       *motor_row, 0.0, hm, 0.0, *roller_row, 1.0, hr, 0.0,
                                       *force_row, 0.0, 1.0, 0.0, *_BEFORE_MU0, mu0_row)).reshape(N, N)
        return (*electrical, omega_motor, omega_roller, force, xs[MU0_STATE]), F

    def _adhesion_share(self, x) -> float:
        """How much of a torque change the contact passes to the roller: all of it while the
        force is below the top of the creep curve (the creepage settles on the curve within
        microseconds), none at the top; a linear fade over the last 10 % of mu F_N."""
        mu = self._posterior_mu  # the estimates' traction coefficient, if taken at this x
        if mu is None:
            cond, dv, _ = self._contact_point(x)
            mu = traction_coefficient(cond, dv)
        top = mu * self._F_N
        return min(1.0, max(0.0, (top - abs(x[F_STATE])) / (0.1 * top)))

    def _contact_point(self, x):
        """(friction condition, creep velocity dv, mean speed V) at the state."""
        mu0 = min(max(x[MU0_STATE], self._mu0_low), self._mu0_high)
        v_w, v_r = x[4] / self._kF, self._R_roller * x[5]
        return self.condition(mu0), v_r - v_w, 0.5 * (v_r + v_w)

    def _electrical_step(self, x, u_alpha, u_beta, h):
        """Exact ZOH step of eq. 2-4 to 2-7 (machine.step_exact), its Jacobian e^{Mh} in the
        real (i_alpha, i_beta, psi_alpha, psi_beta) coordinates, d/d(omega_motor)
        (machine.speed_sensitivity), and the gradient of the torque at the step's end
        (eq. 3-12) in (i_alpha, i_beta, psi_alpha, psi_beta, omega_motor) at its start.

        Gradients of the real torque in complex states are written as complex numbers,
        dT/d(re) + j dT/d(im): at the end, j k_T psi in i and -j k_T i in psi; a complex
        linear map z1 = a z0 carries a gradient g at z1 back to g conj(a) at z0.
        """
        k = self._k
        n_p = k.pole_pairs
        propagator = machine.zoh_propagator(k, n_p * x[4], h)
        _, _, _, a11, a12, a21, a22 = propagator  # e^{Mh}, complex
        phi = ((a11.real, -a11.imag, a12.real, -a12.imag),  # complex products as real 2x2 blocks
               (a11.imag, a11.real, a12.imag, a12.real),
               (a21.real, -a21.imag, a22.real, -a22.imag),
               (a21.imag, a21.real, a22.imag, a22.real))
        new = machine.propagate(k, propagator, x[0], x[1], x[2], x[3], u_alpha, u_beta)
        s_i, s_psi = machine.speed_sensitivity(k, propagator, complex(x[2], x[3]),
                                               complex(new[2], new[3]), h)
        d_domega = (n_p * s_i.real, n_p * s_i.imag, n_p * s_psi.real, n_p * s_psi.imag)
        g_i, g_psi = 1j * k.k_T * complex(new[2], new[3]), -1j * k.k_T * complex(new[0], new[1])
        start_i = g_i * a11.conjugate() + g_psi * a21.conjugate()
        start_psi = g_i * a12.conjugate() + g_psi * a22.conjugate()
        speed = n_p * (g_i.conjugate() * s_i + g_psi.conjugate() * s_psi).real
        return new, phi, d_domega, (start_i.real, start_i.imag, start_psi.real, start_psi.imag, speed)

    def _torque(self, x):
        """T_e of eq. 3-12 and its gradient in (i_alpha, i_beta, psi_alpha, psi_beta, omega_motor)."""
        kT = self._k.k_T
        T = kT * (x[2] * x[1] - x[3] * x[0])
        return T, (-kT * x[3], kT * x[2], kT * x[1], -kT * x[0], 0.0)

    # ---- correction, eq. 3-7 to 3-9 -------------------------------------------------
    def update(self, i_alpha: float, i_beta: float, omega_motor: float) -> None:
        """The measurements, then the creep-law pseudo-measurement (eq. 3-7 to 3-9).

        Both with the optimal gain: K = P H^T S^-1, x += K residual, P -= K (P H^T)^T.
        """
        self._posterior_mu = None
        self._adapt_force_variance(omega_motor)
        self._correct_measured(i_alpha, i_beta, omega_motor)
        (h_m, h_r, h_mu0), value = self._creep_law(self.x.tolist())
        PHt = np.dot(self.P[:, 4:], (h_m, h_r, 1.0, h_mu0))  # H is zero but in states 4 to 7
        item = PHt.item
        S = h_m * item(4) + h_r * item(5) + item(6) + h_mu0 * item(7) + self.tuning.r_creep_law
        K = PHt * (1.0 / S)  # eq. 3-7, S a scalar
        self.x -= K * value  # eq. 3-8, the residual is 0 - value
        self.P -= np.multiply.outer(K, PHt)  # eq. 3-9
        self._samples += 1
        if self._samples % SYMMETRISE_EVERY == 0:  # P - K (P H^T)^T is symmetric up to rounding
            self.P += self.P.T
            self.P *= 0.5
        lo, hi = self._mu0_low, self._mu0_high
        mu0 = self.x.item(MU0_STATE)
        if not lo <= mu0 <= hi:
            self.x[MU0_STATE] = min(max(mu0, lo), hi)

    def _correct_measured(self, i_alpha: float, i_beta: float, omega_motor: float) -> None:
        """z = (i_alpha, i_beta, omega_motor): H picks states 0, 1 and 4, so (P H^T)^T is three
        rows of P and S = H P H^T + R is 3x3, inverted in closed form."""
        P, x = self.P, self.x
        rows = P.take(MEASURED, axis=0)  # (P H^T)^T, P symmetric
        item = P.item
        r0, r1, r2 = self._r
        a, b, c = item(0, 0) + r0, item(0, 1), item(0, 4)  # S = H P H^T + R
        d, e, f = item(1, 1) + r1, item(1, 4), item(4, 4) + r2
        # S^-1 by cofactors (S symmetric positive definite)
        c00, c01, c02 = d * f - e * e, c * e - b * f, b * e - c * d
        c11, c12, c22 = a * f - c * c, b * c - a * e, a * d - b * b
        k = 1.0 / (a * c00 + b * c01 + c * c02)  # 1 / det S
        c00, c01, c02, c11, c12, c22 = k * c00, k * c01, k * c02, k * c11, k * c12, k * c22
        S_inv = np.array(((c00, c01, c02), (c01, c11, c12), (c02, c12, c22)))
        gain_rows = np.dot(S_inv, rows)  # K^T = S^-1 (P H^T)^T, eq. 3-7
        residual = np.array((i_alpha - x.item(0), i_beta - x.item(1), omega_motor - x.item(4)))
        x += np.dot(residual, gain_rows)  # eq. 3-8
        P -= np.dot(rows.T, gain_rows)  # eq. 3-9

    def _adapt_force_variance(self, omega_motor: float) -> None:
        """Raise the force's process noise of the last prediction when the speed innovation
        is too large for the filter's own covariance (normalised innovation squared)."""
        column = self._force_column
        if column is None:
            return
        residual = omega_motor - self.x.item(4)
        S = self.P.item(4, 4) + self._r[2]
        if residual * residual > self.tuning.innovation_gate * S:
            extra = (residual * residual - S) / (column[4] * column[4])
            self.P += extra * np.outer(column, column)

    def _creep_law(self, x):
        """g(x) = F - F_Polach(dv, V, mu0) and its gradient (the pseudo-measurement 0 = g).

        The gradient is zero but in omega_motor, omega_roller, F (1) and mu0: returned as
        (d/d omega_motor, d/d omega_roller, d/d mu0). mu0 enters it only near saturation
        (saturation_gate): in adhesion the curve does not depend on mu0, and a transient
        mismatch there must not move it.
        """
        cond, dv, V = self._contact_point(x)
        polach, F_dv, F_V, F_mu0 = self._law.partials(cond, dv, V)
        d_mu0 = -F_mu0 if self._saturated(cond, dv, V) else 0.0
        return ((F_dv - 0.5 * F_V) / self._kF, -(F_dv + 0.5 * F_V) * self._R_roller, d_mu0), \
            x[F_STATE] - polach

    def _saturated(self, cond, dv, V) -> bool:
        """Is the contact saturated with confidence: epsilon (eq. 2-9) at the creepage's
        lower bound |gamma| - gate_sigmas sigma_gamma at least saturation_gate, and the
        creepage not yet fallen below half its peak of this slip episode?"""
        V_eff = max(abs(V), self._speed_floor)
        # d gamma / dx, gamma = (v_r - v_w) / V: nonzero in omega_motor and omega_roller only
        g_m, g_r = -1.0 / (self._kF * V_eff), self._R_roller / V_eff
        item = self.P.item
        variance = g_m * g_m * item(4, 4) + 2.0 * g_m * g_r * item(4, 5) + g_r * g_r * item(5, 5)
        sigma = math.sqrt(max(variance, 0.0))
        gamma = abs(dv) / V_eff
        stiffness = self._law.stiffness / (self._F_N * traction_coefficient(cond, dv))
        if stiffness * gamma < 1.0:  # back on the steep part of the curve: the episode is over
            self.episode_peak = 0.0
        gamma_low = max(gamma - self.tuning.gate_sigmas * sigma, 0.0)
        if stiffness * gamma_low < self.tuning.saturation_gate:
            return False
        self.episode_peak = max(self.episode_peak, gamma)
        return gamma >= 0.5 * self.episode_peak

    # ---- what it knows ------------------------------------------------------------
    def estimates(self, i_alpha: float, i_beta: float) -> Estimates:
        x = self.x.tolist()
        T_e = self._k.k_T * (x[2] * i_beta - x[3] * i_alpha)  # eq. 3-12, measured currents
        cond, dv, V = self._contact_point(x)
        mu = self._posterior_mu = traction_coefficient(cond, dv)  # eq. 2-10
        return Estimates(T_e=T_e, creepage=dv / max(abs(V), self._speed_floor),  # eq. 2-12
                         creep_force=x[F_STATE], mu=mu, mu0=x[MU0_STATE], omega_roller=x[5])

    def is_finite(self) -> bool:
        """Whether the estimate, its covariance and the episode peak are all finite."""
        return math.isfinite(self._state.sum() + self.episode_peak)

    #: get_state: x, P (row by row), the episode peak and the sample count
    STATE_SIZE = N + N * N + 2

    def get_state(self) -> list[float]:
        return [*self._state.tolist(), self.episode_peak, float(self._samples)]

    def set_state(self, values) -> None:
        self._state[:] = values[:N + N * N]
        self.episode_peak = float(values[N + N * N])
        self._posterior_mu = None
        self._samples = int(values[N + N * N + 1])
