"""The key figures of sustained traction (cosim.analysis.traction) on tables whose answers are known,
the line-speed criteria of the scorecard, and the line-speed study's report."""
from __future__ import annotations

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from traction_physics.parameters import ContactParams, PolachCondition
from traction_physics.polach import optimum_creepage, polach_force

from cosim.analysis import traction
from cosim.analysis.criteria import CRITERIA
from cosim.sweep.rig_parameters import RigParameters

CONTACT = traction.Contact.of()
RIG = RigParameters(0.1, 3.0, 0.2, 5000.0, 0.895, 8.08e10, 1.3e-3, 1.2e-3, 4.37)
PROJECT = Path(__file__).resolve().parents[2]


def _table(time, V, mu0=0.08, B=0.2, **columns) -> pd.DataFrame:
    n = len(time)
    frame = {"time": time, "rig.V": V * np.ones(n), "rig.mu0": mu0 * np.ones(n) if np.isscalar(mu0) else mu0,
             "rig.A": 0.4 * np.ones(n), "rig.B": B * np.ones(n) if np.isscalar(B) else B,
             "rig.k_A": np.ones(n), "rig.k_S": 0.4 * np.ones(n)}
    frame.update(columns)
    return pd.DataFrame(frame)


@pytest.mark.parametrize("V, mu0, B", [(5.0, 0.55, 0.6), (13.0, 0.08, 0.2), (20.0, 0.3, 0.2), (0.3, 0.06, 0.2)])
def test_the_curve_peak_is_the_polach_optimum(V, mu0, B):
    """Against traction_physics.polach.optimum_creepage (a grid and Brent's method, scalar)."""
    gamma_ref, force_ref = optimum_creepage(PolachCondition(mu0=mu0, A=0.4, B=B), ContactParams(), 5000.0, V)
    peak, gamma = traction.curve_peak(_table(np.zeros(1), V, mu0, B), CONTACT)
    assert peak[0] == pytest.approx(force_ref, rel=1e-5)
    assert gamma[0] == pytest.approx(gamma_ref, rel=0.02)  # the peak is flat: its creepage is looser


def test_utilisation_is_the_creep_force_over_the_peak():
    cond = PolachCondition(mu0=0.08, A=0.4, B=0.2)
    gamma_opt, force_peak = optimum_creepage(cond, ContactParams(), 5000.0, 13.0)
    forces = [polach_force(cond, ContactParams(), 5000.0, g, 13.0) for g in (gamma_opt, 0.5 * gamma_opt, 0.5)]
    frame = _table(np.arange(3.0), 13.0, **{"rig.creep_force": forces})
    u = traction.utilisation(frame, CONTACT)
    assert u[0] == pytest.approx(1.0, rel=1e-5)
    assert 0.5 < u[1] < 1.0 and 0.3 < u[2] < 0.7  # below the peak either side


def test_the_patch_is_the_run_of_the_lowest_mu0_and_its_figures_are_measured_over_it():
    time = np.round(np.arange(0.0, 3.0001, 0.01), 10)
    mu0 = np.where((time > 1.0) & (time <= 2.0), 0.08, 0.55)  # a recorded input: the row after the step
    frame = _table(time, 13.0, mu0, **{"rig.creep_force": np.full(len(time), 100.0),
                                      "rig.creepage": np.where(mu0 < 0.1, -0.02, -0.001),
                                      "rig.v_roller": 5.0 + time, "controller.omega_ref": np.full(len(time), 600.0)})
    assert traction.low_adhesion_patch(frame) == (1.0, 2.0)
    peak_creepage, optimum = traction.patch_creepages(frame, CONTACT)
    assert peak_creepage == 0.02
    assert optimum == pytest.approx(traction.curve_peak(frame.iloc[[150]], CONTACT)[1][0], rel=1e-12)
    assert traction.patch_utilisation(frame, CONTACT) == pytest.approx(
        100.0 / traction.curve_peak(frame.iloc[[150]], CONTACT)[0][0], rel=1e-12)


