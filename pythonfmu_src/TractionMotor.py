"""Traction motor FMU: induction machine (eq. 2-4 to 2-7), indirect field-oriented
current control and an ideal inverter (paper ref. [12]).

Inputs T_e_ref and omega_motor are held over a communication step. The current
controller samples every ``sample_time`` (its own clock, independent of the
communication step); between samples the machine is advanced by the exact
zero-order-hold solution, so ``sample_time`` is also the internal step.
"""
import math

from pythonfmu import Boolean, Fmi2Slave

from fmu_support import FmuShell, SampleClock
from traction_physics import machine
from traction_physics.clarke import alpha_beta_to_abc
from traction_physics.foc import FieldOrientedControl
from traction_physics.parameters import FieldWeakeningParams, FocParams, MachineParams


class TractionMotor(FmuShell, Fmi2Slave):
    description = "Induction traction motor with indirect field-oriented current control (Zhao & Liang rig)"
    initial_inputs = ("omega_motor",)  # the start flux in field weakening
    internal_names = ("i_alpha", "i_beta", "psi_alpha", "psi_beta", "u_alpha", "u_beta",
                      "flux_angle", "flux_estimate", "current_integrator_d", "current_integrator_q",
                      "sample_index")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = self._declare
        d("T_e_ref", "input", "N.m", "Electromagnetic torque command T_e*", 0.0)
        d("omega_motor", "input", "rad/s", "Measured shaft speed of the motor", 0.0)
        for phase in "abc":
            d(f"i_{phase}", "output", "A", f"Stator current, phase {phase}", 0.0)
        for phase in "abc":
            d(f"u_{phase}", "output", "V", f"Stator voltage, phase {phase}, mean over the last communication "
              "step (as a drive's filtered voltage measurement)", 0.0)
        d("i_alpha", "output", "A", "Stator current, alpha axis (amplitude-invariant Clarke)", 0.0)
        d("i_beta", "output", "A", "Stator current, beta axis", 0.0)
        d("u_alpha", "output", "V", "Stator voltage, alpha axis, mean over the last communication step", 0.0)
        d("u_beta", "output", "V", "Stator voltage, beta axis, mean over the last communication step", 0.0)
        d("T_e", "output", "N.m", "Electromagnetic torque (eq. 3-12 with P = 3/2 n_p)", 0.0)
        d("T_e_mean", "output", "N.m", "Mean electromagnetic torque over the last communication step "
          "(for the rig's quadratic torque profile, docs/master-algorithm.md)", 0.0)
        d("T_e_start", "output", "N.m", "Electromagnetic torque at the start of the last communication step",
          0.0)
        d("psi_r", "output", "Wb", "True rotor flux magnitude", 0.0)
        d("psi_r_cmd", "output", "Wb", "Rotor flux command: psi_r_ref, lowered above base speed in field "
          "weakening", 0.0)
        d("T_e_max", "output", "N.m", "Largest positive torque the drive gives now (driving when running "
          "forwards): the current limit, in field weakening also the voltage at this speed", 0.0)
        self._declare_fields(MachineParams())
        self._declare_fields(FocParams())
        d("field_weakening", "parameter", "1", "Field weakening above base speed: flux command falling as "
          "1/speed, torque limited by the voltage (off: the paper's constant flux)", False, kind=Boolean)
        self._declare_fields(FieldWeakeningParams())
        d("magnetised", "parameter", "1", "Start with the rotor flux at psi_r* (else from zero flux)",
          True, kind=Boolean)

    def _start(self):
        params = self._from_fields(MachineParams)
        foc_params = self._from_fields(FocParams)
        self._k = machine.MachineCoefficients.of(params)
        weakening = self._from_fields(FieldWeakeningParams) if self.field_weakening else None
        self._foc = FieldOrientedControl(params, foc_params, weakening)
        self._clock = SampleClock(self._start_time, foc_params.sample_time)
        if self.magnetised:  # at the flux command of the start speed (psi_r_ref below base speed)
            psi = self._foc.flux_reference(self.omega_motor)
            self._foc.reset_magnetised(psi)
            self._x = [psi / params.L_m, 0.0, psi, 0.0]
        else:
            self._foc.reset_demagnetised()
            self._x = [0.0, 0.0, 0.0, 0.0]
        self._u = [0.0, 0.0]
        self._propagator_key = None
        self._update_outputs()
        self.T_e_mean = self.T_e_start = self.T_e
        self.u_alpha = self.u_beta = self.u_a = self.u_b = self.u_c = 0.0

    def _advance(self, t, h):
        t_end = t + h
        now = t
        self._impulse = 0.0
        self._volt_seconds = [0.0, 0.0]
        self.T_e_start = self.T_e
        while (instant := self._clock.next_due(t_end)) is not None:
            if instant > now:
                self._integrate(instant - now)
                now = instant
            self._u = list(self._foc.sample(self._x[0], self._x[1], self.omega_motor, self.T_e_ref))
            self._clock.advance()
        if t_end > now:
            self._integrate(t_end - now)
        self._update_outputs()
        self.T_e_mean = self._impulse / h
        self.u_alpha, self.u_beta = (v / h for v in self._volt_seconds)
        self.u_a, self.u_b, self.u_c = alpha_beta_to_abc(self.u_alpha, self.u_beta)

    def _integrate(self, dt):
        """Exact step of the machine in two halves (one propagator, one steady state: u is
        held), and the torque impulse over it by Simpson's rule (eq. 3-12 at both ends and
        the middle, as k_T Im(conj(psi) i))."""
        k = self._k
        half = self._propagator(k.pole_pairs * self.omega_motor, 0.5 * dt)
        u_alpha, u_beta = self._u
        i_ss, psi_ss = machine.steady_state(k, half, u_alpha, u_beta)
        i_alpha, i_beta, psi_alpha, psi_beta = self._x
        i0, psi0 = complex(i_alpha, i_beta), complex(psi_alpha, psi_beta)
        i1, psi1 = machine.relax(half, i_ss, psi_ss, i0, psi0)
        i2, psi2 = machine.relax(half, i_ss, psi_ss, i1, psi1)
        self._x = [i2.real, i2.imag, psi2.real, psi2.imag]
        torques = (psi0.conjugate() * i0).imag + 4.0 * (psi1.conjugate() * i1).imag + (psi2.conjugate() * i2).imag
        self._impulse += dt / 6.0 * k.k_T * torques
        self._volt_seconds[0] += dt * u_alpha
        self._volt_seconds[1] += dt * u_beta

    def _propagator(self, omega_r, h):
        """machine.zoh_propagator, computed again only when omega_r or h changes (the speed
        is held over a communication step, so every half sample in it shares one)."""
        if self._propagator_key != (omega_r, h):
            self._propagator_key = (omega_r, h)
            self._propagator_value = machine.zoh_propagator(self._k, omega_r, h)
        return self._propagator_value

    def _update_outputs(self):
        i_alpha, i_beta, psi_alpha, psi_beta = self._x
        self.i_alpha, self.i_beta = i_alpha, i_beta
        self.i_a, self.i_b, self.i_c = alpha_beta_to_abc(i_alpha, i_beta)
        self.T_e = machine.torque(self._k, i_alpha, i_beta, psi_alpha, psi_beta)
        self.psi_r = math.hypot(psi_alpha, psi_beta)
        self.psi_r_cmd = self._foc.flux_reference(self.omega_motor)
        self.T_e_max = self._foc.torque_limit(self.omega_motor)

    def _internal_state(self):
        return [*self._x, *self._u, *self._foc.get_state(), self._clock.next_index]

    def _restore_internal_state(self, values):
        self._x = list(values[0:4])
        self._u = list(values[4:6])
        self._foc.set_state(values[6:10])
        self._clock.next_index = int(values[10])
