"""Physical parameters of the rig, the traction motor and their controllers.

Every value the paper (Zhao & Liang, section 3.2) gives is used as given; every
value it leaves out is chosen here and justified in ``docs/parameters.md``.
The dataclasses are frozen: a parameter set is a value, not a mutable object.
Derived quantities are properties, so they can never disagree with the inputs.

All units are SI: H, ohm, m, kg.m^2, N, Pa, rad/s, s, V, A.

A field an FMU exposes carries its FMU unit and description (``param``): the FMU
shells declare their parameters from these fields (fmu_support, docs/fmus.md).
"""
from __future__ import annotations

import math
from dataclasses import MISSING, dataclass, field, fields

from .elementary import square


class ParameterError(ValueError):
    """A parameter has a value that makes no physical sense."""


def param(default=MISSING, *, unit: str, description: str, short: str | None = None):
    """A dataclass field with the unit and description an FMU declares it with.

    ``short``: the noun phrase an FMU uses after a prefix of its own (the controller's
    "Estimator's model: wheel radius"); by default ``description`` with a lower-case
    first letter.
    """
    metadata = {"unit": unit, "description": description}
    if short is not None:
        metadata["short"] = short
    return field(default=default, metadata=metadata)


def _check(obj, name: str, ok: bool, expected: str) -> None:
    if not ok:
        value = getattr(obj, name)
        raise ParameterError(
            f"{type(obj).__name__}.{name} must be {expected}, got {value!r}"
        )


def _check_finite(obj) -> None:
    for f in fields(obj):
        value = getattr(obj, f.name)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ParameterError(
                f"{type(obj).__name__}.{f.name} must be a number, got {value!r}"
            )
        _check(obj, f.name, math.isfinite(value), "finite")


def _check_positive(obj, *names: str) -> None:
    for name in names:
        _check(obj, name, getattr(obj, name) > 0, "> 0")


@dataclass(frozen=True)
class MachineParams:
    """Induction machine, T-equivalent circuit referred to the stator (paper 3.2).

    L_m, L_s, L_r [H]: magnetising, stator and rotor inductances.
    R_s, R_r [ohm]: stator and rotor resistances.
    pole_pairs [1]: the paper's n_p is not given; two pole pairs (docs).
    """

    L_m: float = param(0.361, unit="H", description="Magnetising inductance")
    L_s: float = param(0.362, unit="H", description="Stator inductance")
    L_r: float = param(0.362, unit="H", description="Rotor inductance")
    R_s: float = param(3.2, unit="Ohm", description="Stator resistance")
    R_r: float = param(2.2, unit="Ohm", description="Rotor resistance")
    pole_pairs: int = param(2, unit="1", description="Number of pole pairs n_p", short="pole pairs")

    def __post_init__(self):
        _check_finite(self)
        _check_positive(self, "L_m", "L_s", "L_r", "R_s", "R_r", "pole_pairs")
        _check(self, "pole_pairs", float(self.pole_pairs).is_integer(), "an integer")
        _check(self, "L_m", self.L_m < min(self.L_s, self.L_r),
               "smaller than L_s and L_r (positive leakage)")

    @property
    def sigma(self) -> float:
        """Leakage factor sigma = 1 - L_m^2 / (L_s L_r) (below eq. 2-7)."""
        return 1.0 - square(self.L_m) / (self.L_s * self.L_r)

    @property
    def tau_r(self) -> float:
        """Rotor time constant t_r = L_r / R_r [s] (below eq. 2-7)."""
        return self.L_r / self.R_r

    @property
    def R_sigma(self) -> float:
        """Total resistance seen by the stator current, R_s + R_r (L_m/L_r)^2 [ohm]."""
        return self.R_s + self.R_r * square(self.L_m / self.L_r)

    @property
    def torque_constant(self) -> float:
        """k_T in T_e = k_T (psi_alpha i_beta - psi_beta i_alpha), 3/2 n_p L_m / L_r [N.m/(Wb.A)]."""
        return 1.5 * self.pole_pairs * self.L_m / self.L_r