def test_time_and_distance_to_the_target_speed_interpolate_the_crossing():
    time = np.linspace(0.0, 10.0, 101)
    frame = pd.DataFrame({"time": time, "rig.v_roller": 5.0 + 2.0 * time})  # 5 m/s, 2 m/s^2
    t, distance = traction.time_to_speed(frame, 20.0, share=0.99)  # 19.8 m/s at 7.4 s
    assert t == pytest.approx(7.4, rel=1e-12)
    assert distance == pytest.approx(5.0 * 7.4 + 7.4**2, rel=1e-12)
    assert traction.time_to_speed(frame, 100.0) == (math.inf, math.inf)


def test_slip_energy_is_force_times_slip_velocity_over_both_contacts():
    time = np.linspace(0.0, 2.0, 201)
    frame = pd.DataFrame({"time": time, "rig.creep_force": np.full(201, 300.0),
                          "rig.v_wheel": np.full(201, 10.5), "rig.v_roller": np.full(201, 10.0)})
    assert traction.slip_energy(frame) == pytest.approx(2 * 300.0 * 0.5 * 2.0, rel=1e-12)


def test_torque_ripple_is_the_rms_about_the_moving_mean():
    time = np.arange(0.0, 1.0, 1e-4)
    frame = pd.DataFrame({"time": time, "motor.T_e": 50.0 + 3.0 * np.sin(2 * np.pi * 1000.0 * time)})
    assert traction.torque_ripple(frame) == pytest.approx(3.0 / math.sqrt(2.0), rel=0.02)
    steady = pd.DataFrame({"time": time, "motor.T_e": 50.0 + 0.0 * time})
    assert traction.torque_ripple(steady) == pytest.approx(0.0, abs=1e-9)


def _run_table(time, v_roller, utilisation):
    """A run: the train at ``v_roller``, the contact at ``utilisation`` of the curve's peak."""
    frame = _table(time, 13.0, np.where((time > 1.0) & (time <= 2.0), 0.08, 0.55))
    peak, _ = traction.curve_peak(frame, CONTACT)
    frame["rig.creep_force"] = utilisation * peak
    frame["rig.creepage"] = -0.01
    frame["rig.v_roller"] = v_roller
    frame["rig.v_wheel"] = v_roller * 1.01
    frame["motor.T_e"] = 50.0
    frame["controller.omega_ref"] = 600.0  # 20 m/s at the wheel surface
    return frame


def test_the_line_speed_criteria_measure_utilisation_time_ratio_and_creepage_over_the_optimum():
    time = np.round(np.arange(0.0, 12.0001, 0.01), 10)
    on = _run_table(time, np.minimum(5.0 + 2.0 * time, 20.0), 0.95)
    off = _run_table(time, np.minimum(5.0 + 1.5 * time, 20.0), 0.5)
    utilisation = CRITERIA["patch_adhesion_utilisation"]
    value = utilisation.measure(on, None, RIG, {})
    assert value == pytest.approx(0.95, rel=1e-9) and utilisation.passes(value, 0.9)
    assert not utilisation.passes(utilisation.measure(off, None, RIG, {}), 0.9)
    ratio = CRITERIA["time_to_target_ratio_to_no_control"].measure(on, off, RIG, {})
    assert ratio == pytest.approx((19.8 - 5.0) / 2.0 / ((19.8 - 5.0) / 1.5), rel=1e-9)
    over = CRITERIA["patch_creepage_over_optimum"].measure(on, None, RIG, {})
    assert over == pytest.approx(0.01 - traction.patch_creepages(on, CONTACT)[1], rel=1e-12)


