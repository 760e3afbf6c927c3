"""How strongly a slip shows in the motor's speed at the sample the lag-1 oracle cuts: the
signal any controller that reads the motor alone must see the slip by, to cut as early.

The lag-1 oracle (docs/robustness.md, "The oracle") cuts one controller sample after the
true contact saturates (Polach's epsilon of eq. 2-9 at least 3). A controller that measures
the motor's speed (and its currents and voltages, from which it knows the torque) sees the
slip only through the rig's slip velocity s = omega_motor - omega_R (omega_R: the roller's
speed referred to the motor shaft): the momentum speed omega_c = rho omega_motor +
(1 - rho) omega_R follows the torque whatever the rail does (docs/estimator.md), and the
motor's speed is omega_c + (1 - rho) s. So the most the speed can show of the contact at the
oracle's cut is (1 - rho) |s|, the whole slip velocity then (generous to the controller: it
counts the creep of an adhering wheel, which a perfect model would predict, as signal).

For each case of an envelope sweep's results (``cosim sweep scenarios/robustness-envelope.yaml``
writes them), the runs without control give the plant's own trajectory up to the first cut.
At each onset in the low-adhesion phase (the first controller sample of a saturated spell),
the signal at the next sample, (1 - rho) |s|, is compared with

- the speed sensor's noise (the case's ``noise_speed``, 0.01 rad/s in the envelope's noisy
  cases): a detector that tests one sample at z standard deviations raises a false alarm in
  a share 2 (1 - Phi(z)) of the 35,000 adhering samples of a run (z = 3: about 95 a run);
- the model's error of the momentum speed's gain over the sample, |J / J_model - 1| |d omega_c|
  (the inertia's share of the model error only, before anything is learnt: generous again).

    cosim sweep scenarios/robustness-envelope.yaml         # its runs without control, the lag-1 scorecard
    cosim sweep scenarios/robustness-envelope-lag2.yaml    # the same cases' lag-2 scorecard
    python bench/first_slip_signal.py results/robustness-envelope --lag2 results/robustness-envelope-lag2/scorecard.csv

prints the share of onsets (and of cases, at their first onset) whose signal exceeds 3 and 4
noise standard deviations, and the inertia error's share of the gain; with the lag-1 and lag-2
scorecards of the same envelope (``--lag1 FILE --lag2 FILE``) the lag-2 oracle's pass rate of
criterion (a) and the bound: the cases whose first slip is hidden at the lag-1 cut even from
the best-learnt model (``learnt_spread``) and which the lag-2 oracle fails, so that no
controller of the motor's measurements passes (a) in them (docs/robustness.md, "What a
controller reading the motor can reach in the envelope").
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "pythonfmu_src"))

from traction_physics.oracle import OracleParams, RailCapacity  # noqa: E402
from traction_physics.parameters import ContactParams, RigParams  # noqa: E402

NOISE_SPEED = 0.01  # rad/s: the envelope's noisy cases (cosim.sweep.envelope.NOISE)
Z_LEVELS = (3.0, 4.0)
PRIOR_SIGMAS = (0.03, 0.1, 0.15)  # the gain's relative uncertainty: learnt well, the envelope's, the prior's
COLUMNS = ["time", "rig.creepage", "rig.mu", "rig.mu0", "rig.omega_motor", "rig.omega_roller", "motor.T_e"]


def saturated_rows(run: pd.DataFrame, oracle: RailCapacity) -> np.ndarray:
    """Row by row, whether the contact is saturated (the oracle's test, Polach's epsilon >= 3)."""
    return np.vectorize(oracle.saturated, otypes=[bool])(run["rig.creepage"].to_numpy(), run["rig.mu"].to_numpy())


def onsets(run: pd.DataFrame, h: float, low_mu0: float, oracle: RailCapacity,
           saturated: np.ndarray | None = None) -> list[int]:
    """Row indices of the controller samples at which a saturated spell begins in the low phase
    (``saturated``: saturated_rows of the run, where the caller has it)."""
    saturated = saturated_rows(run, oracle) if saturated is None else saturated
    on_grid = np.isclose(np.mod(run["time"].to_numpy() + 1e-9, h), 0.0, atol=2e-9)
    rows = np.flatnonzero(on_grid & (run["rig.mu0"].to_numpy() <= low_mu0 + 1e-12))
    found, before = [], False
    for row in rows:
        now = bool(saturated[row])
        if now and not before:
            found.append(int(row))
        before = now
    return found


def signals(run: pd.DataFrame, h: float, low_mu0: float, rig: RigParams, oracle: RailCapacity, J_error: float):
    """For each onset: (signal (1 - rho)|s| at the sample after it [rad/s], the inertia error's
    share of the momentum speed's gain over that sample [rad/s], that gain [rad/s], the onset's
    time [s], the best-learnt prediction's spread per unit noise (``learnt_spread``))."""
    rho = rig.J_eqv / rig.J_total
    to_motor = rig.gear_ratio * rig.R_roller / rig.R_wheel  # omega_R per omega_roller
    step_rows = max(int(round(h / (run["time"].iat[1] - run["time"].iat[0]))), 1)
    impulse = _impulse(run, rig)
    saturated = saturated_rows(run, oracle)
    out = []
    for row in onsets(run, h, low_mu0, oracle, saturated):
        after = row + step_rows
        if after >= len(run):
            continue
        s = run["rig.omega_motor"].iat[after] - to_motor * run["rig.omega_roller"].iat[after]
        torque = 0.5 * (run["motor.T_e"].iat[row] + run["motor.T_e"].iat[after])
        gain = abs(torque) * h / rig.J_total
        before = np.arange(row - step_rows, -1, -step_rows)  # the controller's samples before the onset
        spread = learnt_spread(impulse[before[~saturated[before]]], impulse[after])
        out.append(((1.0 - rho) * abs(s), J_error * gain, gain, run["time"].iat[row], spread))
    return out


def _impulse(run: pd.DataFrame, rig: RigParams) -> np.ndarray:
    """The torque's impulse per inertia since the start, the integral of T_e / J dt [rad/s]: what the
    momentum speed has gained (J d(omega_c)/dt = T_e, docs/estimator.md), row by row."""
    t, torque = run["time"].to_numpy(), run["motor.T_e"].to_numpy()
    steps = np.diff(t) * 0.5 * (torque[1:] + torque[:-1]) / rig.J_total
    return np.concatenate([[0.0], np.cumsum(steps)])


def learnt_spread(history: np.ndarray, at_cut: float) -> float:
    """The spread of the best prediction of the motor's speed at the cut, per unit speed noise, by
    a controller that has fitted omega = a + g I (I the torque's impulse per inertia, g the gain
    its model has wrong) by least squares to every adhering sample since the start: the
    regression's prediction interval sqrt(1 + 1/n + (I_cut - mean I)^2 / Sxx) (generous: the
    plant's creep while adhering, the torque estimate's noise and the time to learn are not
    counted). Infinite with fewer than two samples or no excitation."""
    n = len(history)
    sxx = float(np.sum((history - history.mean()) ** 2)) if n else 0.0
    if n < 2 or sxx <= 0.0:
        return math.inf
    return math.sqrt(1.0 + 1.0 / n + (at_cut - history.mean()) ** 2 / sxx)


def _second_step(scenario: Path) -> float:
    """The time of the speed command's second step: before it, no manoeuvre has ended, so
    nothing of the rig's inertia or torque has been learnt (rigid_body learns between quiet spells)."""
    import yaml

    steps = yaml.safe_load(scenario.read_text())["inputs"]["controller.omega_ref"]["steps"]
    changes = [t for (t, v), (_, before) in zip(steps[1:], steps[:-1]) if v != before]
    return changes[1] if len(changes) > 1 else math.inf


def lag2_fails(lag1: Path, lag2: Path) -> pd.Series:
    """By case: whether the lag-2 oracle's low-adhesion peak exceeds the limit the lag-1 scorecard
    judged (a) by (its ``_limit`` column: max(6 %, 1.1 x the lag-1 oracle's peak), the nominal
    case's own); NaN where either oracle has no peak."""
    key = "low_adhesion_peak_creepage"
    base = pd.read_csv(lag1).set_index("case")
    late = pd.read_csv(lag2).set_index("case").reindex(base.index)
    measured = base[f"{key}_oracle"].notna() & late[f"{key}_oracle"].notna()
    return (late[f"{key}_oracle"] > base[f"{key}_limit"]).where(measured).rename("lag2_fails")


def _bound(table: pd.DataFrame, fails: pd.Series) -> None:
    """The cases a controller reading the motor alone cannot pass (a) in: the lag-2 oracle fails
    them, and at their first low-adhesion slip the signal at the lag-1 cut is hidden

    - from a controller that learns its model only between manoeuvres (as the rigid body's
      momentum balance does): the slip comes in the first manoeuvre after start, and its signal
      is within the envelope's largest inertia error of the gain plus 3 noise standard deviations
      (a detector that tolerates the envelope's model errors cannot call it a slip yet);
    - from the best a controller can learn (the physical bound): the signal is within z times the
      prediction interval of a least-squares fit of the speed to the torque's impulse over every
      adhering sample before (``learnt_spread``), at z = 3 and at the z of one false alarm a run
      (35,000 samples); the noise-free cases, with nothing to hide a slip, are never lost."""
    first = table[table["first"]].set_index("case").join(fails)
    first["lag2_fails"] = first["lag2_fails"].fillna(False).astype(bool)
    noise = np.where(first["noisy"], NOISE_SPEED, 0.0)
    e_max = table["J_error"].max()
    n = len(fails)
    by_noise = first["signal"] < 3.0 * noise * first["spread"]  # hidden even from the best-learnt model
    hidden = by_noise | (first["unlearnt"] & (first["signal"] < e_max * first["gain"] + 3.0 * noise))
    lost = hidden & first["lag2_fails"]
    print(f"learning only between manoeuvres: largest inertia error of the model in the envelope {e_max:.1%}; "
          f"first slips in the first manoeuvre: {int(first['unlearnt'].sum())}, of them hidden at the lag-1 cut: "
          f"{int(hidden.sum())}; hidden and failed by the lag-2 oracle: {int(lost.sum())} of {n} cases: at most "
          f"{1 - lost.sum() / n:.1%} of the envelope can pass (a)")
    for z in (3.0, _one_false_alarm_z(35_000)):
        hidden = first["signal"] < z * noise * first["spread"]
        lost = hidden & first["lag2_fails"]
        print(f"learning from every adhering sample (the physical bound), z = {z:.2f}: first slips hidden at the "
              f"lag-1 cut: {int(hidden.sum())}; hidden and failed by the lag-2 oracle: {int(lost.sum())} of {n} "
              f"cases: at most {1 - lost.sum() / n:.1%} of the envelope can pass (a)"
              f"{' (' + ', '.join(lost[lost].index) + ')' if lost.any() else ''}")


def _one_false_alarm_z(samples: int) -> float:
    """The z of a two-sided one-sample test that raises one false alarm in ``samples`` samples."""
    from scipy.stats import norm

    return float(norm.isf(0.5 / samples))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, help="an envelope sweep's output folder")
    parser.add_argument("--lag1", type=Path, help="the envelope's scorecard.csv with the oracle at lag 1 (default: the folder's own)")
    parser.add_argument("--lag2", type=Path, help="the scorecard.csv of the same envelope with the oracle at lag 2")
    args = parser.parse_args(argv)
    if args.lag1 is None and (args.folder / "scorecard.csv").exists():
        args.lag1 = args.folder / "scorecard.csv"  # an envelope sweep's own: the lag-1 one
    drawn_csv = args.folder / "envelope-cases.csv"  # a sweep without a scorecard writes none: the lag-1 one's
    if not drawn_csv.exists() and args.lag1:
        drawn_csv = args.lag1.parent / "envelope-cases.csv"
    cases = pd.read_csv(drawn_csv).set_index("case")
    summary = pd.read_csv(args.folder / "summary.csv")
    by_oracle = summary["oracle_lag"].notna() if "oracle_lag" in summary else pd.Series(False, summary.index)
    plain = summary[(summary["controller.readhesion_enabled"] == False) & ~by_oracle]  # noqa: E712
    rig, contact = RigParams(), ContactParams()
    oracle = RailCapacity(rig, contact, OracleParams())
    rows = []
    for _, case in plain.iterrows():
        drawn = cases.loc[case["case_name"]]
        csv = args.folder / "cases" / case["case"] / "result.csv"
        if not csv.exists():
            continue
        run = pd.read_csv(csv, usecols=COLUMNS)
        J_model = (rig.J_motor * drawn.model_J_motor_factor + rig.J_wheel * drawn.model_J_wheel_factor
                   / rig.gear_ratio ** 2 + rig.J_roller * drawn.model_J_roller_factor
                   * (rig.R_wheel / (rig.gear_ratio * rig.R_roller)) ** 2)
        J_error = abs(rig.J_total / J_model - 1.0)
        second_step = _second_step(args.folder / "cases" / case["case"] / "scenario.yaml")
        for k, (signal, model, gain, time, spread) in enumerate(
                signals(run, drawn.controller_step, drawn.mu0_low, rig, oracle, J_error)):
            rows.append({"case": case["case_name"], "first": k == 0, "noisy": drawn.noise_seed > 0,
                         "signal": signal, "snr": signal / NOISE_SPEED, "inertia_error": model,
                         "gain": gain, "unlearnt": time < second_step, "J_error": J_error, "spread": spread})
    table = pd.DataFrame(rows)
    if table.empty:
        print(f"{args.folder}: no onsets found (no runs without control?)")
        return 1
    print(f"{len(table)} onsets in {table['case'].nunique()} cases; signal (1 - rho)|s| at the lag-1 cut "
          f"[rad/s]: median {table['signal'].median():.4g}, 90 % below {table['signal'].quantile(0.9):.4g}")
    for label, part in (("every onset", table), ("first onset of each case", table[table["first"]])):
        shares = ", ".join(f">= {z:g} sigma: {(part['snr'] >= z).mean():.1%}" for z in Z_LEVELS)
        beaten = (part["signal"] <= part["inertia_error"]).mean()
        prior = ", ".join(f"{(part['signal'] >= 3.0 * np.sqrt((sigma * part['gain']) ** 2 + NOISE_SPEED ** 2)).mean():.1%}"
                          f" at {sigma:.0%}" for sigma in PRIOR_SIGMAS)
        print(f"{label} ({len(part)}): with the envelope's speed noise {NOISE_SPEED:g} rad/s, {shares}; "
              f"signal within the inertia error's share of the gain: {beaten:.1%}; beyond 3 sigma of noise and a "
              f"gain known to a relative sigma: {prior}; signal / gain median {(part['signal'] / part['gain']).median():.2f}")
    if args.lag2 and args.lag1:
        fails = lag2_fails(args.lag1, args.lag2)
        _bound(table, fails)
        passed = fails.dropna() == False  # noqa: E712
        print(f"the lag-2 oracle against the lag-1 limits of (a): {int(passed.sum())} of {len(passed)} "
              f"cases ({passed.mean():.1%})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
