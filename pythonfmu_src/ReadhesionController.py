"""Re-adhesion controller FMU: speed loop, extended Kalman filter and re-adhesion
limiter (Zhao & Liang, Fig. 8 and 9; section 3.1 and 4.1).

It takes what a drive measures: the phase currents and voltages (Clarke-transformed
here) and the motor speed, and the speed command; it gives the torque command
T_e_ref. Every ``sample_time`` (its own clock) it reads the measurements through an
optional sensor model (seeded Gaussian noise, then quantisation), then by
``method``:

- robust (1, the default, traction_physics.robust_controller): the rotor flux by the
  current model, the slip by the momentum-coordinate EKF that learns the rig's
  inertia and the torque's timing, the limit of eq. 4-1, 4-2 at a creepage target
  read off the creep curve at the current speed with a creepage feedback past it,
  the speed PI saturated at that limit (docs/estimator.md);
- paper (0): the published algorithm: one prediction and correction of the EKF of
  section 3.1 (traction_physics.estimator), the limit of eq. 4-1, 4-2 at the 10 m/s
  optimum creepage (traction_physics.readhesion), the speed PI with that limit and
  the torque PI of Fig. 9 on the error to the estimated torque.

With ``readhesion_enabled`` false the command is the plain speed PI (field-oriented
control without re-adhesion control); the estimator still runs. The estimator's
model parameters (``model_*``) are separate from the plant's, so a mismatch can be
studied.
"""
import math

from pythonfmu import Boolean, Fmi2Slave, Integer

from traction_physics.elementary import square
from fmu_support import VARIANCE_UNITS, FmuShell, SampleClock
from traction_physics.adhesion_limit import ADHESION_LIMIT, NO_LIMIT, AdhesionLimitParams
from traction_physics.clarke import abc_to_alpha_beta
from traction_physics.estimator import EkfTuning, ExtendedKalmanFilter
from traction_physics.parameters import (SPEED_LOOP_BANDWIDTH, ContactParams, MachineParams, ParameterError,
                                         RigParams, SpeedLoopParams, speed_loop)
from traction_physics.readhesion import ReadhesionParams, TorqueLimit, TorqueTrim
from traction_physics.robust_controller import RobustController
from traction_physics.sensor_noise import SensorNoise
from traction_physics.slip_observer import SlipObserverTuning
from traction_physics.speed_control import SpeedController

_S, _R, _E = SpeedLoopParams(), RigParams(), EkfTuning()
PAPER, ROBUST = 0, 1


