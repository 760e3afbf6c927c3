"""The robustness campaign end to end, cut down: two of scenarios/robustness.yaml's named cases
with its scorecard, on the paper scenario shortened to 0.6 s (friction low from 0.45 s, so that the
speed step at 0.5 s is at low adhesion) by document paths, with and without control, 2 workers."""
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from cosim.analysis import metrics
from scenario_util import write_scenario

PROJECT = Path(__file__).resolve().parents[2]
SHORT = {"stop_time": 0.6, "inputs.rig.mu0.steps[1][0]": 0.2, "inputs.rig.mu0.steps[2][0]": 0.45,
         "inputs.rig.B.steps[1][0]": 0.2, "inputs.rig.B.steps[2][0]": 0.45}


def _campaign(folder, built_fmus):
    """scenarios/robustness.yaml with only nominal and noise-1, shortened, on the session's FMUs."""
    scenario = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    for spec in scenario["fmus"].values():
        spec["path"] = str(built_fmus[Path(spec["path"]).stem])
        spec.pop("build")
    write_scenario(folder, scenario, "paper-with-controller.yaml")
    campaign = yaml.safe_load((PROJECT / "scenarios" / "robustness.yaml").read_text())
    campaign["cases"] = {name: {**campaign["cases"][name], **SHORT} for name in ("nominal", "noise-1")}
    campaign["scorecard"]["cases"] = {name: campaign["scorecard"]["cases"][name] for name in campaign["cases"]}
    return write_scenario(folder, campaign, "robustness.yaml")


@pytest.fixture(scope="module")
def campaign(tmp_path_factory, built_fmus):
    folder = tmp_path_factory.mktemp("campaign")
    path = _campaign(folder, built_fmus)
    command = [sys.executable, "-m", "cosim.cli", "sweep", str(path), "--workers", "2", "--out", str(folder / "out"),
               "--quiet"]
    return command, folder / "out", subprocess.run(command, capture_output=True, text=True)


def test_the_campaign_writes_a_scorecard_row_per_case_and_its_exit_code_is_the_verdict(campaign):
    _, out, result = campaign
    assert "Traceback" not in result.stderr
    card = pd.read_csv(out / "scorecard.csv", keep_default_na=False)
    assert list(card["case"]) == ["nominal", "noise-1"]
    assert result.returncode == (0 if card["passed"].all() else 1), result.stderr
    pass_columns = [c for c in card.columns if c.endswith("_pass")]
    assert len(pass_columns) == 7 and (card[pass_columns] != "").all().all()  # every criterion evaluated
    assert "| case | (a) low-adhesion peak creepage ≤ 6.00 % |" in result.stdout
    assert "of 2 cases pass every criterion" in result.stdout
    assert (out / "scorecard.png").stat().st_size > 20_000
    assert "| nominal |" in (out / "scorecard.md").read_text()


def test_the_limits_are_the_campaign_files_and_the_values_the_runs_own(campaign):
    _, out, _ = campaign
    card = pd.read_csv(out / "scorecard.csv").set_index("case")
    assert card.loc["nominal", "low_adhesion_peak_creepage_limit"] == 0.055
    assert card.loc["noise-1", "low_adhesion_peak_creepage_limit"] == 0.06
    assert card.loc["noise-1", "friction_estimate_error_limit"] == 0.25
    assert card.loc["nominal", "friction_estimate_error_limit"] == 0.15
    for name, row in card.iterrows():
        on, off = (json.loads((out / "cases" / row[run] / "case.json").read_text())
                   for run in ("with_control", "without_control"))
        assert on["case_name"] == off["case_name"] == name
        assert on["values"]["controller.readhesion_enabled"] and not off["values"]["controller.readhesion_enabled"]
        frame = pd.read_csv(out / "cases" / row["with_control"] / "result.csv")
        assert frame["time"].iloc[-1] == pytest.approx(0.6)
        assert row["low_adhesion_peak_creepage"] == metrics.low_adhesion_peak_creepage(frame)
        assert row["speed_hold_error"] == metrics.speed_hold_error(frame)
    summary = pd.read_csv(out / "summary.csv")
    # each case without and with control, then each case by the lag-1 oracle (scorecard.oracle)
    assert list(summary["case_name"]) == ["nominal"] * 2 + ["noise-1"] * 2 + ["nominal", "noise-1"]
    assert list(summary["oracle_lag"].fillna(-1)) == [-1] * 4 + [1, 1]
    for name, row in card.iterrows():
        oracle = pd.read_csv(out / "cases" / row["oracle"] / "result.csv")
        assert row["low_adhesion_peak_creepage_oracle"] == metrics.low_adhesion_peak_creepage(oracle)


def test_a_rerun_skips_the_runs_and_scores_them_the_same(campaign):
    command, out, first = campaign
    before = (out / "scorecard.csv").read_text()
    rerun = subprocess.run(command, capture_output=True, text=True)
    assert rerun.returncode == first.returncode
    assert "6 complete and unchanged (skipped)" in rerun.stdout and "0 to run" in rerun.stdout
    assert (out / "scorecard.csv").read_text() == before