@pytest.mark.slow  # (tests/line_speed/test_line_speed.py writes the report from its runs on every test run)
def test_the_line_speed_study_writes_its_report_with_both_runs(tmp_path):
    """scenarios/line-speed-study.yaml in a scratch copy of the project, cut to 2.5 s (the patch's
    first half): both runs, the figures and a report with every key figure."""
    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", "--stop-time", "2.5",
                             str(tmp_path / "scenarios" / "line-speed-study.yaml")], capture_output=True,
                            text=True)
    assert result.returncode == 0, result.stderr
    results = tmp_path / "results"
    assert (results / "line-speed-without-control.csv").is_file() and (results / "line-speed.csv").is_file()
    report = (results / "line-speed" / "report.md").read_text()
    for _, label, _ in traction.TractionFigures.ROWS:
        assert f"| {label} |" in report
    assert "PASS: adhesion utilisation in the patch" in report
    assert (results / "line-speed" / "line-speed-overview.png").stat().st_size > 10_000


def test_a_run_that_brakes_has_no_traction_figures_and_says_why():
    time = np.round(np.arange(0.0, 12.0001, 0.01), 10)
    braking = _run_table(time, np.maximum(5.0 - 0.5 * time, 2.0), 0.95)
    braking["controller.omega_ref"] = 60.0  # 2 m/s, below the start's 5 m/s
    with pytest.raises(traction.TractionError, match="target 2 m/s is not above its start speed 5 m/s"):
        traction.traction_figures(braking, CONTACT)
    cell = CRITERIA["patch_adhesion_utilisation"]
    from cosim.analysis.criteria import NotEvaluated
    with pytest.raises(NotEvaluated, match="not above its start speed"):
        cell.measure(braking, None, RIG, {})


def test_running_backwards_is_traction_too():
    time = np.round(np.arange(0.0, 12.0001, 0.01), 10)
    backwards = _run_table(time, -np.minimum(5.0 + 2.0 * time, 20.0), 0.95)
    backwards["controller.omega_ref"] = -600.0
    figures = traction.traction_figures(backwards, CONTACT)
    assert figures.time_to_target == pytest.approx((19.8 - 5.0) / 2.0, rel=1e-9)
    assert figures.patch_utilisation == pytest.approx(0.95, rel=1e-9)


def test_a_patch_the_train_meets_cruising_is_not_scored():
    """The target reached at 1 s, the patch from 1 s to 2 s: the drive asked it for nothing but
    the running resistance; the figures say n/a and the criteria hold vacuously."""
    from cosim.analysis.criteria import Vacuous
    time = np.round(np.arange(0.0, 12.0001, 0.01), 10)
    cruising = _run_table(time, np.minimum(5.0 + 20.0 * time, 20.0), 0.05)
    figures = traction.traction_figures(cruising, CONTACT)
    assert math.isnan(figures.patch_utilisation) and math.isnan(figures.patch_peak_creepage)
    for key in ("patch_adhesion_utilisation", "patch_creepage_over_optimum"):
        with pytest.raises(Vacuous, match="before the low-adhesion patch"):
            CRITERIA[key].measure(cruising, None, RIG, {})


def _study(tmp_path, runs: dict, report: dict | None = None) -> Path:
    import yaml
    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")
    study = {"name": "s", "runs": runs}
    if report:
        study["report"] = report
    path = tmp_path / "scenarios" / "study.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


@pytest.mark.parametrize("runs, report, message", [
    ({"a": "line-speed.yaml", "b": {"scenario": "line-speed.yaml", "set": {"controller.readhesion_enabled": False}}},
     None, "runs.a and runs.b would write the same CSV"),
    ({"a": "line-speed.yaml", "b": {"scenario": "line-speed.yaml", "csv": "../results/b.csv"}},
     {"kind": "line-speed", "folder": "../results/r", "without": "b", "with": "with controll"},
     "report.with: must name one of the runs (a, b), got 'with controll'"),
])
def test_a_study_whose_runs_would_collide_or_whose_report_names_no_run_is_refused_before_it_runs(
        tmp_path, runs, report, message):
    path = _study(tmp_path, runs, report)
    for command in ("validate", "run"):
        result = subprocess.run([sys.executable, "-m", "cosim.cli", command, str(path)], capture_output=True,
                                text=True)
        assert result.returncode == 2 and message in result.stderr, (command, result.stderr)
    assert not (tmp_path / "results").exists()  # nothing ran
