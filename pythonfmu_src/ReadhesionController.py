"""Re-adhesion controller FMU: speed loop, extended Kalman filter and re-adhesion
limiter (Zhao & Liang, Fig. 8 and 9; section 3.1 and 4.1).

It takes what a drive measures: the phase currents and voltages (Clarke-transformed
here) and the motor speed, and the speed command; it gives the torque command
T_e_ref. Every ``sample_time`` (its own clock) it

1. reads the measurements through an optional sensor model (seeded Gaussian
   noise, then quantisation),
2. runs one prediction and correction of the EKF (traction_physics.estimator),
3. computes the torque limit of eq. 4-1, 4-2 from the estimates
   (traction_physics.readhesion),
4. runs the speed PI with that limit (the command saturator) and the torque PI
   of Fig. 9 on the error to the estimated torque.

With ``readhesion_enabled`` false, steps 3 and 4 reduce to the plain speed PI
(field-oriented control without re-adhesion control); the estimator still runs.
The estimator's model parameters (``model_*``) are separate from the plant's, so
a mismatch can be studied.
"""
import math
import random

from pythonfmu import Boolean, Fmi2Slave, Integer

from fmu_support import FmuShell, SampleClock
from traction_physics.clarke import abc_to_alpha_beta
from traction_physics.estimator import EkfTuning, ExtendedKalmanFilter
from traction_physics.parameters import (ContactParams, MachineParams, ParameterError, RigParams,
                                         SpeedLoopParams)
from traction_physics.readhesion import ReadhesionParams, TorqueLimit, TorqueTrim
from traction_physics.speed_control import SpeedController

_S, _M, _R, _C = SpeedLoopParams(), MachineParams(), RigParams(), ContactParams()
_E, _A = EkfTuning(), ReadhesionParams()


