"""Indirect (rotor) field-oriented current control with an ideal inverter (paper ref. [12]).

Bose, Modern Power Electronics and AC Drives (2002), section 8.3: the rotor
flux angle is the integral of the electrical rotor speed plus the commanded
slip frequency; flux and torque current references follow from psi_r* and
T_e*. Synchronous-frame PI current regulators with cross-coupling and back-EMF
decoupling produce the voltage command; the ideal inverter applies it,
limited in magnitude, held over the sample period in the stationary frame.

Above base speed, with ``FieldWeakeningParams``, the flux command falls as 1/omega
and the torque current is limited by the voltage the inverter has left at that speed
as well as by the current limit (``_field_weakening``, docs/physics.md).

One call of ``FieldOrientedControl.sample`` is one sample instant of the
discrete controller; its state (flux angle, flux estimate, PI integrators)
is explicit so that an FMU can save and restore it.
"""
from __future__ import annotations

import math

from .elementary import cos_sin, square
from .clarke import inverse_park, park
from .parameters import FieldWeakeningParams, FocParams, MachineParams

_TWO_PI = 2.0 * math.pi


class FieldOrientedControl:
    """Discrete indirect field-oriented control of the stator current.

    In the rotor-flux frame the stator voltage equations are (Bose, section 8.3)

        u_d = R_sigma i_d + sigma L_s di_d/dt - omega_e sigma L_s i_q - (L_m R_r / L_r^2) psi_r
        u_q = R_s i_q + sigma L_s di_q/dt + omega_e sigma L_s i_d + omega_e (L_m / L_r) psi_r

    The coupling terms are fed forward, so each PI regulates a first-order plant
    sigma L_s s + R (R = R_sigma on d, R_s on q), and internal-model design
    (Harnefors & Nee 1998), K_p = alpha sigma L_s, K_i = alpha R, makes each loop
    first order with bandwidth alpha. Anti-windup by back-calculation of the
    limited voltage.
    """

    STATE = ("theta", "psi_est", "integ_d", "integ_q")

    def __init__(self, machine: MachineParams, params: FocParams,
                 weakening: FieldWeakeningParams | None = None):
        self.machine = machine
        self.params = params
        self.weakening = weakening
        self._weakened_at = None  # (omega_motor, (i_d*, driving and braking i_q limits))
        alpha = params.current_bandwidth
        self.K_p = alpha * machine.sigma * machine.L_s
        self.K_i_d = alpha * machine.R_sigma
        self.K_i_q = alpha * machine.R_s
        self._flux_drop = machine.L_m * machine.R_r / square(machine.L_r)
        self._sigma_L_s = machine.sigma * machine.L_s
        self._L_m = machine.L_m
        self._Lm_over_Lr = machine.L_m / machine.L_r
        self._inv_tau_r = 1.0 / machine.tau_r
        self._k_T = machine.torque_constant
        self._n_p = machine.pole_pairs
        self._T_s = params.sample_time
        self._psi_floor = 0.05 * params.psi_r_ref
        self._U_max = params.U_max
        self._i_d_ref = params.psi_r_ref / self._L_m  # the flux current of psi_r*
        self._i_q_max = math.sqrt(max(square(params.I_max) - square(self._i_d_ref), 0.0))  # what the limit leaves
        self.reset_magnetised()

    def reset_magnetised(self, psi: float | None = None) -> None:
        """State of a drive that has been magnetised: flux at ``psi`` (default psi_r*), theta = 0.

        The d-axis integrator holds the voltage R_sigma i_d* of that steady state,
        so the current loop starts without a transient.
        """
        psi = self.params.psi_r_ref if psi is None else psi
        i_d_ref = psi / self._L_m
        self.theta = 0.0
        self.psi_est = psi
        self.integ_d = self.machine.R_sigma * i_d_ref
        self.integ_q = 0.0

    def reset_demagnetised(self) -> None:
        """State of a drive switched on with no flux in the machine."""
        self.theta = 0.0
        self.psi_est = 0.0
        self.integ_d = 0.0
        self.integ_q = 0.0

    def get_state(self) -> tuple[float, ...]:
        return tuple(getattr(self, name) for name in self.STATE)

    def set_state(self, state) -> None:
        for name, value in zip(self.STATE, state):
            setattr(self, name, float(value))

    def current_references(self, T_e_ref: float, omega_motor: float = 0.0) -> tuple[float, float]:
        """(i_d*, i_q*) from psi_r* and T_e*, with i_q* limited by the current limit (and
        in field weakening psi_r* and the limits at the shaft speed ``omega_motor``)."""
        psi = max(self.psi_est, self._psi_floor)
        i_q_ref = T_e_ref / (self._k_T * psi)
        if self.weakening is None:
            i_q_max = self._i_q_max
            return self._i_d_ref, max(-i_q_max, min(i_q_max, i_q_ref))
        i_d_ref, driving, braking = self._field_weakening(omega_motor)
        return i_d_ref, max(-braking, min(driving, i_q_ref))

    def torque_limit(self, omega_motor: float) -> float:
        """The largest driving torque [N.m] the drive gives now: k_T psi i_q limit (eq. 3-12)."""
        psi = max(self.psi_est, self._psi_floor)
        if self.weakening is None:
            return self._k_T * psi * self._i_q_max
        return self._k_T * psi * self._field_weakening(omega_motor)[1]

    def flux_reference(self, omega_motor: float) -> float:
        """psi_r* [Wb]: the parameter, or in field weakening L_m i_d* at this speed."""
        if self.weakening is None:
            return self.params.psi_r_ref
        return self._L_m * self._field_weakening(omega_motor)[0]

    def _field_weakening(self, omega_motor: float) -> tuple[float, float, float]:
        """(i_d*, driving i_q limit, braking i_q limit) [A] at this shaft speed (computed
        again only when it changes: it is held over a communication step).

        psi_r* = min(psi_rated, share U_max L_m / (L_s |omega_r|)): the no-load stator
        voltage omega_r L_s i_d* stays at share U_max above base speed (Bose 2002, 8.3).
        Each i_q limit is the largest |i_q| within the current limit whose steady-state
        stator voltage (rotor-flux frame, psi_r = L_m i_d*, slip omega_sl = L_m i_q /
        (t_r psi_r)) is at most margin U_max:
            u_d = R_s i_d - omega_e sigma L_s i_q,  u_q = R_s i_q + omega_e L_s i_d.
        """
        if self._weakened_at is not None and self._weakened_at[0] == omega_motor:
            return self._weakened_at[1]
        fw, m = self.weakening, self.machine
        omega_r = self._n_p * omega_motor
        no_load_volts_per_wb = abs(omega_r) * m.L_s / self._L_m
        budget = fw.flux_voltage_share * self._U_max
        psi = self.params.psi_r_ref
        if no_load_volts_per_wb * psi > budget:
            psi = budget / no_load_volts_per_wb
        i_d = psi / self._L_m
        i_q_current = math.sqrt(max(square(self.params.I_max) - square(i_d), 0.0))
        limits = tuple(self._voltage_limited(i_d, psi, omega_r, sign, i_q_current) for sign in (1.0, -1.0))
        value = (i_d, *limits)
        self._weakened_at = (omega_motor, value)
        return value

    def _voltage_limited(self, i_d: float, psi: float, omega_r: float, sign: float, q_max: float) -> float:
        """The largest q in [0, q_max] whose i_q = sign q keeps the steady-state voltage within
        margin U_max: safeguarded Newton on f(q) = |u|^2 - (margin U_max)^2 from q_max."""
        m = self.machine
        slip_per_amp = self._L_m * self._inv_tau_r / psi
        sigma_L_s, L_s, R_s = self._sigma_L_s, m.L_s, m.R_s
        u_max_sq = square(self.weakening.voltage_margin * self._U_max)

        def f_and_slope(q):
            i_q = sign * q
            omega_e = omega_r + slip_per_amp * i_q
            u_d = R_s * i_d - omega_e * sigma_L_s * i_q
            u_q = R_s * i_q + omega_e * L_s * i_d
            du_d = -sigma_L_s * (omega_e + slip_per_amp * i_q)  # d u_d / d i_q
            du_q = R_s + slip_per_amp * L_s * i_d
            return u_d * u_d + u_q * u_q - u_max_sq, sign * 2.0 * (u_d * du_d + u_q * du_q)

        f, slope = f_and_slope(q_max)
        if f <= 0.0:
            return q_max
        if f_and_slope(0.0)[0] >= 0.0:
            return 0.0  # not even the flux fits (far beyond what share and margin allow)
        lo, hi, q = 0.0, q_max, q_max
        for _ in range(60):
            q_new = q - f / slope if slope > 0.0 else 0.5 * (lo + hi)
            if not lo <= q_new <= hi:
                q_new = 0.5 * (lo + hi)
            if abs(q_new - q) <= 1e-9 * (1.0 + q_max):
                return q_new
            f, slope = f_and_slope(q_new)
            if f > 0.0:
                hi = q_new
            else:
                lo = q_new
            q = q_new
        return lo

    def sample(self, i_alpha: float, i_beta: float, omega_motor: float,
               T_e_ref: float) -> tuple[float, float]:
        """One sample: measured currents [A], shaft speed [rad/s], T_e* [N.m] -> (u_alpha, u_beta) [V]."""
        T_s = self._T_s
        i_d_ref, i_q_ref = self.current_references(T_e_ref, omega_motor)
        psi = max(self.psi_est, self._psi_floor)
        omega_slip = self._L_m * self._inv_tau_r * i_q_ref / psi  # slip relation L_m R_r i_q* / (L_r psi_r)
        omega_e = self._n_p * omega_motor + omega_slip
        cos_t, sin_t = cos_sin(self.theta)
        i_d, i_q = park(i_alpha, i_beta, cos_t, sin_t)
        e_d, e_q = i_d_ref - i_d, i_q_ref - i_q
        # PI plus decoupling of the cross-coupling and back-EMF terms
        u_d_pi = self.K_p * e_d + self.integ_d
        u_q_pi = self.K_p * e_q + self.integ_q
        u_d = u_d_pi - omega_e * self._sigma_L_s * i_q - self._flux_drop * psi
        u_q = u_q_pi + omega_e * (self._sigma_L_s * i_d + self._Lm_over_Lr * psi)
        # Inverter voltage limit, then back-calculation anti-windup (gain 1/K_p)
        magnitude = math.hypot(u_d, u_q)
        scale = min(1.0, self._U_max / magnitude) if magnitude > 0.0 else 1.0
        u_d_lim, u_q_lim = scale * u_d, scale * u_q
        self.integ_d += self.K_i_d * T_s * (e_d + (u_d_lim - u_d) / self.K_p)
        self.integ_q += self.K_i_q * T_s * (e_q + (u_q_lim - u_q) / self.K_p)
        u_alpha, u_beta = inverse_park(u_d_lim, u_q_lim, cos_t, sin_t)
        # Current-model flux estimate (t_r dpsi/dt = L_m i_d* - psi) and angle update
        self.psi_est += T_s * self._inv_tau_r * (self._L_m * i_d_ref - self.psi_est)
        self.theta = math.remainder(self.theta + omega_e * T_s, _TWO_PI)
        return u_alpha, u_beta
