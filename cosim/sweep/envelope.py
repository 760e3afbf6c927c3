"""The envelope as distributions (docs/robustness.md, "The envelope"): a sweep file's
``envelope`` section draws N named cases from a seeded generator over the envelope the matrix
samples, and the campaign runs and scores them as it does the matrix's rows.

Case ``i`` is drawn from its own generator, ``numpy.random.default_rng([seed, i])``, so it is the
same case whatever ``samples`` is, and ``cosim sweep FILE --case env-007`` reruns it alone. Each
case is a mapping of the sweep's varied names to values (``expand_envelope`` adds them to the
sweep file's ``cases``); what was drawn is also kept in plain numbers (``Draw``), for the
scorecard's table of drawn cases.

What is drawn, each within the range the matrix's rows span (``RANGES``; a sweep file's
``envelope.ranges`` replaces any of them):

- sensor noise: with probability ``p_noise`` the matrix's noise and quantisation (noise-1) with
  a seed drawn from 1 to 10^6; a noisy case takes ``envelope.noisy`` criteria settings (as the
  matrix's noise cases do);
- the estimator's model: normal force, each inertia, rotor resistance (uniform factors), and the
  magnetising inductance with its leakage kept (L_s and L_r moved with L_m);
- the coupling: Gauss-Seidel in any of the six orders, Jacobi, or the controller in a process of
  its own, with equal chances (``couplings``: the ones to draw from);
- the controller's step and sample time: a multiple of 5e-5 s from 5e-5 to 1e-3 s, log-uniform,
  moved to the nearest one that divides the run (3.5 s: 5e-5, 1e-4, 2e-4, 2.5e-4, 3.5e-4, 4e-4,
  5e-4, 7e-4, 8e-4, 1e-3 s); the plant's step 5e-5 or 1e-4 s;
- the low adhesion: mu0 and Polach's B uniform; when the friction drops: with probability
  ``p_drop_at_start`` at t = 0 (before the controller has seen any slip), else anywhere in the
  run; with probability ``p_recovery`` it comes back to the scenario's first (dry) values later;
- the speed scale: every speed command and the start speed times a uniform factor.
"""
from __future__ import annotations

import copy
import itertools
import math
from dataclasses import dataclass

import numpy as np

ENVELOPE_CASE = "env-{:03d}"  # the name of drawn case i (1-based)
STEP_QUANTUM = 5.0e-5  # [s]: the controller's step is a multiple of this (the master's base step)
TIME_DIGITS = 4  # drop and recovery times rounded to 0.1 ms, the plant's coarser step

COUPLINGS = (*(f"gauss-seidel {'-'.join(order)}" for order in
               itertools.permutations(("controller", "motor", "rig"))), "jacobi", "own-process")
#: The matrix's sensor noise (scenarios/robustness.yaml, noise-1), drawn on or off as a whole
NOISE = {"noise_current": 0.1, "noise_voltage": 1.0, "noise_speed": 0.01, "quantum_current": 0.05,
         "quantum_speed": 0.001}
#: Every range the generator draws from: [low, high] (factors on the plant's value for the model,
#: seconds for times and steps, plain numbers for friction and the speed scale), or a probability
RANGES = {
    "p_noise": 0.5,
    "F_N": [0.9, 1.1], "J_motor": [0.9, 1.1], "J_wheel": [0.9, 1.1], "J_roller": [0.9, 1.1],
    "R_r": [0.8, 1.2], "L_m": [0.9, 1.1],
    "controller_step": [5.0e-5, 1.0e-3], "plant_steps": [5.0e-5, 1.0e-4],
    "mu0_low": [0.03, 0.15], "B_low": [0.1, 0.2],
    "p_drop_at_start": 0.15, "drop_time": [0.05, 3.0], "p_recovery": 0.3, "recovery_after": [0.2, 1.0],
    "speed_scale": [1.0, 3.0],
    "couplings": list(COUPLINGS),  # drawn with equal chances
}
MODEL_FACTORS = ("F_N", "J_motor", "J_wheel", "J_roller", "R_r", "L_m")


