"""Key figures of sustained traction (the line-speed scenario, docs/line-speed.md): how much of
the adhesion the rail offers the drive uses, how soon the train reaches its target speed, how
far the wheel slips for it and at what cost.

- adhesion utilisation: the creep force used over the peak of the creep curve (eq. 2-8 to 2-10)
  at that moment, at the row's speed V and friction condition (rig.mu0, A, B, k_A, k_S); in the
  patch while the drive still accelerates the train (cruising, it asks for its resistance only);
- time and distance to the target speed: until the roller surface (the train) first reaches
  ``share`` of the target (either direction: the speeds' magnitudes);
- peak and mean |creepage| while the drive accelerates the train;
- slip energy: the integral of the creep force times the slip velocity over both contacts [J]
  (the energy the contacts turn into heat and wear);
- torque ripple: the RMS of T_e about its moving mean over ``ripple_window`` seconds.

Column names are the line-speed scenario's (``rig.*``, ``motor.*``, ``controller.*``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

#: columns the creep-curve peak is computed from
CURVE_COLUMNS = ("rig.V", "rig.mu0", "rig.A", "rig.B", "rig.k_A", "rig.k_S")
#: creepages the peak is searched over: 1e-5 to 1, 40 points a decade, then a parabola
_LOG_GAMMA = np.linspace(math.log(1e-5), 0.0, 201)


@dataclass(frozen=True)
class Contact:
    """What the creep curve needs of the rig: the contact stiffness k_c = G pi a b C11 / 4 [N]
    (eq. 2-9) and the normal force per wheel F_N [N]."""

    stiffness: float
    F_N: float

    @classmethod
    def of(cls, G: float = 8.08e10, a: float = 1.3e-3, b: float = 1.2e-3, C11: float = 4.37,
           F_N: float = 5000.0) -> "Contact":
        """From the rig's contact parameters (defaults: the rig FMU's, docs/parameters.md)."""
        return cls(G * math.pi * a * b * C11 / 4.0, F_N)


def creep_force_curve(gamma, V, mu0, A, B, k_A, k_S, contact: Contact):
    """Polach's creep force magnitude at creepage ``gamma`` > 0 (eq. 2-8 to 2-10), vectorised [N]."""
    mu = mu0 * ((1.0 - A) * np.exp(-B * gamma * V) + A)  # eq. 2-10, w = gamma V
    eps = contact.stiffness * gamma / (contact.F_N * mu)  # eq. 2-9
    ka_eps = k_A * eps
    return 2.0 * contact.F_N * mu / math.pi * (ka_eps / (1.0 + ka_eps * ka_eps) + np.arctan(k_S * eps))


def curve_peak(frame: pd.DataFrame, contact: Contact) -> tuple[np.ndarray, np.ndarray]:
    """(peak creep force [N], creepage at the peak [1]) of the creep curve at each row: the
    largest force over creepages 1e-5 to 1 at the row's V and friction condition, located on a
    log grid and refined by the parabola through the best point and its neighbours."""
    V, mu0, A, B, k_A, k_S = (frame[c].to_numpy()[:, None] for c in CURVE_COLUMNS)
    V = np.maximum(np.abs(V), 1e-3)
    forces = creep_force_curve(np.exp(_LOG_GAMMA)[None, :], V, mu0, A, B, k_A, k_S, contact)
    k = np.clip(np.argmax(forces, axis=1), 1, len(_LOG_GAMMA) - 2)
    rows = np.arange(len(k))
    f0, f1, f2 = forces[rows, k - 1], forces[rows, k], forces[rows, k + 1]
    curvature = f0 - 2.0 * f1 + f2
    shift = np.where(curvature < 0.0, 0.5 * (f0 - f2) / np.where(curvature < 0.0, curvature, -1.0), 0.0)
    shift = np.clip(shift, -1.0, 1.0)
    log_gamma = _LOG_GAMMA[k] + shift * (_LOG_GAMMA[1] - _LOG_GAMMA[0])
    gamma = np.exp(log_gamma)
    peak = creep_force_curve(gamma, V[:, 0], mu0[:, 0], A[:, 0], B[:, 0], k_A[:, 0], k_S[:, 0], contact)
    return np.maximum(peak, f1), gamma


