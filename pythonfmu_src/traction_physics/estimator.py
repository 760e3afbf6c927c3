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
three measurements (linear), then the pseudo-measurement (linearised), each with
the Joseph form of the covariance update, which keeps P symmetric and positive
definite in floating point.

The filter's own parameters (machine, rig, contact, friction family) are given
separately from the plant's, so a mismatch is explicit.
"""
from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field

import numpy as np

from . import machine
from .parameters import ContactParams, MachineParams, ParameterError, PolachCondition, RigParams
from .polach import TABLE1, force_partials, interpolate_conditions, traction_coefficient

STATE = ("i_alpha", "i_beta", "psi_alpha", "psi_beta", "omega_motor", "omega_roller",
         "creep_force", "mu0")
N = len(STATE)
MEASURED = (0, 1, 4)  # i_alpha, i_beta, omega_motor
F_STATE, MU0_STATE = 6, 7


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
    r_creep_law: float = 1e4
    p0: tuple = (1e-2, 1e-2, 1e-2, 1e-2, 1e-4, 1e-4, 1e2, 1e-2)
    mu0_start: float = 0.55
    mu0_range: tuple = (0.01, 1.0)
    mu0_variance_max: float = 0.25
    saturation_gate: float = 3.0
    gate_sigmas: float = 1.0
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


@dataclass(frozen=True)
class Estimates:
    """What the filter knows after a correction."""

    T_e: float  # eq. 3-12 with the measured currents and the estimated flux [N.m]
    creepage: float  # eq. 2-12 from the estimated speeds [1]
    creep_force: float  # eq. 2-8 per wheel [N]
    mu: float  # eq. 2-10 at the estimated slip velocity [1]
    mu0: float  # friction coefficient [1]
    omega_roller: float  # [rad/s]


@dataclass
class ExtendedKalmanFilter:
    """x_prior / P_prior after ``predict``, x / P after ``update`` (filterpy's naming)."""

    machine_params: MachineParams
    rig: RigParams
    contact: ContactParams
    tuning: EkfTuning = field(default_factory=EkfTuning)
    friction_table: dict = field(default_factory=lambda: TABLE1)

    def __post_init__(self):
        self._k = machine.MachineCoefficients.of(self.machine_params)
        self._Q = np.diag(self.tuning.q)
        self._R = np.diag(self.tuning.r)
        r = self.rig
        self._kF = r.gear_ratio / r.R_wheel  # omega_motor per wheel surface speed
        self._motor_per_force = 2.0 * r.R_wheel / (r.gear_ratio * r.J_eqv)  # eq. 2-1
        self._roller_per_force = 2.0 * r.R_roller / r.J_roller  # eq. 2-3
        # force per torque while the contact adheres: the roller's share of the inertia
        self._force_per_torque_stuck = r.J_roller * r.R_wheel / (
            2.0 * r.R_roller**2 * r.gear_ratio * r.J_total)
        self.x = np.zeros(N)
        self.P = np.diag(self.tuning.p0)
        self.episode_peak = 0.0  # largest |creepage| of the current slip episode

    def start(self, i_alpha: float, i_beta: float, psi_alpha: float, psi_beta: float,
              omega_motor: float) -> None:
        """Initial state: the drive's flux (it magnetised the machine), no slip, no force, mu0_start."""
        ratio = self.rig.R_wheel / (self.rig.gear_ratio * self.rig.R_roller)
        self.x = np.array([i_alpha, i_beta, psi_alpha, psi_beta, omega_motor,
                           omega_motor * ratio, 0.0, self.tuning.mu0_start])
        self.P = np.diag(self.tuning.p0)
        self.episode_peak = 0.0

    def condition(self, mu0: float) -> PolachCondition:
        """The filter's friction model: Table 1 interpolated in mu0."""
        return interpolate_conditions(mu0, self.friction_table)

    # ---- prediction, eq. 3-5 and 3-6 ------------------------------------------------
    def predict(self, u_alpha: float, u_beta: float, h: float) -> None:
        x_new, F = self.transition(self.x, u_alpha, u_beta, h)
        self.x = x_new
        self.P = F @ self.P @ F.T + self._Q  # eq. 3-6
        self._force_column = F[:, F_STATE].copy()  # how the prior force moved this prediction
        self._cap_mu0_variance()
        self.x_prior, self.P_prior = self.x.copy(), self.P.copy()

    def transition(self, x, u_alpha: float, u_beta: float, h: float):
        """The model's state after h (eq. 3-5) and its Jacobian with respect to x.

        The speeds take the torque's trapezoidal mean over the sample, from the
        machine states at both ends: the current loop moves the torque within one
        sample, and the start value alone reads a torque rise as a creep force.
        """
        electrical, phi_e, d_e_domega = self._electrical_step(x, u_alpha, u_beta, h)
        T0, dT0 = self._torque(x)
        T1, dT1 = self._torque(electrical)
        a_m, a_r = self._motor_per_force, self._roller_per_force
        J = self.rig.J_eqv
        # the force follows the torque while the contact adheres and holds while it slips
        share = self._force_per_torque_stuck * self._adhesion_share(x)
        force = x[F_STATE] + share * (T1 - T0)
        F_mean = 0.5 * (x[F_STATE] + force)
        omega_motor = x[4] + h * (0.5 * (T0 + T1) / J - a_m * F_mean)  # eq. 2-1
        omega_roller = x[5] + h * a_r * F_mean  # eq. 2-3
        F = np.eye(N)
        F[0:4, 0:4] = phi_e
        F[0:4, 4] = d_e_domega
        dT1_dx = dT1 @ phi_e
        dT1_domega = dT1 @ d_e_domega
        F[F_STATE, 0:4] = share * (dT1_dx - dT0)
        F[F_STATE, 4] = share * dT1_domega
        dFmean = 0.5 * F[F_STATE, :].copy()
        dFmean[F_STATE] = 1.0
        F[4, :] = -h * a_m * dFmean
        F[4, 0:4] += 0.5 * h / J * (dT0 + dT1_dx)
        F[4, 4] += 1.0 + 0.5 * h / J * dT1_domega
        F[5, :] = h * a_r * dFmean
        F[5, 5] += 1.0
        return np.array([*electrical, omega_motor, omega_roller, force, x[MU0_STATE]]), F

    def _adhesion_share(self, x) -> float:
        """How much of a torque change the contact passes to the roller: all of it while the
        force is below the top of the creep curve (the creepage settles on the curve within
        microseconds), none at the top; a linear fade over the last 10 % of mu F_N."""
        cond, dv, V = self._contact_point(x)
        top = traction_coefficient(cond, dv) * self.rig.F_N
        return min(1.0, max(0.0, (top - abs(x[F_STATE])) / (0.1 * top)))

    def _contact_point(self, x):
        """(friction condition, creep velocity dv, mean speed V) at the state."""
        mu0 = min(max(x[MU0_STATE], self.tuning.mu0_range[0]), self.tuning.mu0_range[1])
        v_w, v_r = x[4] / self._kF, self.rig.R_roller * x[5]
        return self.condition(mu0), v_r - v_w, 0.5 * (v_r + v_w)

    def _cap_mu0_variance(self) -> None:
        """mu0 is unobservable in adhesion, where its variance would grow without end."""
        p = self.P[MU0_STATE, MU0_STATE]
        cap = self.tuning.mu0_variance_max
        if p > cap:
            scale = math.sqrt(cap / p)
            self.P[MU0_STATE, :] *= scale
            self.P[:, MU0_STATE] *= scale

    def _electrical_step(self, x, u_alpha, u_beta, h):
        """Exact ZOH step of eq. 2-4 to 2-7 (as machine.step_exact) and its Jacobian."""
        k = self._k
        omega_r = k.pole_pairs * x[4]
        rot = complex(k.inv_tau_r, -omega_r)
        m11, m12, m21, m22 = -k.a, k.c * rot, k.g, -rot
        det = m11 * m22 - m12 * m21
        half_tr = 0.5 * (m11 + m22)
        root = cmath.sqrt(half_tr * half_tr - det)
        lam1, lam2 = half_tr + root, half_tr - root
        e1, e2 = cmath.exp(lam1 * h), cmath.exp(lam2 * h)
        f1 = (e1 - e2) / (lam1 - lam2)
        f0 = (lam1 * e2 - lam2 * e1) / (lam1 - lam2)
        a = ((f0 + f1 * m11, f1 * m12), (f1 * m21, f0 + f1 * m22))  # e^{Mh}, complex 2x2
        phi = np.empty((4, 4))
        for r in range(2):
            for c in range(2):
                z = a[r][c]  # complex multiplication as a real 2x2 block
                phi[2 * r:2 * r + 2, 2 * c:2 * c + 2] = ((z.real, -z.imag), (z.imag, z.real))
        new = machine.step_exact(k, x[0], x[1], x[2], x[3], omega_r, u_alpha, u_beta, h)
        # d/d(omega_motor) by a forward difference of the exact step
        delta = 1e-6 * max(1.0, abs(omega_r))
        shifted = machine.step_exact(k, x[0], x[1], x[2], x[3], omega_r + delta, u_alpha, u_beta, h)
        d_domega = np.array([(b - a) / delta for a, b in zip(new, shifted)]) * k.pole_pairs
        return new, phi, d_domega

    def _torque(self, x):
        """T_e of eq. 3-12 and its gradient in (i_alpha, i_beta, psi_alpha, psi_beta)."""
        kT = self._k.k_T
        T = kT * (x[2] * x[1] - x[3] * x[0])
        return T, kT * np.array([-x[3], x[2], x[1], -x[0]])

    # ---- correction, eq. 3-7 to 3-9 -------------------------------------------------
    def update(self, i_alpha: float, i_beta: float, omega_motor: float) -> None:
        """The measurements, then the creep-law pseudo-measurement."""
        self._adapt_force_variance(omega_motor)
        H = np.zeros((3, N))
        H[[0, 1, 2], list(MEASURED)] = 1.0
        residual = np.array([i_alpha, i_beta, omega_motor]) - self.x[list(MEASURED)]
        self._correct(H, residual, self._R)
        h_row, value = self._creep_law(self.x)
        self._correct(h_row[None, :], np.array([-value]), np.array([[self.tuning.r_creep_law]]))
        lo, hi = self.tuning.mu0_range
        self.x[MU0_STATE] = min(max(self.x[MU0_STATE], lo), hi)

    def _adapt_force_variance(self, omega_motor: float) -> None:
        """Raise the force's process noise of the last prediction when the speed innovation
        is too large for the filter's own covariance (normalised innovation squared)."""
        column = getattr(self, "_force_column", None)
        if column is None:
            return
        residual = omega_motor - self.x[4]
        S = self.P[4, 4] + self._R[2, 2]
        if residual * residual > self.tuning.innovation_gate * S:
            extra = (residual * residual - S) / (column[4] * column[4])
            self.P += extra * np.outer(column, column)

    def _correct(self, H, residual, R) -> None:
        P = self.P
        PHt = P @ H.T
        S = H @ PHt + R
        K = np.linalg.solve(S, PHt.T).T  # eq. 3-7, P H^T S^-1 without an explicit inverse
        self.x = self.x + K @ residual  # eq. 3-8
        I_KH = np.eye(N) - K @ H
        self.P = I_KH @ P @ I_KH.T + K @ R @ K.T  # eq. 3-9, Joseph form

    def _creep_law(self, x):
        """g(x) = F - F_Polach(dv, V, mu0) and its gradient (the pseudo-measurement 0 = g).

        mu0 enters the gradient only near saturation (saturation_gate): in adhesion the
        curve does not depend on mu0, and a transient mismatch there must not move it.
        """
        rig, kF = self.rig, self._kF
        cond, dv, V = self._contact_point(x)
        polach, F_dv, F_V, F_mu0 = force_partials(cond, self.contact, rig.F_N, dv, V)
        row = np.zeros(N)
        row[4] = -(-F_dv + 0.5 * F_V) / kF
        row[5] = -(F_dv + 0.5 * F_V) * rig.R_roller
        row[F_STATE] = 1.0
        if self._saturated(x, cond, dv, V):
            row[MU0_STATE] = -F_mu0
        return row, x[F_STATE] - polach

    def _saturated(self, x, cond, dv, V) -> bool:
        """Is the contact saturated with confidence: epsilon (eq. 2-9) at the creepage's
        lower bound |gamma| - gate_sigmas sigma_gamma at least saturation_gate, and the
        creepage not yet fallen below half its peak of this slip episode?"""
        V_eff = max(abs(V), self.contact.creep_speed_floor)
        gradient = np.zeros(N)  # d gamma / d x, gamma = (v_r - v_w) / V
        gradient[4] = -1.0 / (self._kF * V_eff)
        gradient[5] = self.rig.R_roller / V_eff
        sigma = math.sqrt(max(float(gradient @ self.P @ gradient), 0.0))
        gamma = abs(dv) / V_eff
        stiffness = self.contact.stiffness / (self.rig.F_N * traction_coefficient(cond, dv))
        if stiffness * gamma < 1.0:  # back on the steep part of the curve: the episode is over
            self.episode_peak = 0.0
        gamma_low = max(gamma - self.tuning.gate_sigmas * sigma, 0.0)
        if stiffness * gamma_low < self.tuning.saturation_gate:
            return False
        self.episode_peak = max(self.episode_peak, gamma)
        return gamma >= 0.5 * self.episode_peak

    # ---- what it knows ------------------------------------------------------------
    def estimates(self, i_alpha: float, i_beta: float) -> Estimates:
        x = self.x
        rig = self.rig
        T_e = self._k.k_T * (x[2] * i_beta - x[3] * i_alpha)  # eq. 3-12, measured currents
        v_w = rig.R_wheel * x[4] / rig.gear_ratio
        v_r = rig.R_roller * x[5]
        V = 0.5 * (v_w + v_r)  # eq. 2-11
        floor = self.contact.creep_speed_floor
        return Estimates(T_e=T_e, creepage=(v_r - v_w) / max(abs(V), floor),
                         creep_force=float(x[F_STATE]),
                         mu=traction_coefficient(self.condition(x[MU0_STATE]), v_r - v_w),
                         mu0=float(x[MU0_STATE]), omega_roller=float(x[5]))

    def get_state(self) -> list[float]:
        return [*map(float, self.x), *map(float, self.P.ravel()), self.episode_peak]

    def set_state(self, values) -> None:
        self.x = np.array(values[:N], dtype=float)
        self.P = np.array(values[N:N + N * N], dtype=float).reshape(N, N)
        self.episode_peak = float(values[N + N * N])