class ReadhesionController(FmuShell, Fmi2Slave):
    description = "Speed loop with EKF-based re-adhesion control for a traction motor (Zhao & Liang)"
    internal_names = ("speed_integrator", "torque_integrator", "torque_last", "sample_index",
                      "started") + tuple(
        f"ekf_{k}" for k in range(ExtendedKalmanFilter.STATE_SIZE))

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = self._declare
        d("omega_ref", "input", "rad/s", "Motor speed command omega_motor*", 0.0)
        d("omega_motor", "input", "rad/s", "Measured motor shaft speed", 0.0)
        for phase in "abc":
            d(f"i_{phase}", "input", "A", f"Measured stator current, phase {phase}", 0.0)
        for phase in "abc":
            d(f"u_{phase}", "input", "V", f"Measured stator voltage, phase {phase} (mean over the sample)", 0.0)
        d("T_e_ref", "output", "N.m", "Torque command T_e* to the motor drive", 0.0)
        d("T_e_est", "output", "N.m", "Estimated electromagnetic torque (eq. 3-12)", 0.0)
        d("creepage_est", "output", "1", "Estimated creepage (eq. 2-12)", 0.0)
        d("creep_force_est", "output", "N", "Estimated creep force per wheel (eq. 2-8)", 0.0)
        d("mu_est", "output", "1", "Estimated traction coefficient (eq. 2-10)", 0.0)
        d("mu0_est", "output", "1", "Estimated friction coefficient", 0.0)
        d("omega_roller_est", "output", "rad/s", "Estimated roller speed", 0.0)
        d("T_e_limit", "output", "N.m", "Torque limit of the re-adhesion controller (eq. 4-1)", _S.T_max)
        d("creepage_opt", "output", "1", "Optimum creepage for the estimated friction (Fig. 2, Table 1)", 0.0)
        d("readhesion_active", "output", "1", "True while the re-adhesion limit holds the speed loop's command",
          False, kind=Boolean)
        d("readhesion_enabled", "parameter", "1", "Re-adhesion control on; off gives plain field-oriented control",
          True, kind=Boolean)
        d("K_p", "parameter", "N.m.s/rad", "Speed PI proportional gain", _S.K_p)
        d("K_i", "parameter", "N.m/rad", "Speed PI integral gain", _S.K_i)
        d("T_max", "parameter", "N.m", "Torque command limit of the drive", _S.T_max)
        d("sample_time", "parameter", "s", "Sample time of speed loop, estimator and limiter", _S.sample_time)
        d("torque_kp", "parameter", "1", "Proportional gain of the torque PI (Fig. 9)", _A.torque_kp)
        d("torque_ki", "parameter", "1/s", "Integral gain of the torque PI (Fig. 9)", _A.torque_ki)
        d("torque_rate", "parameter", "N.m/s", "Largest rise rate of the torque command's magnitude "
          "(0: no ramp)", _A.torque_rate)
        d("reference_speed", "parameter", "m/s", "Speed at which the optimum creepage is read (Fig. 2)",
          _A.reference_speed)
        self._declare_model_parameters()
        self._declare_estimator_tuning()
        self._declare_sensor_model()

    def _declare_model_parameters(self):
        d = self._declare
        for name, unit, what in (("L_m", "H", "magnetising inductance"), ("L_s", "H", "stator inductance"),
                                 ("L_r", "H", "rotor inductance"), ("R_s", "Ohm", "stator resistance"),
                                 ("R_r", "Ohm", "rotor resistance")):
            d(f"model_{name}", "parameter", unit, f"Estimator's model: {what}", getattr(_M, name))
        d("model_pole_pairs", "parameter", "1", "Estimator's model: pole pairs", _M.pole_pairs, kind=Integer)
        for name, unit, what in (("R_wheel", "m", "wheel radius"), ("R_roller", "m", "roller radius"),
                                 ("gear_ratio", "1", "gear ratio"), ("J_motor", "kg.m2", "motor inertia"),
                                 ("J_wheel", "kg.m2", "wheelset inertia"), ("J_roller", "kg.m2", "roller inertia"),
                                 ("F_N", "N", "normal force per wheel")):
            d(f"model_{name}", "parameter", unit, f"Estimator's model: {what}", getattr(_R, name))
        for name, unit, what in (("G", "Pa", "shear modulus"), ("a", "m", "contact semi-axis a"),
                                 ("b", "m", "contact semi-axis b"), ("C11", "1", "Kalker coefficient C11")):
            d(f"model_{name}", "parameter", unit, f"Estimator's model: {what}", getattr(_C, name))

    def _declare_estimator_tuning(self):
        d = self._declare
        names = ("current", "current", "flux", "flux", "speed", "roller", "force", "mu0")
        units = ("A", "A", "Wb", "Wb", "rad/s", "rad/s", "N", "1")
        for k, (name, unit) in enumerate(zip(names, units)):
            if k in (1, 3):
                continue  # one value for both axes
            d(f"q_{name}", "parameter", "1", f"EKF process noise variance per sample, {name} [{unit}^2]",
              _E.q[k])
        d("r_current", "parameter", "1", "EKF measurement noise variance of the currents [A^2]; 0: from the "
          "sensor model, at least 1e-2", 0.0)
        d("r_speed", "parameter", "1", "EKF measurement noise variance of the speed [(rad/s)^2]; 0: from "
          "the sensor model, at least 1e-6", 0.0)
        d("r_creep_law", "parameter", "1", "EKF variance of the creep-law pseudo-measurement [N^2]",
          _E.r_creep_law)
        d("saturation_gate", "parameter", "1", "Polach epsilon above which the creep law may move mu0",
          _E.saturation_gate)
        d("gate_sigmas", "parameter", "1", "Standard deviations of creepage the gate must clear",
          _E.gate_sigmas)
        d("mu0_start", "parameter", "1", "Friction the estimator assumes before it has seen slip",
          _E.mu0_start)

    def _declare_sensor_model(self):
        d = self._declare
        d("noise_current", "parameter", "A", "Standard deviation of the current measurement noise", 0.0)
        d("noise_voltage", "parameter", "V", "Standard deviation of the voltage measurement noise", 0.0)
        d("noise_speed", "parameter", "rad/s", "Standard deviation of the speed measurement noise", 0.0)
        d("quantum_current", "parameter", "A", "Quantisation step of the current measurement (0: none)", 0.0)
        d("quantum_speed", "parameter", "rad/s", "Quantisation step of the speed measurement (0: none)", 0.0)
        d("noise_seed", "parameter", "1", "Seed of the measurement noise", 1, kind=Integer)

    # ---- set-up ---------------------------------------------------------------------
    def _start(self):
        speed = SpeedLoopParams(K_p=self.K_p, K_i=self.K_i, T_max=self.T_max, sample_time=self.sample_time)
        readhesion = ReadhesionParams(reference_speed=self.reference_speed, torque_kp=self.torque_kp,
                                      torque_ki=self.torque_ki, torque_rate=self.torque_rate,
                                      sample_time=self.sample_time)
        model_machine = MachineParams(*(getattr(self, f"model_{n}") for n in
                                        ("L_m", "L_s", "L_r", "R_s", "R_r", "pole_pairs")))
        model_rig = RigParams(*(getattr(self, f"model_{n}") for n in
                                ("R_wheel", "R_roller", "gear_ratio", "J_motor", "J_wheel", "J_roller", "F_N")))
        model_contact = ContactParams(*(getattr(self, f"model_{n}") for n in ("G", "a", "b", "C11")))
        self._check_sensor_model()
        r_current = self.r_current or max(self.noise_current**2 + self.quantum_current**2 / 12, 1e-2)
        r_speed = self.r_speed or max(self.noise_speed**2 + self.quantum_speed**2 / 12, 1e-6)
        tuning = EkfTuning(q=(self.q_current, self.q_current, self.q_flux, self.q_flux, self.q_speed,
                              self.q_roller, self.q_force, self.q_mu0),
                           r=(r_current, r_current, r_speed), r_creep_law=self.r_creep_law,
                           mu0_start=self.mu0_start, saturation_gate=self.saturation_gate,
                           gate_sigmas=self.gate_sigmas)
        self._speed = SpeedController(speed)
        self._ekf = ExtendedKalmanFilter(model_machine, model_rig, model_contact, tuning)
        self._limit = TorqueLimit(model_rig, model_contact, readhesion)
        self._trim = TorqueTrim(readhesion)
        self._clock = SampleClock(self._start_time, speed.sample_time)
        self._L_m = model_machine.L_m
        self._rng = random.Random(self.noise_seed)
        self._sensor_model = any((self.noise_current, self.noise_voltage, self.noise_speed,
                                  self.quantum_current, self.quantum_speed))  # else ideal sensors
        self._started_filter = False
        self.T_e_limit = speed.T_max

    def _check_sensor_model(self):
        for name in ("noise_current", "noise_voltage", "noise_speed", "quantum_current", "quantum_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"parameter {name} must be >= 0, got {value!r}")

    # ---- one sample -----------------------------------------------------------------
    def _advance(self, t, h):
        t_end = t + h
        while self._clock.next_due(t_end) is not None:
            self._sample()
            self._clock.advance()

    def _measure(self, value, noise, quantum):
        if noise:
            value += self._rng.gauss(0.0, noise)
        if quantum:
            value = quantum * round(value / quantum)
        return value

    def _sample(self):
        i_abc, u_abc = (self.i_a, self.i_b, self.i_c), (self.u_a, self.u_b, self.u_c)
        omega = self.omega_motor
        if self._sensor_model:
            m = self._measure
            i_abc = [m(i, self.noise_current, self.quantum_current) for i in i_abc]
            u_abc = [m(u, self.noise_voltage, 0.0) for u in u_abc]
            omega = m(omega, self.noise_speed, self.quantum_speed)
        i_alpha, i_beta = abc_to_alpha_beta(*i_abc)
        u_alpha, u_beta = abc_to_alpha_beta(*u_abc)
        ekf = self._ekf
        if not self._started_filter:  # the drive magnetised the machine: steady-state flux L_m i
            ekf.start(i_alpha, i_beta, self._L_m * i_alpha, self._L_m * i_beta, omega)
            self._started_filter = True
        else:
            ekf.predict(u_alpha, u_beta, self.sample_time)  # eq. 3-5, 3-6
        ekf.update(i_alpha, i_beta, omega)  # eq. 3-7 to 3-9
        est = ekf.estimates(i_alpha, i_beta)
        self.T_e_est, self.creepage_est, self.creep_force_est = est.T_e, est.creepage, est.creep_force
        self.mu_est, self.mu0_est, self.omega_roller_est = est.mu, est.mu0, est.omega_roller
        self.T_e_ref = self._command(est, omega)

    def _command(self, est, omega):
        """Speed PI, saturated at the re-adhesion limit, then the torque PI (Fig. 9)."""
        speed = self._speed
        if not self.readhesion_enabled:
            return speed.sample(self.omega_ref, omega)
        T_limit, _, self.creepage_opt = self._limit.limit(est.mu, est.mu0, est.creepage,
                                                          est.creep_force)  # eq. 4-1, 4-2
        self.T_e_limit = min(T_limit, self.T_max)
        unlimited = speed.params.K_p * (self.omega_ref - omega) + speed.integ
        command = speed.sample(self.omega_ref, omega, limit=self.T_e_limit)  # command saturator
        self.readhesion_active = bool(abs(unlimited) > self.T_e_limit)
        return self._trim.sample(command, est.T_e, self.T_e_limit)

    # ---- FMU state ------------------------------------------------------------------
    def _internal_state(self):
        return [self._speed.integ, self._trim.integ, self._trim.last, self._clock.next_index,
                float(self._started_filter), *self._ekf.get_state()]

    def _internal_state_finite(self):
        return math.isfinite(self._speed.integ + self._trim.integ + self._trim.last) and self._ekf.is_finite()

    def _restore_internal_state(self, values):
        self._speed.integ, self._trim.integ, self._trim.last = values[0], values[1], values[2]
        self._clock.next_index = int(values[3])
        self._started_filter = bool(values[4])
        self._ekf.set_state(values[5:])

    def _extra_state(self):
        version, internal, gauss_next = self._rng.getstate()
        return [version, list(internal), gauss_next]

    def _restore_extra_state(self, value):
        version, internal, gauss_next = value
        self._rng.setstate((version, tuple(internal), gauss_next))
