"""Roller rig FMU: wheelset-roller mechanics (eq. 2-1 to 2-3, consistent torque
balance) and Polach creep force (eq. 2-8 to 2-12); optionally the rig as a train, the
roller loaded with a vehicle's mass and running resistance (``LoadParams``).

The friction inputs are held over a communication step, which is cut into equal
internal steps of at most ``step_size``; each is integrated by the L-stable rig
integrator (docs/numerics.md), stable for the stiff creep mode at any speed.

The torque over a step is either T_e held (``torque_profile`` 0, for any host),
or the quadratic through the motor's T_e_start, T_e_mean and T_e (``torque_profile``
1): it delivers the motor's impulse exactly and resolves a torque rise inside a
step (docs/master-algorithm.md).
"""
import math

from pythonfmu import Fmi2Slave, Integer

from fmu_support import FmuShell
from traction_physics.mechanics import RigIntegrator, outputs
from traction_physics.parameters import ContactParams, LoadParams, PolachCondition, RigParams
from traction_physics.polach import TABLE1

#: Internal step [s], chosen by accuracy against the reference (docs/numerics.md):
#: at 5e-5 s the creep force is within 2 % of mu0 F_N even where the wheel re-adheres.
DEFAULT_STEP_SIZE = 5e-5


class RollerRig(FmuShell, Fmi2Slave):
    description = "Single wheelset on a roller rig with Polach creep forces (Zhao & Liang rig)"
    internal_names = ("omega_motor", "omega_roller")
    initial_inputs = ("mu0", "k_A", "k_S", "A", "B")  # the creep force at the start state

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = self._declare
        d("T_e", "input", "N.m", "Electromagnetic torque of the traction motor (at the end of its step)", 0.0)
        d("T_e_mean", "input", "N.m", "Mean motor torque over the step (torque_profile 1)", 0.0)
        d("T_e_start", "input", "N.m", "Motor torque at the start of the step (torque_profile 1)", 0.0)
        self._declare_fields(TABLE1["dry"], ("mu0", "k_A", "k_S", "A", "B"), causality="input")
        d("omega_motor", "output", "rad/s", "Motor shaft speed", 0.0)
        d("omega_wheel", "output", "rad/s", "Wheelset speed, omega_motor / i (eq. 2-2)", 0.0)
        d("omega_roller", "output", "rad/s", "Roller speed", 0.0)
        d("v_wheel", "output", "m/s", "Wheel surface speed R_wheel omega_wheel", 0.0)
        d("v_roller", "output", "m/s", "Roller surface speed R_roller omega_roller", 0.0)
        d("V", "output", "m/s", "Mean forward speed (eq. 2-11)", 0.0)
        d("creepage", "output", "1", "Longitudinal creepage, negative while the wheel drives (eq. 2-12)", 0.0)
        d("creep_force", "output", "N", "Creep force per wheel, positive accelerating the roller (eq. 2-8)", 0.0)
        d("mu", "output", "1", "Traction coefficient (eq. 2-10)", 0.0)
        d("adhesion", "output", "1", "Used adhesion creep_force / F_N", 0.0)
        d("resistance", "output", "N", "Running resistance of the emulated vehicle at v_roller (Davis form)", 0.0)
        self._declare_fields(RigParams())
        self._declare_fields(LoadParams())
        self._declare_fields(ContactParams(), prefix="contact_")  # (A, B are the Polach inputs: no a, b beside them)
        d("omega_motor_start", "parameter", "rad/s", "Motor speed at the start; the roller starts without slip",
          2.0 * math.pi)
        d("torque_profile", "parameter", "1", "Torque over a step: 0 hold T_e; 1 quadratic through "
          "T_e_start, T_e_mean, T_e", 0, kind=Integer)
        d("step_size", "parameter", "s", "Largest internal integration step (docs/numerics.md)",
          DEFAULT_STEP_SIZE)

    def _start(self):
        self._rig = self._from_fields(RigParams)
        self._contact = self._from_fields(ContactParams, prefix="contact_")
        if not (self.step_size > 0 and math.isfinite(self.step_size)):
            raise ValueError(f"parameter step_size must be > 0 s, got {self.step_size!r}")
        if self.torque_profile not in (0, 1):
            raise ValueError(f"parameter torque_profile must be 0 or 1, got {self.torque_profile!r}")
        self._load = self._from_fields(LoadParams)
        self._integrator = RigIntegrator(self._rig, self._contact, load=self._load)
        self._friction_inputs = None
        ratio = self._rig.R_wheel / (self._rig.gear_ratio * self._rig.R_roller)  # no slip at the start
        self._w = [self.omega_motor_start, self.omega_motor_start * ratio]
        self._update_outputs()

    def _condition(self) -> PolachCondition:
        """The Polach condition of the current inputs, rebuilt (and checked) only on change."""
        inputs = (self.mu0, self.A, self.B, self.k_A, self.k_S)
        if inputs != self._friction_inputs:
            self._cond = PolachCondition(*inputs)
            self._friction_inputs = inputs
        return self._cond

    def _advance(self, t, h):
        cond = self._condition()
        n = max(1, math.ceil(h / self.step_size - 1e-9))
        dt = h / n
        T0, b1, c = self._torque_polynomial(h)
        w_m, w_r = self._w
        integrator = self._integrator
        near = self._contact_state if self._contact_cond is cond else None  # at this state, if still valid
        for k in range(n):
            s = k * dt  # the polynomial re-expanded about this internal step's start
            w_m, w_r = integrator.step(cond, T0 + s * (b1 + s * c), w_m, w_r, dt, t + s, b1 + 2.0 * c * s, c,
                                       near=near)
            near = integrator.last
        self._w = [w_m, w_r]
        self._update_outputs()

    def _torque_polynomial(self, h):
        """(T0, b1, c) of the torque T(s) = T0 + b1 s + c s^2 over the step: T_e held, or the
        quadratic with T(0) = T_e_start, T(h) = T_e and mean T_e_mean."""
        if self.torque_profile == 0:
            return self.T_e, 0.0, 0.0
        T0, T1, mean = self.T_e_start, self.T_e, self.T_e_mean
        c = 3.0 * (T0 + T1 - 2.0 * mean) / (h * h)
        return T0, (T1 - T0) / h - c * h, c

    def _update_outputs(self):
        cond = self._condition()
        # the contact state here: the creep force output, and the next step's first linearisation
        self._contact_state, self._contact_cond = self._integrator.contact_state(cond, *self._w), cond
        r = outputs(self._rig, self._contact, cond, *self._w, force=self._contact_state.F)
        self.omega_motor, self.omega_wheel, self.omega_roller = r.omega_motor, r.omega_wheel, r.omega_roller
        self.v_wheel, self.v_roller, self.V = r.v_wheel, r.v_roller, r.V
        self.creepage, self.creep_force, self.mu, self.adhesion = r.creepage, r.creep_force, r.mu, r.adhesion
        self.resistance = self._load.resistance(r.v_roller)

    def _internal_state(self):
        return list(self._w)

    def _restore_internal_state(self, values):
        self._w = list(values)
        self._friction_inputs = None
        self._update_outputs()  # the same outputs, and the contact state the next step starts from
