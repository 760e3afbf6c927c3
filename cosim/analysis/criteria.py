"""The criteria of a scorecard (docs/robustness.md): what each measures, from which columns,
and whether its value must stay at most or at least its limit.

A criterion measures a named case's run with control (``on``), for some against the same
case's run without control (``off``), with ``cosim.analysis.metrics``; its settings are its ``limit``
and the settings of its definition (``mu0_max``, say). The limits are data of the sweep file
(``scorecard.criteria``, with ``scorecard.cases`` replacing them for a case), never constants
here; the settings' defaults below are the definitions of docs/robustness.md. A criterion
that is about every one of something the run has none of (no slip episode, no
adhesion-limited step) holds: ``Vacuous`` says why; a run with nothing to measure at all (no
low-adhesion phase, no speed step) raises ``NotEvaluated`` with why.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from cosim.analysis import metrics, traction
from cosim.problems import did_you_mean

#: the grid name whose true and false are the runs with and without control
#: The controller's parameter a scorecard pairs runs by, unless its ``control`` names another
CONTROL_PARAMETER = "readhesion_enabled"


def control_of(spec: dict, roles: dict[str, str]) -> str:
    """The grid name that turns control on and off: the scorecard's ``control``, else the
    controller role's ``readhesion_enabled`` (cosim.analysis.roles)."""
    return spec.get("control") or f"{roles.get('controller', 'controller')}.{CONTROL_PARAMETER}"


class NotEvaluated(Exception):
    """Why a criterion has no value for a case."""


class Vacuous(NotEvaluated):
    """A criterion over every one of something the run has none of: it holds, and this says why."""


@dataclass(frozen=True)
class Criterion:
    label: str  # a heading: what is measured
    short: str  # a figure's column
    unit: str  # "%" (of 1), "ms" (of s) or "" (a ratio): how values are shown
    columns: frozenset  # of the result tables it reads
    measure: Callable  # (on, off, rig, settings) -> value; off is None unless ``compares``
    compares: bool = False  # reads the run without control too
    at_least: bool = False  # the value must be >= the limit (else <=)
    needs_rig: bool = False  # reads the rig's parameters
    defaults: dict = field(default_factory=dict)  # settings other than the limit
    oracle_bounded: bool = False  # with the oracle's run: the limit is at least oracle_margin x its value

    def passes(self, value: float, limit: float) -> bool:
        return value >= limit if self.at_least else value <= limit

    def text(self, value: float) -> str:
        if self.unit == "%":
            return f"{100 * value:.2f} %"
        if self.unit == "ms":
            return f"{1000 * value:.1f} ms"
        return f"{value:.2f}"

    def limit_text(self, limit: float) -> str:
        return f"{'≥' if self.at_least else '≤'} {self.text(limit)}"


def _measured(value: float, why_none: str) -> float:
    """``value``; NotEvaluated(``why_none``) if it is nan (nothing to measure)."""
    if math.isnan(value):
        raise NotEvaluated(why_none)
    return value


def _ratio(a: float, b: float) -> float:
    """a / b for values >= 0 that may be 0 or inf: nan where both are (nothing to compare)."""
    if b == 0 or math.isinf(b):
        return math.nan if a == b else (math.inf if b == 0 else 0.0)
    return a / b


def _low_adhesion_peak_creepage(on, off, rig, settings) -> float:
    return _measured(metrics.low_adhesion_peak_creepage(on, settings["mu0_max"]),
                     f"no friction phase with mu0 <= {settings['mu0_max']:g}")


def _t90s(on, off, rig) -> list[tuple[float, float, float]]:
    """(step time, roller t90 with control, without) of every speed-command step."""
    ratio = rig.R_wheel / (rig.gear_ratio * rig.R_roller)
    steps = metrics.command_steps(on)
    if not steps:
        raise NotEvaluated("no speed-command step")
    return [(s, metrics.roller_t90(on, s, ratio), metrics.roller_t90(off, s, ratio)) for s in steps]


def _worst(ratios: list[float], why_none: str) -> float:
    """The largest of ``ratios`` that are not nan."""
    compared = [r for r in ratios if not math.isnan(r)]
    if not compared:
        raise NotEvaluated(why_none)
    return max(compared)