@dataclass(frozen=True)
class Draw:
    """What one case drew, in plain numbers (the scorecard's table of drawn cases)."""

    name: str
    noise_seed: int  # 0: no noise
    factors: dict  # model parameter -> factor on the plant's value
    coupling: str
    controller_step: float
    plant_step: float
    mu0_low: float
    B_low: float
    drop_time: float
    recovery_time: float  # nan: no recovery
    speed_scale: float

    def row(self) -> dict:
        return {"case": self.name, "noise_seed": self.noise_seed,
                **{f"model_{k}_factor": v for k, v in self.factors.items()}, "coupling": self.coupling,
                "controller_step": self.controller_step, "plant_step": self.plant_step,
                "mu0_low": self.mu0_low, "B_low": self.B_low, "drop_time": self.drop_time,
                "recovery_time": self.recovery_time, "speed_scale": self.speed_scale}


def draw(seed: int, index: int, ranges: dict, stop_time: float) -> Draw:
    """Case ``index`` (1-based) of the envelope with ``seed``: always the same draws in the same order."""
    rng = np.random.default_rng([seed, index])
    uniform = lambda key: float(rng.uniform(*ranges[key]))  # noqa: E731
    noisy = rng.random() < ranges["p_noise"]
    noise_seed = int(rng.integers(1, 1_000_001))
    factors = {key: round(uniform(key), 4) for key in MODEL_FACTORS}
    coupling = ranges["couplings"][int(rng.integers(len(ranges["couplings"])))]
    low, high = (math.log(x) for x in ranges["controller_step"])
    controller_step = _dividing(max(1, round(math.exp(rng.uniform(low, high)) / STEP_QUANTUM)), ranges, stop_time)
    plant_step = float(ranges["plant_steps"][int(rng.integers(len(ranges["plant_steps"])))])
    mu0_low, B_low = round(uniform("mu0_low"), 4), round(uniform("B_low"), 4)
    at_start = rng.random() < ranges["p_drop_at_start"]
    drop_time = 0.0 if at_start else round(uniform("drop_time"), TIME_DIGITS)
    recovers = rng.random() < ranges["p_recovery"]
    recovery_time = round(drop_time + uniform("recovery_after"), TIME_DIGITS)
    if not recovers or recovery_time >= stop_time:
        recovery_time = math.nan
    speed_scale = round(uniform("speed_scale"), 4)
    return Draw(ENVELOPE_CASE.format(index), noise_seed if noisy else 0, factors, coupling,
                round(controller_step, 10), plant_step, mu0_low, B_low, drop_time, recovery_time, speed_scale)


def _dividing(quanta: int, ranges: dict, stop_time: float) -> float:
    """The controller's step of ``quanta`` STEP_QUANTUM, or, where that does not divide the run
    (the master refuses a step that does not), the nearest (in ratio) one in range that does."""
    top = max(1, round(ranges["controller_step"][1] / STEP_QUANTUM))
    run = round(stop_time / STEP_QUANTUM)
    fitting = [k for k in range(1, top + 1) if run % k == 0] or [1]
    best = min(fitting, key=lambda k: (abs(math.log(k / quanta)), k))
    return best * STEP_QUANTUM


# ---- a draw as a named case of the sweep -------------------------------------------

def case_values(drawn: Draw, document: dict, roles: dict[str, str]) -> dict:
    """The named case's values (varied name -> value) that make the scenario ``document`` the drawn case."""
    controller, motor, rig = (roles.get(r, r) for r in ("controller", "motor", "rig"))
    values = {}
    if drawn.noise_seed:
        values.update({f"{controller}.{k}": v for k, v in NOISE.items()})
        values[f"{controller}.noise_seed"] = drawn.noise_seed
    values.update(_model_values(drawn.factors, document, controller, motor, rig))
    values.update(_coupling_values(drawn.coupling, controller))
    values.update({f"fmus.{controller}.step": drawn.controller_step, f"{controller}.sample_time": drawn.controller_step,
                   f"fmus.{motor}.step": drawn.plant_step, f"fmus.{rig}.step": drawn.plant_step})
    values.update(_friction_values(drawn, document, rig))
    values.update(_speed_values(drawn.speed_scale, document, controller, rig))
    return values


def _steps(document: dict, target: str) -> list:
    """The scenario's schedule of the input ``target`` as [[time, value], ...]."""
    from cosim.errors import InputError

    signal = (document.get("inputs") or {}).get(target)
    if isinstance(signal, (int, float)) and not isinstance(signal, bool):
        return [[0.0, float(signal)]]
    if isinstance(signal, dict) and "steps" in signal:
        return signal["steps"]
    raise InputError(f"envelope: the scenario's input {target} must be a number or a steps schedule "
                     f"for the generator to draw from it (it is {signal!r})")


