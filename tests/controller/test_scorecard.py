"""The scorecard of a sweep of named cases on synthetic case folders (small result tables written
here, no simulation): the pairing of each case's runs with and without control, the limits and
their per-case overrides, cells not evaluated with their reason, and the outputs."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from scenario_util import plant_step_document, write_scenario

CONTROL = "controller.readhesion_enabled"
DT = 1e-3
STEP = 0.15  # the speed-command step [s], 6 -> 12 rad/s, in the low phase (mu0 0.06 from 0.1 s)
RATIO = 0.1 / (3.0 * 0.2)  # the plant-step rig: R_wheel / (gear_ratio R_roller)
GAIN = 2 * 0.2 * 5000.0 / 0.895  # the roller's acceleration per unit mu0 at both contacts
BOUND = 0.9 * 6.0 * RATIO / (GAIN * 0.06)  # the physical bound on the step's t90 [s]
CRITERIA = {"low_adhesion_peak_creepage": {"limit": 0.06}, "t90_ratio_to_no_control": {"limit": 1.25},
            "t90_ratio_to_bound": {"limit": 1.3}, "speed_hold_error": {"limit": 0.01},
            "friction_estimate_error": {"limit": 0.15}, "friction_estimate_below_half": {"limit": 0.02},
            "ample_adhesion_torque_ratio": {"limit": 0.95}}
SCORECARD = {"criteria": CRITERIA,
             "cases": {"nominal": {"low_adhesion_peak_creepage": {"limit": 0.055}},
                       "noisy": {"friction_estimate_error": {"limit": 0.25}}}}
CASES = {"nominal": {}, "noisy": {"controller.noise_seed": 2}, "slow": {"controller.noise_seed": 3},
         "broken": {"controller.noise_seed": 4}}


def result(rise=0.008, peak_creepage=0.05, estimate_error=0.1, below_half_rows=0, hold_error=0.005,
           peak_torque=300.0):
    """A result table of 0.3 s: mu0 0.55 then 0.06 from 0.1 s, a speed step at 0.15 s after which
    the roller ramps to its new speed over ``rise`` (so t90 = 0.9 rise), one slip episode of
    ``peak_creepage`` ending at 0.17 s with the friction estimate ``estimate_error`` off there."""
    t = np.round(np.arange(301) * DT, 9)
    mu0 = np.where(t < 0.1 - 1e-9, 0.55, 0.06)
    command = np.where(t > STEP + 1e-9, 12.0, 6.0)
    roller = RATIO * (6.0 + 6.0 * np.clip((t - STEP) / rise, 0.0, 1.0))
    motor = command * (1 + np.where(np.isin(np.round(t / DT), [150, 300]), hold_error, 0.0))
    creepage = np.where((t > STEP) & (t <= 0.17 + 1e-9), -peak_creepage, 0.0)
    estimate = mu0.copy()
    estimate[170] = 0.06 * (1 - estimate_error)
    estimate[200:200 + below_half_rows] = 0.02
    torque = np.where(t < 0.05, peak_torque, 10.0)
    return pd.DataFrame({"time": t, "rig.mu0": mu0, "controller.omega_ref": command, "rig.omega_roller": roller,
                         "rig.omega_motor": motor, "rig.creepage": creepage, "controller.mu0_est": estimate,
                         "motor.T_e": torque})


def _sweep(folder, built_fmus, scorecard=SCORECARD, cases=CASES):
    from cosim.sweep.sweep_file import load_sweep

    scenario = write_scenario(folder, plant_step_document(built_fmus, stop_time=0.02))
    path = write_scenario(folder, {"scenario": scenario.name, "grid": {CONTROL: [False, True]}, "cases": cases,
                                   "scorecard": scorecard}, "sweep.yaml")
    return load_sweep(path, folder / "out")


def _write(case, frame):
    case.folder.mkdir(parents=True, exist_ok=True)
    frame.to_csv(case.csv, index=False)


@pytest.fixture()
def scored(tmp_path, built_fmus):
    """Four named cases with and without control: nominal (every criterion passes with its own
    limits), noisy (an estimate error the default limit fails and its own passes), slow (traction
    lost and an estimate below half for 30 ms), broken (the run with control failed)."""
    from cosim.sweep.scorecard import score_sweep
    from cosim.sweep.runner import Outcome

    sweep = _sweep(tmp_path, built_fmus)
    outcomes = {}
    for case in sweep.cases:
        on = case.values[CONTROL]
        knobs = {"nominal": {}, "noisy": {"estimate_error": 0.2},
                 "slow": {"rise": 0.012, "below_half_rows": 30}, "broken": {}}[case.name] if on else \
            {"peak_creepage": 0.3, "peak_torque": 310.0}
        _write(case, result(**knobs))
        failed = case.name == "broken" and on
        outcomes[case.id] = Outcome("failed" if failed else "completed", "the controller raised" if failed else "",
                                    1.0)
    return sweep, outcomes, score_sweep(sweep, outcomes)


def test_each_named_case_is_paired_with_its_run_without_control(scored):
    from cosim.sweep.scorecard import pairs

    sweep, outcomes, card = scored
    found = pairs(sweep, outcomes)
    assert [pair.label for pair in found] == list(CASES)
    for pair in found:
        by_id = {case.id: case for case in sweep.cases}
        assert by_id[pair.on.case_id].values[CONTROL] is True and by_id[pair.off.case_id].values[CONTROL] is False
        assert by_id[pair.on.case_id].name == by_id[pair.off.case_id].name == pair.name
    assert [row.pair.label for row in card.rows] == list(CASES)


def test_every_criterion_of_the_nominal_case_has_the_value_built_into_its_tables(scored):
    _, _, card = scored
    cells = card.rows[0].cells
    assert list(cells) == list(CRITERIA)
    assert cells["low_adhesion_peak_creepage"].value == pytest.approx(0.05)
    assert cells["low_adhesion_peak_creepage"].limit == 0.055  # the case's own limit
    assert cells["t90_ratio_to_no_control"].value == pytest.approx(1.0)
    assert cells["t90_ratio_to_bound"].value == pytest.approx(0.9 * 0.008 / BOUND)
    assert cells["speed_hold_error"].value == pytest.approx(0.005)
    assert cells["friction_estimate_error"].value == pytest.approx(0.1)
    assert cells["friction_estimate_below_half"].value == 0.0
    assert cells["ample_adhesion_torque_ratio"].value == pytest.approx(300 / 310)
    assert all(cell.passed for cell in cells.values()) and card.rows[0].passed


def test_a_cases_own_limit_replaces_the_default_and_the_others_keep_it(scored):
    _, _, card = scored
    noisy, slow = card.rows[1].cells, card.rows[2].cells
    assert noisy["friction_estimate_error"].value == pytest.approx(0.2)
    assert noisy["friction_estimate_error"].limit == 0.25 and noisy["friction_estimate_error"].passed
    assert noisy["low_adhesion_peak_creepage"].limit == 0.06  # the default
    assert slow["t90_ratio_to_no_control"].value == pytest.approx(1.5) and not slow["t90_ratio_to_no_control"].passed
    assert slow["t90_ratio_to_bound"].value == pytest.approx(0.9 * 0.012 / BOUND)
    assert slow["friction_estimate_below_half"].value == pytest.approx(0.030)
    assert not slow["friction_estimate_below_half"].passed and not card.rows[2].passed
    assert not card.passed


def test_a_case_whose_run_failed_has_every_criterion_not_evaluated_with_the_reason(scored):
    _, _, card = scored
    broken = card.rows[3]
    assert not broken.passed
    for cell in broken.cells.values():
        assert cell.passed is None and math.isnan(cell.value)
        assert cell.note == "the run with control is failed: the controller raised"


def test_a_missing_column_or_rig_parameter_or_phase_leaves_only_those_criteria_not_evaluated(tmp_path, built_fmus):
    from cosim.sweep.scorecard import score_sweep
    from cosim.sweep.runner import Outcome

    sweep = _sweep(tmp_path, built_fmus, scorecard={"criteria": CRITERIA}, cases={"nominal": {}})
    off, on = sweep.cases
    _write(on, result().drop(columns="controller.mu0_est"))
    _write(off, result().assign(**{"rig.mu0": 0.3}))  # no ample phase without control
    outcomes = {case.id: Outcome("completed", "", 1.0) for case in sweep.cases}
    cells = score_sweep(sweep, outcomes).rows[0].cells
    for key in ("friction_estimate_error", "friction_estimate_below_half"):
        assert cells[key].passed is None
        assert cells[key].note == "the result with control has no column controller.mu0_est"
    assert cells["ample_adhesion_torque_ratio"].note == "no friction phase with mu0 >= 0.5"
    assert cells["low_adhesion_peak_creepage"].passed and cells["speed_hold_error"].passed
    on.document["fmus"]["rig"]["path"] = str(tmp_path / "none.fmu")  # the FMU to read R_wheel etc. from is gone
    cells = score_sweep(sweep, outcomes).rows[0].cells
    bound = cells["t90_ratio_to_bound"]
    assert bound.passed is None and "cannot read the rig's parameters" in bound.note
    assert cells["low_adhesion_peak_creepage"].passed


def test_the_rig_parameters_come_from_the_scenario_else_from_the_fmus_start_values(built_fmus):
    from cosim.sweep.rig_parameters import RigParameters, rig_parameters

    contact = (8.08e10, 1.3e-3, 1.2e-3, 4.37)  # the rig FMU's contact defaults (ContactParams)
    document = plant_step_document(built_fmus)
    assert rig_parameters(document, "rig") == RigParameters(0.1, 3.0, 0.2, 5000.0, 0.895, *contact)
    document["fmus"]["rig"]["parameters"].update(F_N=4000.0, J_roller=1.0, contact_a=1.5e-3)
    assert rig_parameters(document, "rig") == RigParameters(0.1, 3.0, 0.2, 4000.0, 1.0, contact[0], 1.5e-3,
                                                            *contact[2:])
    assert rig_parameters({"fmus": {}}, "rig") == "the scenario has no instance 'rig'"


def test_the_scorecard_is_written_as_csv_markdown_and_a_figure(scored):
    from cosim.sweep.scorecard import write_scorecard

    sweep, _, card = scored
    csv, md, png, *traces = write_scorecard(card, sweep.folder, "cosim sweep sweep.yaml --workers 2")
    table = pd.read_csv(csv, keep_default_na=False)
    assert list(table["case"]) == list(CASES) and list(table["passed"]) == [True, True, False, False]
    assert float(table.loc[0, "low_adhesion_peak_creepage"]) == pytest.approx(0.05)
    assert float(table.loc[0, "low_adhesion_peak_creepage_limit"]) == 0.055
    assert table.loc[1, "friction_estimate_error_pass"] == "True" and table.loc[3, "speed_hold_error_pass"] == ""
    assert table.loc[3, "speed_hold_error_note"].startswith("the run with control is failed")
    text = md.read_text()
    assert "`cosim sweep sweep.yaml --workers 2`" in text and "2 of 4 cases pass every criterion" in text
    assert "| nominal | pass 5.00 % (≤ 5.50 %) | pass 1.00 |" in text
    assert "| broken | n/e | n/e |" in text and "- broken, (a) low-adhesion peak creepage: the run with control" in text
    assert "![scorecard](scorecard.png)" in text
    assert png.stat().st_size > 20_000
    # a trace figure for the case that fails a criterion; none for the broken one (nothing to draw)
    assert [path.name for path in traces] == ["slow.png"] and traces[0].stat().st_size > 20_000
    assert "- [slow](traces/slow.png)" in text


@pytest.mark.parametrize("scorecard, key, fragment", [
    ({**SCORECARD, "control": "controller.noise_seed"}, "scorecard.control", "is not a grid name"),
    ({**SCORECARD, "cases": {"nominl": {"speed_hold_error": {"limit": 0.1}}}}, "scorecard.cases.nominl",
     "not a named case (did you mean 'nominal'?)"),
    ({"criteria": {"speed_hold_error": {"limit": 0.01}}, "cases": {"noisy": {"friction_estimate_error": {"limit": 1}}}},
     "scorecard.cases.noisy.friction_estimate_error", "not in scorecard.criteria"),
    ({"criteria": {"speed_hold_eror": {"limit": 0.01}}}, "scorecard.criteria",
     "unknown key 'speed_hold_eror' (did you mean 'speed_hold_error'?)"),
    ({"criteria": {"speed_hold_error": {}}}, "scorecard.criteria.speed_hold_error", "missing required key 'limit'"),
    ({"criteria": {"low_adhesion_peak_creepage": {"limit": 0.06, "mu0_mx": 0.1}}},
     "scorecard.criteria.low_adhesion_peak_creepage", "unknown key 'mu0_mx' (did you mean 'mu0_max'?)"),
], ids=["control-not-in-grid", "unknown-case", "criterion-not-scored", "unknown-criterion", "no-limit",
        "unknown-setting"])
def test_a_bad_scorecard_section_is_one_line_naming_file_and_key(tmp_path, built_fmus, scorecard, key, fragment):
    from cosim.problems import ScenarioError

    with pytest.raises(ScenarioError) as raised:
        _sweep(tmp_path, built_fmus, scorecard=scorecard)
    assert raised.value.problems == [str(raised.value)]
    assert str(raised.value).startswith(f"{tmp_path / 'sweep.yaml'}: {key}: ") and fragment in str(raised.value)


def test_the_schema_lists_every_criterion_with_its_settings():
    from importlib import resources

    from cosim.analysis.criteria import CRITERIA as DEFINED

    schema = json.loads(resources.files("cosim.sweep").joinpath("sweep.schema.json").read_text())
    listed = schema["$defs"]["criteria"]["properties"]
    assert list(listed) == list(DEFINED)
    for key, criterion in DEFINED.items():
        assert set(listed[key]["properties"]) == {"limit", *criterion.defaults}, key
