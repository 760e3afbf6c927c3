"""The robust re-adhesion controller, one sample at a time (docs/estimator.md).

The paper's structure (Fig. 8, 9): the speed PI's torque command T_e* passes a
command saturator whose limits come from the estimates. What is new is where the
estimates come from and what the limit reads:

1. torque: the rotor flux by the current model (``flux_observer``), T_e by eq. 3-12;
2. the rig as a rigid body, its inertia and the torque's timing learnt from what
   cannot be a slip (``rigid_body``);
3. slip, creepage, creep force, friction: the momentum-coordinate EKF
   (``slip_observer``) on that rigid body;
4. the limit: eq. 4-1 and 4-2 at a creepage target read off the creep curve at the
   current speed, less a creepage feedback past it (``adhesion_limit``).

A sample whose inputs are exactly those of the previous sample is a repeat, not a
measurement: the host did not step the plant between the two (a controller sampling
faster than the plant steps). The estimator then waits; its next prediction spans
the time since its last fresh measurement. The speed loop samples every time.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .adhesion_limit import ADHESION_LIMIT, NO_LIMIT, AdhesionLimit, AdhesionLimitParams, Limit
from .flux_observer import FluxObserver, TorqueScale
from .parameters import ContactParams, MachineParams, RigParams, SpeedLoopParams
from .rigid_body import RigidBodyModel, RigidBodyTuning
from .slip_observer import SlipEstimates, SlipObserver, SlipObserverTuning
from .speed_control import SpeedController


@dataclass(frozen=True)
class Decision:
    """One sample's command and why."""

    command: float  # T_e* to the drive [N.m]
    torque: float  # estimated T_e, eq. 3-12 [N.m]
    estimates: SlipEstimates
    limit: Limit
    limited: bool  # the limit cut the speed loop's command


#: the estimated creepage below which the wheel counts as settled for the rigid body's learning
SETTLED_CREEPAGE = 0.003