@dataclass(frozen=True)
class RigParams:
    """Wheelset-roller rig mechanics (paper 3.2, Fig. 1).

    R_wheel, R_roller [m]; gear_ratio i [1] (omega_wheel = omega_motor / i);
    J_motor, J_wheel, J_roller [kg.m^2] (J_wheel: the whole wheelset, J_roller:
    both rollers); F_N [N] normal force on each wheel.
    """

    R_wheel: float = param(0.1, unit="m", description="Wheel radius")
    R_roller: float = param(0.2, unit="m", description="Roller radius")
    gear_ratio: float = param(3.0, unit="1", description="Gear ratio i, omega_wheel = omega_motor / i",
                              short="gear ratio")
    J_motor: float = param(0.015, unit="kg.m2", description="Motor rotor inertia", short="motor inertia")
    J_wheel: float = param(0.895, unit="kg.m2", description="Wheelset inertia")
    J_roller: float = param(0.895, unit="kg.m2", description="Inertia of both rollers", short="roller inertia")
    F_N: float = param(5000.0, unit="N", description="Normal force per wheel")

    def __post_init__(self):
        _check_finite(self)
        _check_positive(self, *(f.name for f in fields(self)))

    @property
    def J_eqv(self) -> float:
        """Inertia at the motor shaft, J_motor + J_wheel / i^2 (below eq. 2-3)."""
        return self.J_motor + self.J_wheel / square(self.gear_ratio)

    @property
    def J_total(self) -> float:
        """Inertia of the whole rig at the motor shaft when nothing slips."""
        ratio = self.R_wheel / (self.gear_ratio * self.R_roller)
        return self.J_eqv + self.J_roller * square(ratio)

    @property
    def M_wheel(self) -> float:
        """Wheelset side inertia referred to the wheel surface, i^2 J_eqv / R_wheel^2 [kg]."""
        return square(self.gear_ratio) * self.J_eqv / square(self.R_wheel)

    @property
    def M_roller(self) -> float:
        """Roller inertia referred to its surface, J_roller / R_roller^2 [kg]."""
        return self.J_roller / square(self.R_roller)


#: [m/s] below this speed the Davis constant A grows linearly from 0 (``LoadParams.resistance``)
REST_SPEED = 0.01


@dataclass(frozen=True)
class LoadParams:
    """The roller rig as a train: what the roller's load motor emulates (docs/physics.md).

    vehicle_mass [kg]: the vehicle mass one wheelset carries, as an inertia at the
    roller surface (J_roller + vehicle_mass R_roller^2 at the roller); the running
    resistance of that mass in Davis form, F_res = resistance_A + resistance_B v +
    resistance_C v^2 [N] at the roller surface speed v, against the motion. All 0 (the
    default): the paper's rig, a roller with its own inertia only.
    """

    vehicle_mass: float = param(0.0, unit="kg", description="Vehicle mass carried by the wheelset, emulated "
                                "at the roller (0: the paper's bare roller)")
    resistance_A: float = param(0.0, unit="N", description="Running resistance, Davis A (constant)")
    resistance_B: float = param(0.0, unit="N.s/m", description="Running resistance, Davis B (per speed)")
    resistance_C: float = param(0.0, unit="N.s2/m2", description="Running resistance, Davis C (per speed "
                                "squared: air)")

    def __post_init__(self):
        _check_finite(self)
        for f in fields(self):
            _check(self, f.name, getattr(self, f.name) >= 0.0, ">= 0")

    def resistance(self, v: float) -> float:
        """Davis running resistance at the roller surface speed v [m/s]: A + B |v| + C v^2
        against the motion [N]; 0 at rest, its constant A reached linearly over the first
        ``REST_SPEED`` (a vehicle at rest has no rolling resistance to overcome until it moves,
        and a sign that flipped with the speed's last bits at rest would chatter)."""
        if v == 0.0:
            return 0.0
        speed = abs(v)
        rolling = self.resistance_A if speed >= REST_SPEED else self.resistance_A * (speed / REST_SPEED)
        magnitude = rolling + speed * (self.resistance_B + speed * self.resistance_C)
        return magnitude if v > 0.0 else -magnitude