def _t90_ratio_to_no_control(on, off, rig, settings) -> float:
    """The worst t90 with control / without over the speed steps (a step neither run makes
    90 % of is left out; one only the run with control makes counts 0)."""
    return _worst([_ratio(t_on, t_off) for _, t_on, t_off in _t90s(on, off, rig)],
                  "neither run makes 90 % of any speed step")


def _t90_ratio_to_bound(on, off, rig, settings) -> float:
    """The worst t90 with control / the physical bound over the steps where adhesion limits:
    the bound is at least ``adhesion_limited`` times the step's t90 without control."""
    ratios = []
    for step, t_on, t_off in _t90s(on, off, rig):
        bound = metrics.fastest_roller_t90_in(on, step, rig)
        if math.isfinite(bound) and bound >= settings["adhesion_limited"] * t_off:
            ratios.append(_ratio(t_on, bound))
    if not ratios:
        raise Vacuous(f"holds: no adhesion-limited step (bound >= {settings['adhesion_limited']:g} x t90 "
                      f"without control)")
    return _worst(ratios, "no adhesion-limited step that either run makes 90 % of")


def _speed_hold_error(on, off, rig, settings) -> float:
    return metrics.speed_hold_error(on)


def _friction_estimate_error(on, off, rig, settings) -> float:
    threshold = settings["slip_threshold"]
    if not metrics.slip_episodes(on, threshold):
        raise Vacuous(f"holds: no slip episode (|creepage| > {threshold:g})")
    return metrics.friction_estimate_at_episode_ends(on, threshold)


def _friction_estimate_below_half(on, off, rig, settings) -> float:
    return metrics.friction_estimate_time_below_half(on)


def _ample_adhesion_torque_ratio(on, off, rig, settings) -> float:
    why = f"no friction phase with mu0 >= {settings['mu0_min']:g}"
    return _ratio(_measured(metrics.ample_adhesion_peak_torque(on, settings["mu0_min"]), why),
                  _measured(metrics.ample_adhesion_peak_torque(off, settings["mu0_min"]), why))


def _contact(rig) -> traction.Contact:
    return traction.Contact.of(rig.contact_G, rig.contact_a, rig.contact_b, rig.contact_C11, rig.F_N)


def _traction_run(frame, rig) -> None:
    try:
        traction.check_traction_run(frame, rig.R_wheel, rig.gear_ratio)
    except traction.TractionError as why:
        raise NotEvaluated(str(why)) from None


_BEFORE_PATCH = "the train reached its target before the low-adhesion patch: the drive asked it for no traction"


def _patch_utilisation(on, off, rig, settings) -> float:
    _traction_run(on, rig)
    value = traction.patch_utilisation(on, _contact(rig), rig.R_wheel, rig.gear_ratio)
    if math.isnan(value):
        raise Vacuous(_BEFORE_PATCH)
    return value


def _time_to_target(frame, rig) -> float:
    _traction_run(frame, rig)
    return traction.time_to_speed(frame, traction.target_speed(frame, rig.R_wheel, rig.gear_ratio))[0]


def _time_to_target_ratio_to_no_control(on, off, rig, settings) -> float:
    return _measured(_ratio(_time_to_target(on, rig), _time_to_target(off, rig)),
                     "neither run reaches the target speed")


def _patch_creepage_over_optimum(on, off, rig, settings) -> float:
    _traction_run(on, rig)
    peak, optimum = traction.patch_creepages(on, _contact(rig), rig.R_wheel, rig.gear_ratio)
    if math.isnan(peak):
        raise Vacuous(_BEFORE_PATCH)
    return peak - optimum


_T90 = frozenset({"time", "controller.omega_ref", "rig.omega_roller"})
_CURVE = frozenset({"time", "rig.creep_force", *traction.CURVE_COLUMNS})

