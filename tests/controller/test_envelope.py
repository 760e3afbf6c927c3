"""The envelope mode of the campaign (cosim.sweep.envelope, cosim.sweep.pass_rates): the generator
draws the same cases for the same seed, every value inside its range, cases the scenario loader
accepts; Wilson's interval; and a 10-case envelope run end to end (all native, the paper scenario
shortened), its pass rates, its drawn cases' table, and one case rerun alone with --case."""
import math
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from cosim.sweep import envelope
from cosim.sweep.pass_rates import wilson_interval
from scenario_util import write_scenario

PROJECT = Path(__file__).resolve().parents[2]
DRAWS = envelope.draws({"samples": 400, "seed": 7}, stop_time=3.5)


def test_the_same_seed_draws_the_same_cases_and_case_i_does_not_depend_on_the_count():
    assert envelope.draws({"samples": 400, "seed": 7}, 3.5) == DRAWS
    assert envelope.draws({"samples": 5, "seed": 7}, 3.5) == DRAWS[:5]
    assert envelope.draws({"samples": 5, "seed": 8}, 3.5) != DRAWS[:5]
    assert [d.name for d in DRAWS[:3]] == ["env-001", "env-002", "env-003"]


def _inside(value, bounds):
    return bounds[0] <= value <= bounds[1]


def test_every_drawn_value_is_inside_its_range():
    ranges = envelope.RANGES
    for d in DRAWS:
        assert all(_inside(d.factors[k], ranges[k]) for k in envelope.MODEL_FACTORS), d
        assert _inside(d.controller_step, ranges["controller_step"])
        assert round(d.controller_step / envelope.STEP_QUANTUM, 9).is_integer()
        assert round(3.5 / d.controller_step, 6).is_integer()  # the master refuses a step that does not divide the run
        assert d.plant_step in ranges["plant_steps"] and d.coupling in envelope.COUPLINGS
        assert _inside(d.mu0_low, ranges["mu0_low"]) and _inside(d.B_low, ranges["B_low"])
        assert d.drop_time == 0.0 or _inside(d.drop_time, ranges["drop_time"])
        assert math.isnan(d.recovery_time) or _inside(d.recovery_time - d.drop_time,
                                                      [r + s for r, s in zip(ranges["recovery_after"], (-1e-4, 1e-4))])
        assert _inside(d.speed_scale, ranges["speed_scale"])
    # every kind of case is drawn: with and without noise, each coupling, drops at the start, recoveries
    assert {d.coupling for d in DRAWS} == set(envelope.COUPLINGS)
    assert 0.3 < sum(d.noise_seed > 0 for d in DRAWS) / len(DRAWS) < 0.7
    assert any(d.drop_time == 0.0 for d in DRAWS) and any(not math.isnan(d.recovery_time) for d in DRAWS)


def test_a_drawn_case_keeps_the_machines_leakage_and_drops_the_friction_where_drawn():
    document = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    roles = {"controller": "controller", "motor": "motor", "rig": "rig"}
    for d in DRAWS[:50]:
        values = envelope.case_values(d, document, roles)
        for inductance in ("L_s", "L_r"):  # the plant's leakage, 0.362 - 0.361 H
            assert values[f"controller.model_{inductance}"] - values["controller.model_L_m"] == pytest.approx(0.001)
        mu0 = values["inputs.rig.mu0"]["steps"]
        low = [step for step in mu0 if step[1] == d.mu0_low]
        assert low == [[d.drop_time, d.mu0_low]] and all(step[0] < d.drop_time for step in mu0[:mu0.index(low[0])])
        assert values["rig.omega_motor_start"] == pytest.approx(2 * math.pi * d.speed_scale)


@pytest.mark.parametrize("passes, n, low, high", [(5, 10, 0.2366, 0.7634), (0, 10, 0.0, 0.2775),
                                                  (10, 10, 0.7225, 1.0), (180, 200, 0.8506, 0.9343)])
def test_wilsons_interval_is_where_the_score_test_is_at_its_95_percent_point(passes, n, low, high):
    # the ends p solve |passes/n - p| = z sqrt(p (1 - p) / n) (Wilson 1927); 0 of n gives z^2 / (n + z^2) above
    assert wilson_interval(passes, n) == pytest.approx((low, high), abs=1e-4)
    z, share = 1.959963984540054, passes / n
    for end in wilson_interval(passes, n):
        assert abs(share - end) == pytest.approx(z * math.sqrt(end * (1 - end) / n), abs=1e-7)


# ---- a 10-case envelope end to end ----------------------------------------------------

SHORT = 1.2  # [s]: the paper scenario cut to its first two speed steps and the wet rail's start