@dataclass(frozen=True)
class ContactParams:
    """Elastic contact of wheel on roller (eq. 2-9; values not in the paper, see docs).

    G [Pa] shear modulus; a, b [m] semi-axes of the contact ellipse;
    C11 [1] Kalker's longitudinal coefficient; creep_speed_floor [m/s] the
    speed below which the creepage denominator is held (standstill regularisation).
    """

    G: float = param(8.08e10, unit="Pa", description="Shear modulus of wheel and roller", short="shear modulus")
    a: float = param(1.3e-3, unit="m", description="Contact ellipse semi-axis, rolling direction",
                     short="contact semi-axis a")
    b: float = param(1.2e-3, unit="m", description="Contact ellipse semi-axis, lateral",
                     short="contact semi-axis b")
    C11: float = param(4.37, unit="1", description="Kalker's longitudinal creepage coefficient",
                       short="Kalker coefficient C11")
    creep_speed_floor: float = param(0.01, unit="m/s", description="Creepage denominator floor (standstill)")

    def __post_init__(self):
        _check_finite(self)
        _check_positive(self, *(f.name for f in fields(self)))

    @property
    def stiffness(self) -> float:
        """k_c = G pi a b C11 / 4 [N], so that eq. 2-9 reads epsilon = k_c gamma / (F_N mu)."""
        return self.G * math.pi * self.a * self.b * self.C11 / 4.0


@dataclass(frozen=True)
class PolachCondition:
    """One friction condition of Polach's model in his own notation (Wear 2005).

    mu = mu0 ((1 - A) exp(-B w) + A), w the slip velocity [m/s] (eq. 2-10);
    k_A, k_S reduction factors in the adhesion and slip areas (eq. 2-8).
    """

    mu0: float = param(unit="1", description="Friction coefficient mu0 (eq. 2-10)")
    A: float = param(unit="1", description="Polach A = mu_inf / mu0 (eq. 2-10, Polach's notation)")
    B: float = param(unit="s/m", description="Polach B, decay of mu with slip velocity (eq. 2-10)")
    k_A: float = param(1.0, unit="1", description="Polach reduction factor in the adhesion area (eq. 2-8)")
    k_S: float = param(0.4, unit="1", description="Polach reduction factor in the slip area (eq. 2-8)")

    def __post_init__(self):
        _check_finite(self)
        _check_positive(self, "mu0", "k_S")
        _check(self, "A", 0.0 <= self.A <= 1.0, "between 0 and 1 (mu_inf / mu0)")
        _check(self, "B", self.B >= 0.0, ">= 0 s/m")
        _check(self, "k_A", self.k_S <= self.k_A <= 1.0, "between k_S and 1 (k_S <= k_A <= 1)")


@dataclass(frozen=True)
class FocParams:
    """Indirect field-oriented current control and inverter (paper ref. [12]).

    psi_r_ref [Wb] rotor flux command; current_bandwidth [rad/s] closed-loop
    bandwidth of the synchronous-frame PI current regulators; sample_time [s]
    of the current controller; U_max [V] inverter voltage limit (peak phase);
    I_max [A] stator current limit (peak phase).
    """

    psi_r_ref: float = param(5.0, unit="Wb", description="Rotor flux command psi_r*")
    current_bandwidth: float = param(2 * math.pi * 1500.0, unit="rad/s",
                                     description="Closed-loop bandwidth of the current regulators")
    sample_time: float = param(5e-5, unit="s", description="Current-control sample time, also the internal step")
    U_max: float = param(750.0 / math.sqrt(3.0), unit="V", description="Inverter voltage limit (peak phase)")
    I_max: float = param(80.0, unit="A", description="Stator current limit (peak phase)")

    def __post_init__(self):
        _check_finite(self)
        _check_positive(self, *(f.name for f in fields(self)))


@dataclass(frozen=True)
class FieldWeakeningParams:
    """Field weakening above base speed (docs/physics.md, "The drive at speed").

    flux_voltage_share [1]: above base speed the rotor flux command falls as 1/omega so
    that the no-load stator voltage omega_r (L_s / L_m) psi_r* is this share of U_max
    (Bose 2002, 8.3: flux programmed inversely with speed); base speed is where that
    flux reaches psi_r*. voltage_margin [1]: the torque limit keeps the steady-state
    stator voltage at full torque within this share of U_max, leaving the rest to the
    current regulators' dynamics.
    """

    flux_voltage_share: float = param(0.5, unit="1", description="Field weakening: no-load stator voltage "
                                      "above base speed, share of U_max")
    voltage_margin: float = param(0.95, unit="1", description="Field weakening: steady-state stator voltage "
                                  "at the torque limit, share of U_max")

    def __post_init__(self):
        _check_finite(self)
        for name in ("flux_voltage_share", "voltage_margin"):
            _check(self, name, 0.0 < getattr(self, name) <= 1.0, "in (0, 1]")
        _check(self, "voltage_margin", self.voltage_margin > self.flux_voltage_share,
               "above flux_voltage_share (the flux alone takes that share of U_max above base speed: "
               "no voltage would be left for torque)")


