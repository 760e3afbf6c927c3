"""The line-speed part of the robustness campaign (scenarios/robustness-line-speed.yaml), cut down to
the cases that cover each kind (the scenario, a model error, Jacobi, the motor's behaviour only)
on the native FMUs (bit for bit with the Python ones: tests/line_speed/test_native_line_speed.py,
tests/controller/test_native_speed_reference.py), with its scorecard: each case passes. And the limit that
makes the speed reference necessary: without it a model 10 % heavier than the train reads the
train's acceleration as a slip, and the drive stalls (docs/line-speed.md)."""
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from scenario_util import write_scenario

PROJECT = Path(__file__).resolve().parents[2]
CASES = ("nominal", "motor-only", "train-mass+10", "jacobi")
MOTOR_ONLY_LIMIT = {"train-mass+10-motor-only": {"controller.model_J_roller": 45.851,
                                                 "controller.speed_reference": False}}


def _campaign(folder, fmus, cases):
    scenario = yaml.safe_load((PROJECT / "scenarios" / "line-speed.yaml").read_text())
    for spec in scenario["fmus"].values():
        spec["path"] = str(fmus[Path(spec["path"]).stem])
        spec.pop("build")
    scenario["stop_time"] = 11.0  # past the target with and without control (6.5 s and 9.4 s)
    write_scenario(folder, scenario, "line-speed.yaml")
    campaign = yaml.safe_load((PROJECT / "scenarios" / "robustness-line-speed.yaml").read_text())
    campaign["cases"] = cases
    campaign["scorecard"].pop("cases", None)
    return write_scenario(folder, campaign, "robustness-line-speed.yaml")


def _scorecard(folder, fmus, cases):
    path = _campaign(folder, fmus, cases)
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--workers", "2", "--out",
                             str(folder / "out"), "--quiet"], capture_output=True, text=True)
    assert "Traceback" not in result.stderr
    return result, pd.read_csv(folder / "out" / "scorecard.csv", keep_default_na=False).set_index("case")


@pytest.fixture(scope="module")
def fmus(built_fmus, native_fmus):
    return {**built_fmus, **native_fmus}


def test_each_line_speed_case_passes_every_criterion(tmp_path, fmus):
    campaign = yaml.safe_load((PROJECT / "scenarios" / "robustness-line-speed.yaml").read_text())
    result, card = _scorecard(tmp_path, fmus, {name: campaign["cases"][name] for name in CASES})
    assert list(card.index) == list(CASES)
    assert result.returncode == 0, result.stdout
    assert card["passed"].all()
    assert (card["patch_adhesion_utilisation"] >= 0.9).all()
    assert (card["time_to_target_ratio_to_no_control"] < 0.99).all()


def test_without_the_speed_reference_a_heavier_model_stalls_the_train(tmp_path, fmus):
    result, card = _scorecard(tmp_path, fmus, MOTOR_ONLY_LIMIT)
    row = card.loc["train-mass+10-motor-only"]
    assert result.returncode == 1
    assert row["patch_adhesion_utilisation"] < 0.2  # the limit collapsed: the drive gives next to nothing
    assert row["time_to_target_ratio_to_no_control"] == float("inf")  # the train never gets there


def test_a_speed_reference_with_nothing_connected_is_refused_before_the_run(tmp_path, fmus):
    """speed_reference on and omega_roller driven by nothing: the controller would read a train at
    standstill (and stall the drive); the scenario is refused by name, before anything runs."""
    from cosim.problems import ScenarioError
    from cosim.scenario.load import load_scenario
    scenario = yaml.safe_load((PROJECT / "scenarios" / "line-speed.yaml").read_text())
    for spec in scenario["fmus"].values():
        spec["path"] = str(fmus[Path(spec["path"]).stem])
        spec.pop("build")
    scenario["connections"] = [c for c in scenario["connections"] if c["to"] != "controller.omega_roller"]
    path = write_scenario(tmp_path, scenario, "no-reference.yaml")
    with pytest.raises(ScenarioError, match=r"fmus.controller.parameters.speed_reference: is true, so controller "
                                            r"reads omega_roller, which is not connected"):
        load_scenario(path)
    scenario["fmus"]["controller"]["parameters"]["speed_reference"] = False
    off = load_scenario(write_scenario(tmp_path, scenario, "motor-only.yaml"))  # off: not read, nothing to say
    assert not [w for w in off.warnings if "omega_roller" in w]
