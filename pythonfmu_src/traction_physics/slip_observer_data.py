"""What the slip observer (``slip_observer``, the robust estimator) takes and gives: its
tuning, the noise and prior of the filter, and its estimates after a correction. Moved out of
``slip_observer`` whole (one concept a module); ``slip_observer`` imports both, so they are
still found there too. C twin: ``SlipObserverTuning`` and ``SlipEstimates`` in
native/traction_physics/slip_observer.h.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .parameters import ParameterError, param


@dataclass(frozen=True)
class SlipObserverTuning:
    """Noise and prior of the slip observer (docs/estimator.md has every value's reason).

    q_momentum [(rad/s)^2 per sample]: process noise of omega_c, the rigid body's model
    error (the torque estimate's noise); momentum_error [1]: a relative error of the
    gain besides the ``gain_variance`` the caller gives (rigid_body's);
    q_slip [(rad/s)^2 per sample]: process noise of the slip velocity;
    q_mu0 [1 per sample];
    r_speed [(rad/s)^2]: variance of the speed measurement;
    mu0_start, mu0_std: the friction assumed before any slip and its standard deviation,
    the prior the estimate relaxes to (mean and variance, an Ornstein-Uhlenbeck
    process) while the friction is unobservable, with the time constant
    mu0_relax_time [s], once the friction has been unobservable for mu0_hold [s] (so that
    the estimate a slip episode ended with stands while the wheel re-adheres and for a
    while after: rail conditions persist): while the contact is not saturated, or the
    wheel is not driven hard enough to saturate it (the torque's roller share asks for less than
    ``driven_share`` of mu0 F_N, or the torque is below idle_torque [N.m]). Then mu0
    is also not corrected (a consider state: its uncertainty counts, the innovation
    does not move it): a wheel that neither transmits its friction's force nor is
    driven to it tells nothing of the friction, and as it re-adheres a slip estimate
    that lags the re-adhesion would read as friction gone (or a slip estimated at
    near-zero friction and zero torque would be as consistent with the speed as
    adhesion, and stay);
    mu0_range: bounds of the estimate;
    saturation_eps: Polach's epsilon (eq. 2-9) above which the contact counts as
    saturated (3: 75 % of mu F_N), so that mu0 is observable and does not relax;
    innovation_gate: normalised innovation squared beyond which the model missed
    (9: three standard deviations);
    refit_std [1]: the least relative standard deviation a window refit of the friction
    keeps (its few samples, with noise, fix it less well than their curvature says).
    """

    q_momentum: float = 1e-8
    momentum_error: float = 0.0
    q_slip: float = param(1e-6, unit="rad2/s2",
                          description="Process noise variance of the slip velocity per sample [(rad/s)^2]")
    q_mu0: float = 1e-6
    r_speed: float = 1e-6
    mu0_start: float = 0.55
    mu0_std: float = 0.2
    mu0_range: tuple = (0.01, 1.0)
    mu0_relax_time: float = param(0.02, unit="s", description="Time constant of the friction estimate's return "
                                  "to mu0_start while the contact is not saturated")
    mu0_hold: float = 0.02
    idle_torque: float = 10.0
    driven_share: float = 0.5
    saturation_eps: float = 3.0
    innovation_gate: float = 9.0
    refit_std: float = 0.25

    def __post_init__(self):
        if not (math.isfinite(self.momentum_error) and self.momentum_error >= 0):
            raise ParameterError(f"SlipObserverTuning.momentum_error must be >= 0, got {self.momentum_error!r}")
        for name in ("q_momentum", "q_slip", "q_mu0", "r_speed", "mu0_std", "mu0_relax_time", "mu0_hold", "idle_torque",
                     "driven_share",
                     "saturation_eps", "innovation_gate", "refit_std"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(f"SlipObserverTuning.{name} must be > 0, got {value!r}")
        lo, hi = self.mu0_range
        if not 0 < lo < hi:
            raise ParameterError(f"SlipObserverTuning.mu0_range must satisfy 0 < low < high, "
                                 f"got {self.mu0_range!r}")
        if not lo <= self.mu0_start <= hi:
            raise ParameterError(f"SlipObserverTuning.mu0_start must lie in mu0_range, got {self.mu0_start!r}")


@dataclass(frozen=True)
class SlipEstimates:
    """What the observer knows after a correction (creepage and force by eq. 2-8 to 2-12)."""

    omega_motor: float  # [rad/s], filtered
    omega_roller: float  # [rad/s]
    creepage: float  # eq. 2-12 [1], negative while the wheel drives
    creep_force: float  # per wheel, positive accelerating the roller [N]
    mu: float  # eq. 2-10 [1]
    mu0: float  # [1]
    mu0_std: float  # standard deviation of mu0 [1]
    epsilon: float  # Polach's epsilon of eq. 2-9 at the estimate [1]: saturation
    inertia: float  # the rig's inertia at the motor, learnt (rigid_body) [kg m^2]
    V: float  # mean surface speed, eq. 2-11 [m/s]