def _envelope_sweep(folder: Path, native_fmus, **changes) -> Path:
    fmus = folder / "fmus" / "native"
    fmus.mkdir(parents=True)
    for name, path in native_fmus.items():
        shutil.copy(path, fmus / path.name)
    scenario = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    for spec in scenario["fmus"].values():
        spec["path"] = str(fmus / Path(spec["path"]).name)
        spec.pop("build")
    scenario["stop_time"] = SHORT
    write_scenario(folder, scenario, "paper-with-controller.yaml")
    sweep = yaml.safe_load((PROJECT / "scenarios" / "robustness-envelope.yaml").read_text())
    # the controller in its own process left out here: its exchanges cost a blocking wake-up a step
    # (cosim/master/remote.py), which the suite's time cannot afford ten times over
    couplings = [c for c in envelope.COUPLINGS if c != "own-process"]
    sweep["envelope"].update({"samples": 10, "ranges": {"drop_time": [0.05, 1.0], "recovery_after": [0.05, 0.2],
                                                        "couplings": couplings}}, **changes)
    return write_scenario(folder, sweep, "envelope.yaml")


def _sweep(*args):
    return subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", *map(str, args), "--quiet"],
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def envelope_run(tmp_path_factory, native_fmus):
    folder = tmp_path_factory.mktemp("envelope")
    path = _envelope_sweep(folder, native_fmus)
    return path, folder / "out", _sweep(path, "--workers", "2", "--out", folder / "out")


def test_a_10_case_envelope_runs_every_case_three_ways_and_reports_its_pass_rates(envelope_run):
    path, out, result = envelope_run
    assert result.returncode in (0, 1) and "Traceback" not in result.stderr, result.stderr
    assert "30 cases" in result.stdout and "## Pass rates" in result.stdout
    assert "0 invalid" in result.stdout  # every drawn case is one the scenario loader accepts
    assert (pd.read_csv(out / "summary.csv")["status"] == "completed").all()
    card = pd.read_csv(out / "scorecard.csv", keep_default_na=False)
    assert list(card["case"]) == [f"env-{i:03d}" for i in range(1, 11)]
    assert (card["oracle"] != "").all()  # each case has its oracle's run
    drawn = pd.read_csv(out / "envelope-cases.csv")
    assert list(drawn["case"]) == list(card["case"])
    md = (out / "scorecard.md").read_text()
    overall = [c.strip() for c in next(line for line in md.splitlines() if line.startswith("| every criterion |")).split("|")]
    verdicts = card[[c for c in card.columns if c.endswith("_pass")]]
    all_passed = int((verdicts == "True").all(axis=1).sum())  # n/e counts against
    none_failed = int((verdicts != "False").all(axis=1).sum())  # n/e of any kind forgiven
    assert overall[3] == "10" and all_passed <= int(overall[2]) <= none_failed


def test_the_envelope_draws_a_few_traces_of_each_group_of_what_failed(envelope_run):
    from cosim.sweep.scorecard import TRACES_PER_GROUP

    _, out, _ = envelope_run
    md = (out / "scorecard.md").read_text()
    section = md.split("## Failing cases by what failed\n\n", 1)[1].split("\n\n", 1)[0]  # its list, up to a blank line
    groups = [line for line in section.splitlines() if line.startswith("- ")]
    expected = {case for line in groups for case in line.split("): ", 1)[1].split(", ")[:TRACES_PER_GROUP]}
    assert {p.stem for p in (out / "traces").glob("*.png")} == expected


def test_case_reruns_one_drawn_case_alone_and_it_is_the_same_run(envelope_run):
    path, out, _ = envelope_run
    card = pd.read_csv(out / "scorecard.csv", keep_default_na=False).set_index("case")
    before = {run: (out / "cases" / card.loc["env-004", run] / "result.csv").read_bytes()
              for run in ("with_control", "without_control", "oracle")}
    result = _sweep(path, "--out", out, "--case", "env-004", "--rerun", "--workers", "1")
    assert "3 cases" in result.stdout and "3 to run" in result.stdout, result.stdout + result.stderr
    assert {run: (out / "cases" / card.loc["env-004", run] / "result.csv").read_bytes() for run in before} == before
    assert list(pd.read_csv(out / "scorecard.csv")["case"]) == ["env-004"]


def test_an_unknown_case_and_a_reversed_range_are_one_line_each(tmp_path, native_fmus, envelope_run):
    path, out, _ = envelope_run
    unknown = _sweep(path, "--out", out, "--case", "env-040")
    assert unknown.returncode == 2 and "--case env-040" in unknown.stderr and len(unknown.stderr.splitlines()) == 1
    reversed_range = _envelope_sweep(tmp_path, native_fmus)
    document = yaml.safe_load(reversed_range.read_text())
    document["envelope"]["ranges"]["mu0_low"] = [0.2, 0.1]
    reversed_range.write_text(yaml.safe_dump(document))
    result = _sweep(reversed_range)
    assert result.returncode == 2 and "envelope.ranges.mu0_low" in result.stderr, result.stderr
    assert len(result.stderr.splitlines()) == 1