#: key in the sweep file -> criterion, in scorecard order
CRITERIA = {
    "low_adhesion_peak_creepage": Criterion(
        "(a) low-adhesion peak creepage", "(a) creepage\nat low mu0", "%",
        frozenset({"time", "rig.creepage", "rig.mu0"}), _low_adhesion_peak_creepage,
        defaults={"mu0_max": 0.15, "oracle_margin": 1.1}, oracle_bounded=True),
    "t90_ratio_to_no_control": Criterion(
        "(b) t90 / without control", "(b) t90 / t90\nwithout control", "", _T90, _t90_ratio_to_no_control,
        compares=True, needs_rig=True),
    "t90_ratio_to_bound": Criterion(
        "(b) t90 / physical bound", "(b) t90 / bound\n(adhesion-limited)", "", _T90 | {"rig.mu0"},
        _t90_ratio_to_bound, compares=True, needs_rig=True, defaults={"adhesion_limited": 0.8}),
    "speed_hold_error": Criterion(
        "(c) speed error at segment ends", "(c) speed error\nat segment ends", "%",
        frozenset({"time", "controller.omega_ref", "rig.omega_motor"}), _speed_hold_error),
    "friction_estimate_error": Criterion(
        "(d) mu0 estimate error at slip-episode ends", "(d) mu0_est error\nat episode ends", "%",
        frozenset({"time", "rig.creepage", "rig.mu0", "controller.mu0_est"}), _friction_estimate_error,
        defaults={"slip_threshold": 0.01}),
    "friction_estimate_below_half": Criterion(
        "(d) time mu0 estimate < mu0 / 2", "(d) time\nmu0_est < mu0/2", "ms",
        frozenset({"time", "rig.mu0", "controller.mu0_est"}), _friction_estimate_below_half),
    "ample_adhesion_torque_ratio": Criterion(
        "(e) ample-adhesion peak torque / without control", "(e) peak T_e / without\nat ample mu0", "%",
        frozenset({"time", "rig.mu0", "motor.T_e"}), _ample_adhesion_torque_ratio, compares=True,
        at_least=True, defaults={"mu0_min": 0.5}),
    # sustained traction (the line-speed scenario, docs/line-speed.md)
    "patch_adhesion_utilisation": Criterion(
        "(f) adhesion utilisation in the low-adhesion patch", "(f) adhesion used\nin the patch", "%", _CURVE,
        _patch_utilisation, at_least=True, needs_rig=True),
    "time_to_target_ratio_to_no_control": Criterion(
        "(g) time to target speed / without control", "(g) time to target /\nwithout control", "",
        frozenset({"time", "controller.omega_ref", "rig.v_roller"}), _time_to_target_ratio_to_no_control,
        compares=True, needs_rig=True),
    "patch_creepage_over_optimum": Criterion(
        "(h) patch peak creepage above the optimum", "(h) peak creepage\nabove optimum", "%",
        _CURVE | {"rig.creepage"}, _patch_creepage_over_optimum, needs_rig=True),
}

COLUMNS = sorted(set().union(*(c.columns for c in CRITERIA.values())))


def settings_for(spec: dict, case_name: str) -> dict[str, dict]:
    """Criterion key -> its settings for ``case_name``: the criterion's defaults, then the
    scorecard's ``criteria``, then the case's own (``scorecard.cases``)."""
    own = spec.get("cases", {}).get(case_name, {})
    return {key: {**CRITERIA[key].defaults, **given, **own.get(key, {})} for key, given in spec["criteria"].items()}


def spec_problems(spec: dict, case_names: tuple, grid: dict, roles: dict[str, str]) -> list[tuple[str, str]]:
    """(key, problem) of a ``scorecard`` section the schema lets through: no named cases, a
    control that is not a grid name of false and true, overrides of unknown cases or criteria."""
    control = control_of(spec, roles)
    problems = []
    if not case_names:
        problems.append(("scorecard", "scores named cases, and the sweep has none (cases:)"))
    if control not in grid:
        problems.append(("scorecard.control", f"{control!r} is not a grid name{did_you_mean(control, grid)}: "
                                              f"the scorecard pairs each case's runs with it true and false"))
    elif sorted(map(repr, grid[control])) != ["False", "True"]:
        problems.append(("scorecard.control", f"grid.{control} must be [false, true] (the runs with and "
                                              f"without control), got {grid[control]!r}"))
    for name, overrides in spec.get("cases", {}).items():
        if name not in case_names:
            problems.append((f"scorecard.cases.{name}", f"not a named case{did_you_mean(name, case_names)}"))
        problems += [(f"scorecard.cases.{name}.{key}", "not in scorecard.criteria: give its limit for every case there")
                     for key in overrides if key not in spec["criteria"]]
    return problems