class ReadhesionController(FmuShell, Fmi2Slave):
    description = "Speed loop with EKF-based re-adhesion control for a traction motor (Zhao & Liang)"
    initial_inputs = ("omega_motor",)  # the roller speed estimate before the first sample
    internal_names = ("speed_integrator", "torque_integrator", "torque_last", "sample_index",
                      "started") + tuple(
        f"ekf_{k}" for k in range(ExtendedKalmanFilter.STATE_SIZE)) + tuple(
        f"robust_{k}" for k in range(RobustController.STATE_SIZE)) + tuple(
        f"last_input_{k}" for k in range(7))

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = self._declare
        d("omega_ref", "input", "rad/s", "Motor speed command omega_motor*", 0.0)
        d("omega_motor", "input", "rad/s", "Measured motor shaft speed", 0.0)
        for phase in "abc":
            d(f"i_{phase}", "input", "A", f"Measured stator current, phase {phase}", 0.0)
        for phase in "abc":
            d(f"u_{phase}", "input", "V", f"Measured stator voltage, phase {phase} (mean over the sample)", 0.0)
        d("omega_roller", "input", "rad/s", "Measured roller (vehicle) speed, the speed reference: a trailer "
          "axle, radar or the rig's roller encoder (read with speed_reference)", 0.0)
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
        d("slip_detected", "output", "1", "True while the estimated creepage exceeds the optimum creepage",
          False, kind=Boolean)
        d("mu0_std", "output", "1", "Standard deviation of the friction estimate (its confidence)", 0.0)
        d("limit_reason", "output", "1", "What limits the torque command: 0 nothing, 1 the drive's T_max, "
          "2 the adhesion limit (eq. 4-1), 3 the creepage feedback (robust method)", 0, kind=Integer)
        d("inertia_est", "output", "kg.m2", "Inertia of the rig at the motor as the estimator has learnt it "
          "(robust method; the model's in the paper method)", _R.J_total)
        d("readhesion_enabled", "parameter", "1", "Re-adhesion control on; off gives plain field-oriented control",
          True, kind=Boolean)
        d("speed_reference", "parameter", "1", "Read the measured roller speed omega_roller as a second "
          "measurement of the robust EKF (off: the motor's behaviour only, as the paper)", False, kind=Boolean)
        d("method", "parameter", "1", "1 robust (default): momentum-coordinate EKF, learnt inertia and timing, "
          "creepage feedback; 0 paper: the published EKF and limiter (docs/estimator.md)", ROBUST, kind=Integer)
        d("speed_bandwidth", "parameter", "rad/s", "Speed-loop bandwidth the PI gains are derived from when "
          "K_p and K_i are 0; at most 0.19/sample_time", SPEED_LOOP_BANDWIDTH)
        d("K_p", "parameter", "N.m.s/rad", "Speed PI proportional gain (0: from speed_bandwidth)", 0.0)
        d("K_i", "parameter", "N.m/rad", "Speed PI integral gain (0: from speed_bandwidth)", 0.0)
        d("T_max", "parameter", "N.m", "Torque command limit of the drive", _S.T_max)
        d("sample_time", "parameter", "s", "Sample time of speed loop, estimator and limiter", _S.sample_time)
        self._declare_fields(ReadhesionParams(), ("torque_kp", "torque_ki", "torque_rate", "reference_speed"))
        self._declare_model_parameters()
        self._declare_estimator_tuning()
        self._declare_sensor_model()

    def _declare_model_parameters(self):
        """The estimator's model of the plant, ``model_<name>`` (the rig's creep speed floor is
        the physics' default)."""
        model = {"prefix": "model_", "about": "Estimator's model"}
        self._declare_fields(MachineParams(), **model)
        self._declare_fields(RigParams(), **model)
        self._declare_fields(ContactParams(), ("G", "a", "b", "C11"), **model)

    def _declare_estimator_tuning(self):
        d = self._declare
        names = ("current", "current", "flux", "flux", "speed", "roller", "force", "mu0")
        units = ("A", "A", "Wb", "Wb", "rad/s", "rad/s", "N", "1")
        for k, (name, unit) in enumerate(zip(names, units)):
            if k in (1, 3):
                continue  # one value for both axes
            variance, written = VARIANCE_UNITS[unit]
            d(f"q_{name}", "parameter", variance, f"EKF process noise variance per sample, {name} [{written}]",
              _E.q[k])
        d("r_current", "parameter", "A2", "EKF measurement noise variance of the currents [A^2]; 0: from the "
          "sensor model, at least 1e-2", 0.0)
        d("r_speed", "parameter", "rad2/s2", "EKF measurement noise variance of the speed [(rad/s)^2]; 0: from "
          "the sensor model, at least 1e-6", 0.0)
        self._declare_fields(_E, ("r_creep_law", "saturation_gate", "gate_sigmas", "mu0_start"))
        observer = SlipObserverTuning()
        self._declare_fields(observer, ("q_slip",), about="Robust EKF")
        d("q_momentum", "parameter", "rad2/s2", "Robust EKF: process noise variance of the momentum speed per sample "
          "[(rad/s)^2]; 0: from the sensor model", 0.0)  # (0 here, not the observer's default)
        self._declare_fields(observer, ("mu0_relax_time",), about="Robust EKF")
        self._declare_fields(AdhesionLimitParams(), ("force_share", "creepage_cap", "response_samples"),
                             about="Robust limit")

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
        if self.method not in (PAPER, ROBUST):
            raise ParameterError(f"parameter method must be {PAPER} (paper) or {ROBUST} (robust), got {self.method!r}")
        readhesion = self._from_fields(ReadhesionParams, sample_time=self.sample_time)
        model_machine = self._from_fields(MachineParams, "model_")
        model_rig = self._from_fields(RigParams, "model_")
        model_contact = self._from_fields(ContactParams, "model_")
        speed = speed_loop(self.sample_time, self.T_max, model_rig.J_total, self.speed_bandwidth, self.K_p, self.K_i)
        self._check_sensor_model()
        r_current = self.r_current or max(square(self.noise_current) + square(self.quantum_current) / 12, 1e-2)
        r_speed = self.r_speed or max(square(self.noise_speed) + square(self.quantum_speed) / 12, 1e-6)
        self._r_speed = r_speed  # the speed reference's too: the same kind of sensor
        tuning = self._from_fields(EkfTuning, q=(self.q_current, self.q_current, self.q_flux, self.q_flux,
                                                 self.q_speed, self.q_roller, self.q_force, self.q_mu0),
                                   r=(r_current, r_current, r_speed))
        self._speed = SpeedController(speed)
        self._ekf = ExtendedKalmanFilter(model_machine, model_rig, model_contact, tuning)
        self._limit = TorqueLimit(model_rig, model_contact, readhesion)
        self._trim = TorqueTrim(readhesion)
        self._clock = SampleClock(self._start_time, speed.sample_time)
        self._L_m = model_machine.L_m
        self._rng = SensorNoise(self.noise_seed)
        self._sensor_model = any((self.noise_current, self.noise_voltage, self.noise_speed,
                                  self.quantum_current, self.quantum_speed))  # else ideal sensors
        self._started_filter = False
        self.T_e_limit = speed.T_max
        q_momentum = self.q_momentum or max(square(self.noise_current) * 1e-4, 1e-8)
        observer = self._from_fields(SlipObserverTuning, q_momentum=q_momentum, r_speed=r_speed,
                                     mu0_start=self.mu0_start)
        limit = self._from_fields(AdhesionLimitParams)
        self._robust = RobustController(model_machine, model_rig, model_contact, speed, observer, limit)
        self._last_inputs = None
        self._initial_outputs(model_rig)

    def _initial_outputs(self, rig: RigParams):
        """The estimates' values before the first sample: the friction prior, no slip."""
        self.inertia_est = rig.J_total
        self.mu0_est, self.mu0_std = self.mu0_start, self._robust.observer.tuning.mu0_std
        self.omega_roller_est = self.omega_motor * rig.R_wheel / (rig.gear_ratio * rig.R_roller)
        surface_speed = self.omega_motor * rig.R_wheel / rig.gear_ratio
        self.creepage_opt = self._robust.limiter.target(surface_speed, self.mu0_start)[0] \
            if self.method == ROBUST else self._limit.gamma_opt(self.mu0_start)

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
        inputs = (omega, *i_abc, *u_abc)
        fresh = inputs != self._last_inputs  # the same inputs again: the plant did not step
        self._last_inputs = inputs
        if self._sensor_model:
            m = self._measure
            i_abc = [m(i, self.noise_current, self.quantum_current) for i in i_abc]
            u_abc = [m(u, self.noise_voltage, 0.0) for u in u_abc]
            omega = m(omega, self.noise_speed, self.quantum_speed)
        i_alpha, i_beta = abc_to_alpha_beta(*i_abc)
        reference = None
        if self.speed_reference and self.method == ROBUST:  # the same sensor as the motor's speed, after it
            roller = self._measure(self.omega_roller, self.noise_speed, self.quantum_speed) \
                if self._sensor_model else self.omega_roller
            reference = (roller, self._r_speed)
        u_alpha, u_beta = abc_to_alpha_beta(*u_abc)
        if self.method == ROBUST:
            self._sample_robust(omega, i_alpha, i_beta, u_alpha, u_beta, fresh, reference)
            return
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
        self.mu0_std = math.sqrt(max(ekf.P.item(7, 7), 0.0))
        self.T_e_ref = self._command(est, omega)
        self.slip_detected = bool(abs(est.creepage) > self.creepage_opt)
        self.limit_reason = ADHESION_LIMIT if self.readhesion_active else NO_LIMIT

    def _sample_robust(self, omega, i_alpha, i_beta, u_alpha, u_beta, fresh, reference):
        decision = self._robust.sample(self.omega_ref, omega, i_alpha, i_beta, u_alpha, u_beta, fresh,
                                       self.readhesion_enabled, reference)
        est, limit = decision.estimates, decision.limit
        self.T_e_ref, self.T_e_est = decision.command, decision.torque
        self.creepage_est, self.creep_force_est = est.creepage, est.creep_force
        self.mu_est, self.mu0_est, self.mu0_std, self.omega_roller_est = est.mu, est.mu0, est.mu0_std, est.omega_roller
        self.inertia_est = est.inertia
        self.creepage_opt = limit.creepage_target
        self.T_e_limit = limit.negative if decision.command < 0 else limit.positive
        self.readhesion_active = decision.limited
        self.limit_reason = limit.reason
        self.slip_detected = bool(abs(est.creepage) > limit.creepage_target)

    def _command(self, est, omega):
        """Speed PI, saturated at the re-adhesion limit, then the torque PI (Fig. 9)."""
        speed = self._speed
        if not self.readhesion_enabled:
            return speed.sample(self.omega_ref, omega)
        T_limit, _, self.creepage_opt = self._limit.limit(est.mu, est.mu0, est.creepage,
                                                          est.creep_force)  # eq. 4-1, 4-2
        self.T_e_limit = min(T_limit, self.T_max)
        command = speed.sample(self.omega_ref, omega, limit=self.T_e_limit)  # command saturator
        self.readhesion_active = bool(abs(speed.unlimited) > self.T_e_limit)
        return self._trim.sample(command, est.T_e, self.T_e_limit)

    # ---- FMU state ------------------------------------------------------------------
    def _internal_state(self):
        last = self._last_inputs if self._last_inputs is not None else (math.nan,) * 7
        return [self._speed.integ, self._trim.integ, self._trim.last, self._clock.next_index,
                float(self._started_filter), *self._ekf.get_state(), *self._robust.get_state(), *last]

    def _internal_state_finite(self):
        return (math.isfinite(self._speed.integ + self._trim.integ + self._trim.last) and self._ekf.is_finite()
                and self._robust.is_finite())

    def _restore_internal_state(self, values):
        self._speed.integ, self._trim.integ, self._trim.last = values[0], values[1], values[2]
        self._clock.next_index = int(values[3])
        self._started_filter = bool(values[4])
        n = 5 + ExtendedKalmanFilter.STATE_SIZE
        self._ekf.set_state(values[5:n])
        self._robust.set_state(values[n:n + RobustController.STATE_SIZE])
        last = tuple(values[n + RobustController.STATE_SIZE:])
        self._last_inputs = None if math.isnan(last[0]) else last

    def _extra_state(self):
        version, internal, gauss_next = self._rng.getstate()
        return [version, list(internal), gauss_next, self._robust.extras()]

    def _restore_extra_state(self, value):
        version, internal, gauss_next, robust = value
        self._rng.setstate((version, tuple(internal), gauss_next))
        self._robust.restore_extras(robust)