def _plant_value(document: dict, instance: str, name: str, defaults: dict) -> float:
    return float((document["fmus"][instance].get("parameters") or {}).get(name, defaults[name]))


def _model_values(factors: dict, document: dict, controller: str, motor: str, rig: str) -> dict:
    """The estimator's model_* parameters: the plant's values times the drawn factors; L_s and
    L_r keep the plant's leakage (L_s - L_m, L_r - L_m) as L_m moves."""
    from traction_physics.parameters import MachineParams, RigParams

    machine, mechanics = vars(MachineParams()), vars(RigParams())
    values = {f"{controller}.model_{k}": round(factors[k] * _plant_value(document, rig, k, mechanics), 6)
              for k in ("F_N", "J_motor", "J_wheel", "J_roller")}
    values[f"{controller}.model_R_r"] = round(factors["R_r"] * _plant_value(document, motor, "R_r", machine), 6)
    L_m = _plant_value(document, motor, "L_m", machine)
    model_L_m = values[f"{controller}.model_L_m"] = round(factors["L_m"] * L_m, 6)
    for inductance in ("L_s", "L_r"):
        values[f"{controller}.model_{inductance}"] = round(
            model_L_m + _plant_value(document, motor, inductance, machine) - L_m, 12)
    return values


def _coupling_values(coupling: str, controller: str) -> dict:
    if coupling == "jacobi":
        return {"algorithm": "jacobi"}
    if coupling == "own-process":
        return {f"fmus.{controller}.process": "own"}
    return {"algorithm": "gauss-seidel", "order": coupling.split(" ", 1)[1].split("-")}


def _friction_values(drawn: Draw, document: dict, rig: str) -> dict:
    """The rig's mu0 and B schedules: the scenario's without its last step (the paper's low phase,
    which the drawn drop replaces) until the drop, the drawn low values from it, the scenario's
    first (dry) values again from the recovery."""
    values = {}
    for name, low in (("mu0", drawn.mu0_low), ("B", drawn.B_low)):
        steps = _steps(document, f"{rig}.{name}")
        schedule = [list(step) for step in steps[:-1] if step[0] < drawn.drop_time] + [[drawn.drop_time, low]]
        if not math.isnan(drawn.recovery_time):
            schedule.append([drawn.recovery_time, steps[0][1]])
        values[f"inputs.{rig}.{name}"] = {"steps": schedule}
    return values


def _speed_values(scale: float, document: dict, controller: str, rig: str) -> dict:
    command = _steps(document, f"{controller}.omega_ref")
    start = _plant_value(document, rig, "omega_motor_start", {"omega_motor_start": command[0][1]})
    return {f"inputs.{controller}.omega_ref": {"steps": [[t, value * scale] for t, value in command]},
            f"{rig}.omega_motor_start": start * scale}


# ---- the sweep file's envelope section ----------------------------------------------

def envelope_problems(envelope: dict) -> list[tuple[str, str]]:
    """(where, what) of each range given low above high (the schema checked the rest)."""
    return [(f"envelope.ranges.{key}", f"[{given[0]}, {given[1]}]: the low end must not be above the high end")
            for key, given in (envelope.get("ranges") or {}).items()
            if key not in ("plant_steps", "couplings") and isinstance(RANGES.get(key), list) and given[0] > given[1]]


def draws(envelope: dict, stop_time: float) -> list[Draw]:
    ranges = {**RANGES, **(envelope.get("ranges") or {})}
    return [draw(int(envelope["seed"]), i, ranges, stop_time) for i in range(1, int(envelope["samples"]) + 1)]


def expand_envelope(document: dict, scenario_document: dict, roles: dict[str, str]) -> dict:
    """The sweep file ``document`` with its envelope's drawn cases among its named cases and the
    noisy ones' criteria settings (``envelope.noisy``) among its scorecard's cases."""
    envelope = document["envelope"]
    expanded = copy.deepcopy(document)
    cases = expanded.setdefault("cases", {})
    card_cases = expanded.get("scorecard", {}).setdefault("cases", {}) if "scorecard" in expanded else {}
    for drawn in draws(envelope, float(scenario_document["stop_time"])):
        cases[drawn.name] = case_values(drawn, scenario_document, roles)
        if drawn.noise_seed and envelope.get("noisy") and "scorecard" in expanded:
            card_cases[drawn.name] = copy.deepcopy(envelope["noisy"])
    return expanded