def utilisation(frame: pd.DataFrame, contact: Contact) -> np.ndarray:
    """Adhesion utilisation at each row: |creep force| / the curve's peak there [1]."""
    peak, _ = curve_peak(frame, contact)
    return np.abs(frame["rig.creep_force"].to_numpy()) / peak


def low_adhesion_patch(frame: pd.DataFrame) -> tuple[float, float]:
    """(t_start, t_end) of the low-adhesion patch: the first run of the run's lowest rig.mu0
    (with its first and last rows' times)."""
    t, mu0 = frame["time"].to_numpy(), frame["rig.mu0"].to_numpy()
    low = mu0 == mu0.min()
    first = int(np.argmax(low))
    stop = first + int(np.argmax(~low[first:])) if (~low[first:]).any() else len(t)
    # a recorded input holds the value of the step that ends at its row: the patch starts one row earlier
    return float(t[max(first - 1, 0)]), float(t[stop - 1])


def _between(frame: pd.DataFrame, t0: float, t1: float) -> np.ndarray:
    t = frame["time"].to_numpy()
    return (t >= t0 - 1e-12) & (t <= t1 + 1e-12)


class TractionError(ValueError):
    """The run is not one the sustained-traction figures describe; the message says why."""


def _patch(frame: pd.DataFrame, until: float = math.inf) -> pd.DataFrame:
    """The rows of the low-adhesion patch but its first (which holds the friction of the step
    before), up to ``until`` [s]."""
    rows = _between(frame, *low_adhesion_patch(frame))
    rows[np.argmax(rows)] = False
    rows &= frame["time"].to_numpy() <= until
    return frame[rows]


def _while_driven(frame: pd.DataFrame, R_wheel: float, gear_ratio: float) -> float:
    """The time [s] until which the drive accelerates the train: when it reaches 99 % of its target."""
    return frame["time"].to_numpy()[0] + time_to_speed(frame, target_speed(frame, R_wheel, gear_ratio))[0]


def patch_utilisation(frame: pd.DataFrame, contact: Contact, R_wheel: float = 0.1, gear_ratio: float = 3.0) -> float:
    """Mean adhesion utilisation over the low-adhesion patch while the drive still accelerates the
    train (a cruising train asks the rail for its running resistance only); nan if the train
    reached its target before the patch."""
    part = _patch(frame, _while_driven(frame, R_wheel, gear_ratio))
    return float(utilisation(part, contact).mean()) if len(part) else math.nan


def patch_creepages(frame: pd.DataFrame, contact: Contact, R_wheel: float = 0.1,
                    gear_ratio: float = 3.0) -> tuple[float, float]:
    """(peak |creepage|, mean optimum creepage) over the low-adhesion patch while the drive
    accelerates the train: what the wheel reached, and where the creep curve peaks there (nan if
    the train reached its target before the patch)."""
    part = _patch(frame, _while_driven(frame, R_wheel, gear_ratio))
    if not len(part):
        return math.nan, math.nan
    return float(part["rig.creepage"].abs().max()), float(curve_peak(part, contact)[1].mean())


def target_speed(frame: pd.DataFrame, R_wheel: float, gear_ratio: float) -> float:
    """The target surface speed [m/s]: the last speed command, R_wheel omega_ref / i."""
    return float(frame["controller.omega_ref"].to_numpy()[-1]) * R_wheel / gear_ratio


def check_traction_run(frame: pd.DataFrame, R_wheel: float = 0.1, gear_ratio: float = 3.0) -> None:
    """TractionError unless the run drives its train to a higher speed (in either direction)."""
    target = abs(target_speed(frame, R_wheel, gear_ratio))
    start = abs(float(frame["rig.v_roller"].to_numpy()[0]))
    if not target > start:
        raise TractionError(f"the sustained-traction figures are of a train driven to a higher speed; this "
                            f"run's target {target:g} m/s is not above its start speed {start:g} m/s")


def time_to_speed(frame: pd.DataFrame, target: float, share: float = 0.99) -> tuple[float, float]:
    """(time [s], distance [m]) from the start until the roller surface's speed (its magnitude:
    either direction) first reaches ``share`` of ``target``'s [m/s], the crossing interpolated
    between rows; (inf, inf) if it never does."""
    t, v = frame["time"].to_numpy(), np.abs(frame["rig.v_roller"].to_numpy())
    level = share * abs(target)
    reached = np.flatnonzero(v >= level)
    if not len(reached):
        return math.inf, math.inf
    k = int(reached[0])
    if k == 0:
        return 0.0, 0.0
    fraction = (level - v[k - 1]) / (v[k] - v[k - 1])
    t_reach = t[k - 1] + fraction * (t[k] - t[k - 1])
    distance = np.trapezoid(v[:k], t[:k]) + 0.5 * (v[k - 1] + level) * (t_reach - t[k - 1])
    return float(t_reach - t[0]), float(distance)


