"""Oracle controller FMU: the reference a re-adhesion controller is judged against
(docs/robustness.md, "The oracle"; traction_physics.oracle).

It has the re-adhesion controller's interface (the speed command, the measured speed,
currents and voltages in; the torque command out) plus what no controller measures: the
rig's true creepage ``creepage`` and traction coefficient ``mu`` (connect the rig's outputs
of those names). Every ``sample_time`` it runs the controller's speed PI (gains from
``speed_bandwidth`` on the rig's true inertia, as the controller derives them on its
model's), saturated at the oracle's limit: no limit until the contact it sees ``lag``
samples late saturates under a command beyond the creep curve's peak, then a cut to 0 N.m
until the wheel is back at the creepage the rail carries its load at, then what the rail
carries. Its rig parameters are the rig's (same names, same defaults): it knows the plant.
The currents and voltages are not read.
"""
from pythonfmu import Boolean, Fmi2Slave, Integer

from fmu_support import FmuShell, SampleClock
from traction_physics.adhesion_limit import DRIVE_LIMIT
from traction_physics.oracle import DRY_RAIL, NO_LIMIT, Oracle, OracleParams
from traction_physics.parameters import SPEED_LOOP_BANDWIDTH, ContactParams, RigParams, SpeedLoopParams, speed_loop
from traction_physics.speed_control import SpeedController

_S = SpeedLoopParams()


class OracleController(FmuShell, Fmi2Slave):
    description = "Oracle re-adhesion controller: sees the rig's true creepage a loop delay late (the bound)"
    internal_names = ("speed_integrator", "sample_index") + tuple(
        f"oracle_{k}" for k in range(Oracle.STATE_SIZE))

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = self._declare
        d("omega_ref", "input", "rad/s", "Motor speed command omega_motor*", 0.0)
        d("omega_motor", "input", "rad/s", "Measured motor shaft speed", 0.0)
        for phase in "abc":
            d(f"i_{phase}", "input", "A", f"Measured stator current, phase {phase} (not read)", 0.0)
        for phase in "abc":
            d(f"u_{phase}", "input", "V", f"Measured stator voltage, phase {phase} (not read)", 0.0)
        d("omega_roller", "input", "rad/s", "Measured roller speed (not read)", 0.0)
        d("creepage", "input", "1", "The rig's true creepage (eq. 2-12): what no controller measures", 0.0)
        d("mu", "input", "1", "The rig's true traction coefficient (eq. 2-10): what no controller measures", 0.55)
        d("T_e_ref", "output", "N.m", "Torque command T_e* to the motor drive", 0.0)
        d("T_e_limit", "output", "N.m", "The oracle's limit on the command's magnitude", _S.T_max)
        d("creepage_seen", "output", "1", "The true creepage the oracle acts on (lag samples old)", 0.0)
        d("mu0_est", "output", "1", "The friction the rail has shown the oracle: the true traction coefficient "
          "when the contact it saw last saturated (a dry rail's before)", DRY_RAIL)
        d("readhesion_active", "output", "1", "True while the oracle's limit holds the speed loop's command",
          False, kind=Boolean)
        d("slip_detected", "output", "1", "True while the oracle cuts the command", False, kind=Boolean)
        d("limit_reason", "output", "1", "What limits the torque command: 0 nothing, 1 the drive's T_max, "
          "2 the oracle's cut, 3 what the rail carries", 0, kind=Integer)
        d("readhesion_enabled", "parameter", "1", "The oracle's limit on; off gives plain field-oriented control",
          True, kind=Boolean)
        self._declare_fields(OracleParams())
        d("speed_bandwidth", "parameter", "rad/s", "Speed-loop bandwidth the PI gains are derived from when "
          "K_p and K_i are 0; at most 0.19/sample_time", SPEED_LOOP_BANDWIDTH)
        d("K_p", "parameter", "N.m.s/rad", "Speed PI proportional gain (0: from speed_bandwidth)", 0.0)
        d("K_i", "parameter", "N.m/rad", "Speed PI integral gain (0: from speed_bandwidth)", 0.0)
        d("T_max", "parameter", "N.m", "Torque command limit of the drive", _S.T_max)
        d("sample_time", "parameter", "s", "Sample time of the speed loop and the oracle", _S.sample_time)
        self._declare_fields(RigParams())
        self._declare_fields(ContactParams(), ("G", "a", "b", "C11"), prefix="contact_")

    def _start(self):
        rig = self._from_fields(RigParams)
        contact = self._from_fields(ContactParams, prefix="contact_")
        speed = speed_loop(self.sample_time, self.T_max, rig.J_total, self.speed_bandwidth, self.K_p, self.K_i)
        self._speed = SpeedController(speed)
        self._oracle = Oracle(rig, contact, self._from_fields(OracleParams))
        self._clock = SampleClock(self._start_time, speed.sample_time)
        self.T_e_limit = speed.T_max

    def _advance(self, t, h):
        t_end = t + h
        while self._clock.next_due(t_end) is not None:
            self._sample()
            self._clock.advance()

    def _sample(self):
        if not self.readhesion_enabled:
            self.T_e_ref = self._speed.sample(self.omega_ref, self.omega_motor)
            return
        limit = self._oracle.sample(self.creepage, self.mu, self.T_e_ref)  # (T_e_ref: the last command)
        oracle_limits = limit.torque < self.T_max
        self.T_e_limit = limit.torque if oracle_limits else self.T_max
        self.T_e_ref = self._speed.sample(self.omega_ref, self.omega_motor, limit=self.T_e_limit)
        held = abs(self._speed.unlimited) > self.T_e_limit
        self.creepage_seen = limit.creepage_seen
        self.mu0_est = self._oracle.friction
        self.readhesion_active = held and oracle_limits
        self.slip_detected = self._oracle.cutting
        self.limit_reason = limit.reason if oracle_limits else (DRIVE_LIMIT if held else NO_LIMIT)

    # ---- FMU state ------------------------------------------------------------------
    def _internal_state(self):
        return [self._speed.integ, self._clock.next_index, *self._oracle.get_state()]

    def _restore_internal_state(self, values):
        self._speed.integ, self._clock.next_index = values[0], int(values[1])
        self._oracle.set_state(values[2:])