class RobustController:
    """Speed PI, flux and slip observers, and the adhesion limit, for one drive."""

    def __init__(self, machine: MachineParams, rig: RigParams, contact: ContactParams,
                 speed: SpeedLoopParams, tuning: SlipObserverTuning, limit: AdhesionLimitParams,
                 rigid: RigidBodyTuning | None = None):
        self.speed = SpeedController(speed)
        self.flux = FluxObserver(machine)
        self.scale = TorqueScale()
        self.rigid = RigidBodyModel(rig.J_total, rigid or RigidBodyTuning(speed_variance=tuning.r_speed))
        self.observer = SlipObserver(rig, contact, speed.sample_time, tuning)
        self.limiter = AdhesionLimit(rig, contact, limit, speed.sample_time)
        self.T_max = speed.T_max
        self.h = speed.sample_time
        self.started = False
        self.waited = 0.0  # time since the last fresh measurement [s]
        self.limited = False  # the last command was held by the adhesion limit
        self.last_omega = 0.0  # the speed at the last fresh measurement

    def start(self, i_alpha: float, i_beta: float, omega_motor: float) -> None:
        self.flux.start(i_alpha, i_beta)
        self.rigid.start(self.flux.torque(i_alpha, i_beta))
        self.observer.reset(omega_motor)
        self.last_omega = omega_motor
        self.started = True
        self.waited = 0.0

    def sample(self, omega_ref: float, omega_motor: float, i_alpha: float, i_beta: float,
               u_alpha: float, u_beta: float, fresh: bool, enabled: bool,
               reference: tuple[float, float] | None = None) -> Decision:
        """One sample. ``fresh``: the inputs are a new measurement (not a repeat); the
        voltage is the mean over the interval since the last one, as far as the host says;
        ``reference``: a measured roller (vehicle) speed [rad/s] and its variance, if the drive
        has a speed reference (``SlipObserver.update_reference``)."""
        self.waited += self.h
        if not self.started:
            self.start(i_alpha, i_beta, omega_motor)
        elif fresh:
            self.flux.step(i_alpha, i_beta, omega_motor, self.waited)
            torque = self.flux.torque(i_alpha, i_beta) / self.scale.value
            interval_torque = self.flux.interval_torque(u_alpha, u_beta, self.last_omega, self.waited) \
                / self.scale.value
            self.last_omega = omega_motor
            gain = self.rigid.gain(torque, self.waited, interval_torque)
            self.observer.J = self.rigid.J
            gain_variance = self.rigid.gain_variance()
            if reference is not None:  # the momentum speed is measured: it may follow an inertia the
                spread = self.rigid.tuning.inertia_sigma * gain  # model has wrong, learnt or not
                gain_variance = max(gain_variance, spread * spread)
            self.observer.predict(gain, self.waited, gain_variance, torque)  # eq. 3-5, 3-6
            self.observer.update(omega_motor)  # eq. 3-7 to 3-9
            if reference is not None:
                self.observer.update_reference(*reference)
            settled = abs(self.observer.estimates().creepage) < SETTLED_CREEPAGE and not self.observer.refitted
            self.rigid.observe(omega_motor, settled, self.waited)
            self.waited = 0.0
        torque = self.flux.torque(i_alpha, i_beta) / self.scale.value
        est = self.observer.estimates()
        slip = self.observer.x[1]
        saturated = est.epsilon >= self.observer.tuning.saturation_eps or self.observer.refitted
        limit = self.limiter.limit(est.creepage, slip, est.V, est.mu0, saturated, self.limited, est.omega_motor,
                                   est.inertia, torque, self.T_max)
        if not enabled:  # plain field-oriented control: the estimates run, nothing limits
            command = self.speed.sample(omega_ref, omega_motor)
            return Decision(command, torque, est, _unlimited(limit, self.T_max), False)
        command = self.speed.sample(omega_ref, omega_motor, limit=(limit.negative, limit.positive))
        self.limited = command != self.speed.unlimited
        if fresh:  # the learnt inertia is in the scale's torque units: it moves with it
            # held at the adhesion limit only: at the drive's own limit the machine may
            # give less than the command (its voltage at speed), which is not a scale
            held = self.limited and limit.reason == ADHESION_LIMIT
            self.rigid.rescale(self.scale.observe(torque * self.scale.value, command, held))
        return Decision(command, torque, est, limit if self.limited else _unlimited(limit), self.limited)

    def get_state(self) -> list[float]:
        memory = self.limiter.memory if math.isfinite(self.limiter.memory) else -1.0  # -1: no memory
        return [self.speed.integ, float(self.started), self.waited, float(self.limited), memory, self.last_omega,
                self.scale.value,
                *self.flux.get_state(), *self.rigid.get_state(), *self.observer.get_state()]

    def set_state(self, values) -> None:
        self.speed.integ, self.started, self.waited = values[0], bool(values[1]), values[2]
        self.limited, self.limiter.memory = bool(values[3]), (values[4] if values[4] >= 0 else math.inf)
        self.last_omega, self.scale.value = values[5], values[6]
        self.flux.set_state(values[7:11])
        n = 11 + RigidBodyModel.STATE_SIZE
        self.rigid.set_state(values[11:n])
        self.observer.set_state(values[n:])

    STATE_SIZE = 11 + RigidBodyModel.STATE_SIZE + SlipObserver.STATE_SIZE

    def extras(self) -> dict:
        """The state that is not a list of floats (JSON-able): windows, spells, histories."""
        return {"observer": self.observer.extras(), "rigid": self.rigid.extras(), "scale": self.scale.extras()}

    def restore_extras(self, extras: dict) -> None:
        self.observer.restore_extras(extras["observer"])
        self.rigid.restore_extras(extras["rigid"])
        self.scale.restore_extras(extras["scale"])

    def is_finite(self) -> bool:
        return math.isfinite(self.speed.integ + self.waited + sum(self.flux.get_state())) and \
            self.observer.is_finite()


def _unlimited(limit: Limit, T_max: float | None = None) -> Limit:
    """The limit as it stands, reported as not limiting (with ``T_max``: none at all)."""
    if T_max is None:
        return Limit(limit.positive, limit.negative, limit.creepage_target, limit.adhesion_torque, NO_LIMIT)
    return Limit(T_max, T_max, limit.creepage_target, limit.adhesion_torque, NO_LIMIT)