def speed_pi_gains(bandwidth: float, inertia: float) -> tuple[float, float]:
    """PI gains (K_p, K_i) for a speed loop of bandwidth alpha [rad/s] on inertia J.

    K_p = alpha J puts the loop crossover at alpha; the integral zero
    K_i / K_p = alpha / 3 sits close below it, which gives the step overshoot
    of a stiff, plain speed loop (docs/parameters.md).
    """
    if not (bandwidth > 0 and inertia > 0):
        raise ParameterError(
            f"speed_pi_gains needs bandwidth > 0 and inertia > 0, got {bandwidth!r} and {inertia!r}"
        )
    K_p = bandwidth * inertia
    return K_p, K_p * bandwidth / 3.0


#: Default speed-loop bandwidth [rad/s]: stiff enough that a pi rad/s step asks
#: for far more torque than mu0 = 0.06 carries, as in the paper (docs/parameters.md).
SPEED_LOOP_BANDWIDTH = 2 * math.pi * 300.0
_K_P_DEFAULT, _K_I_DEFAULT = speed_pi_gains(SPEED_LOOP_BANDWIDTH, RigParams().J_total)


@dataclass(frozen=True)
class SpeedLoopParams:
    """Discrete speed PI that turns the speed error into T_e* (Fig. 8).

    K_p [N.m.s/rad], K_i [N.m/rad], T_max [N.m] torque command limit,
    sample_time [s].
    """

    K_p: float = _K_P_DEFAULT
    K_i: float = _K_I_DEFAULT
    T_max: float = 1000.0
    sample_time: float = 1e-4

    def __post_init__(self):
        _check_finite(self)
        _check_positive(self, *(f.name for f in fields(self)))


#: The default loop's bandwidth per sample rate (300 Hz at 10 kHz): the fastest loop
#: ``speed_loop`` derives at another sample time. A discrete PI on the rig's inertia
#: has K_p T_s / J = bandwidth x T_s: 0.19 here; at a 1 ms sample the default gains
#: would give 1.9, a loop that rings to its torque limit.
BANDWIDTH_PER_RATE = SPEED_LOOP_BANDWIDTH * 1e-4


def speed_loop(sample_time: float, T_max: float, inertia: float, bandwidth: float = SPEED_LOOP_BANDWIDTH,
               K_p: float = 0.0, K_i: float = 0.0) -> "SpeedLoopParams":
    """The speed PI: K_p and K_i as given, or (both 0) from ``bandwidth``, at most
    BANDWIDTH_PER_RATE / sample_time, on ``inertia`` (``speed_pi_gains``)."""
    if bool(K_p) != bool(K_i):
        raise ParameterError(f"speed loop gains K_p and K_i must both be given or both be 0 (derived), "
                             f"got K_p={K_p!r}, K_i={K_i!r}")
    if not K_p:
        if not (math.isfinite(sample_time) and sample_time > 0):
            raise ParameterError(f"speed loop sample_time must be > 0 s, got {sample_time!r}")
        if bandwidth * sample_time > BANDWIDTH_PER_RATE * (1.0 + 1e-12):  # (the default loop exactly)
            bandwidth = BANDWIDTH_PER_RATE / sample_time
        K_p, K_i = speed_pi_gains(bandwidth, inertia)
    return SpeedLoopParams(K_p=K_p, K_i=K_i, T_max=T_max, sample_time=sample_time)


@dataclass(frozen=True)
class PlantParams:
    """Everything physical about the rig: machine, mechanics and contact."""

    machine: MachineParams = MachineParams()
    rig: RigParams = RigParams()
    contact: ContactParams = ContactParams()