def accelerating(frame: pd.DataFrame, target: float, share: float = 0.99) -> np.ndarray:
    """Rows from the start until the train first reaches ``share`` of the target (all rows if never)."""
    t_reach, _ = time_to_speed(frame, target, share)
    return frame["time"].to_numpy() <= frame["time"].to_numpy()[0] + t_reach


def slip_energy(frame: pd.DataFrame) -> float:
    """Integral of creep force times slip velocity over both contacts [J]."""
    t = frame["time"].to_numpy()
    slip_power = 2.0 * np.abs(frame["rig.creep_force"].to_numpy()
                              * (frame["rig.v_wheel"].to_numpy() - frame["rig.v_roller"].to_numpy()))
    return float(np.trapezoid(slip_power, t))


def torque_ripple(frame: pd.DataFrame, rows: np.ndarray | None = None, ripple_window: float = 0.02) -> float:
    """RMS of the motor torque about its centred moving mean over ``ripple_window`` s [N.m], over
    ``rows`` (all by default)."""
    t, torque = frame["time"].to_numpy(), frame["motor.T_e"].to_numpy()
    width = max(1, int(round(ripple_window / float(np.median(np.diff(t))))))
    mean = pd.Series(torque).rolling(width, center=True, min_periods=1).mean().to_numpy()
    deviation = (torque - mean) if rows is None else (torque - mean)[rows]
    return float(np.sqrt(np.mean(deviation * deviation)))


@dataclass(frozen=True)
class TractionFigures:
    """The key figures of one sustained-traction run."""

    patch_utilisation: float  # [1]
    patch_peak_creepage: float  # [1]
    patch_optimum_creepage: float  # mean creepage of the curve's peak in the patch [1]
    time_to_target: float  # [s]
    distance_to_target: float  # [m]
    peak_creepage: float  # while accelerating [1]
    mean_creepage: float  # while accelerating [1]
    slip_energy: float  # [J], the whole run
    torque_ripple: float  # [N.m] while accelerating
    mean_torque: float  # [N.m] while accelerating

    ROWS = (("patch_utilisation", "Adhesion utilisation in the patch", "%"),
            ("patch_peak_creepage", "Peak creepage in the patch", "%"),
            ("patch_optimum_creepage", "Optimum creepage in the patch (the curve's peak)", "%"),
            ("time_to_target", "Time to 99 % of the target speed", "s"),
            ("distance_to_target", "Distance to 99 % of the target speed", "m"),
            ("peak_creepage", "Peak creepage while accelerating", "%"),
            ("mean_creepage", "Mean creepage while accelerating", "%"),
            ("slip_energy", "Slip energy (both contacts, whole run)", "kJ"),
            ("torque_ripple", "Torque ripple while accelerating (RMS about a 20 ms mean)", "N.m"),
            ("mean_torque", "Mean motor torque while accelerating", "N.m"))


def traction_figures(frame: pd.DataFrame, contact: Contact, R_wheel: float = 0.1,
                     gear_ratio: float = 3.0) -> TractionFigures:
    """Every key figure of a sustained-traction run (the rig's R_wheel and gear ratio give the
    target surface speed from the speed command)."""
    check_traction_run(frame, R_wheel, gear_ratio)
    target = target_speed(frame, R_wheel, gear_ratio)
    t_reach, distance = time_to_speed(frame, target)
    rows = accelerating(frame, target)
    creepage = np.abs(frame["rig.creepage"].to_numpy())
    return TractionFigures(patch_utilisation(frame, contact, R_wheel, gear_ratio),
                           *patch_creepages(frame, contact, R_wheel, gear_ratio),
                           t_reach, distance, float(creepage[rows].max()),
                           float(creepage[rows].mean()), slip_energy(frame), torque_ripple(frame, rows),
                           float(frame["motor.T_e"].to_numpy()[rows].mean()))
