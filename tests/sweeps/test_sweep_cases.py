"""Named cases in sweep files (``cases:``): each run with every grid combination, any YAML value,
a document path that may end in a new key, the case name in case.json and the summary, and
one-line errors naming the file and key for bad names. Nothing is simulated."""
import json
import math
import subprocess
import sys

import pytest

from scenario_util import plant_step_document, write_scenario

CONTROL = "controller.readhesion_enabled"
FRICTION = {"steps": [[0.0, 0.55], [0.01, 0.06]]}
EVENTS = [{"time": 0.01, "variable": "rig.k_S", "action": "override", "value": 0.3}]
CASES = {
    "nominal": {},
    "own-process": {"fmus.controller.process": "own", "algorithm": "jacobi"},
    "rates": {"fmus.controller.step": 5.0e-5, "controller.sample_time": 5.0e-5,
              "order": ["motor", "controller", "rig"]},
    "friction": {"inputs.rig.mu0": FRICTION, "events": EVENTS},
}


def _sweep_file(folder, built_fmus, **document):
    scenario = write_scenario(folder, plant_step_document(built_fmus, stop_time=0.02))
    return write_scenario(folder, {"scenario": scenario.name, **document}, "sweep.yaml")


@pytest.fixture()
def named(tmp_path, built_fmus):
    from cosim.sweep.sweep_file import load_sweep

    path = _sweep_file(tmp_path, built_fmus, grid={CONTROL: [False, True]}, cases=CASES)
    return load_sweep(path, tmp_path / "out")


def test_every_named_case_runs_with_every_grid_combination_in_file_order(named):
    assert named.case_names == tuple(CASES)
    assert [(case.name, case.values[CONTROL]) for case in named.cases] == [
        (name, on) for name in CASES for on in (False, True)]
    for case in named.cases:
        assert case.values == {**CASES[case.name], CONTROL: case.values[CONTROL]}
    assert len({case.id for case in named.cases}) == len(named.cases)


def test_a_case_value_may_be_any_yaml_value_and_a_path_may_end_in_a_new_key(named):
    documents = {(case.name, case.values[CONTROL]): case.document for case in named.cases}
    own = documents["own-process", True]
    assert own["fmus"]["controller"]["process"] == "own" and own["algorithm"] == "jacobi"
    assert own["fmus"]["controller"]["parameters"]["readhesion_enabled"] is True
    rates = documents["rates", False]
    assert rates["fmus"]["controller"]["step"] == 5.0e-5
    assert rates["fmus"]["controller"]["parameters"]["sample_time"] == 5.0e-5
    assert rates["order"] == ["motor", "controller", "rig"]
    friction = documents["friction", False]
    assert friction["inputs"]["rig.mu0"] == FRICTION  # a constant replaced by a schedule, whole
    assert friction["events"] == EVENTS  # a key the scenario has not
    nominal = documents["nominal", False]
    assert "process" not in nominal["fmus"]["controller"] and nominal["inputs"]["rig.mu0"] == 0.06
    assert "events" not in nominal
    assert nominal["algorithm"] == "gauss-seidel"


def test_the_case_name_is_in_case_json_and_in_the_summary(named):
    from cosim.sweep.cases import prepare_cases
    from cosim.sweep.runner import Outcome
    from cosim.sweep.summary import summary_table

    assert prepare_cases(named.cases) == {}  # every case's document loads
    for case in named.cases:
        plan = json.loads((case.folder / "case.json").read_text())
        assert plan["case_name"] == case.name and plan["values"] == case.values
    outcomes = {case.id: Outcome("completed", "", 1.0, {"peak_creepage": 0.1}) for case in named.cases}
    table = summary_table(named, outcomes)
    assert list(table.columns[:3]) == ["case", "case_name", CONTROL]
    assert list(table["case_name"]) == [case.name for case in named.cases]
    assert named.figure["x"] == "case_name" and named.figure["group"] == CONTROL


def test_renaming_a_case_gives_it_another_folder_and_a_sweep_without_cases_keeps_its_ids(tmp_path, built_fmus):
    from cosim.sweep.sweep_file import case_id, load_sweep

    path = _sweep_file(tmp_path, built_fmus, grid={CONTROL: [False, True]}, cases={"a": {}})
    renamed = _sweep_file(tmp_path / "..", built_fmus, grid={CONTROL: [False, True]}, cases={"b": {}})
    assert load_sweep(path).cases[0].id != load_sweep(renamed).cases[0].id
    plain = load_sweep(_sweep_file(tmp_path, built_fmus, grid={CONTROL: [False, True]}))
    assert [case.id for case in plain.cases] == [case_id(k, {CONTROL: on}) for k, on in enumerate((False, True))]
    assert all(case.name is None and "case_name" not in case.plan for case in plain.cases)
    assert plain.case_names == ()


def test_named_cases_alone_need_no_grid(tmp_path, built_fmus):
    from cosim.sweep.sweep_file import load_sweep

    sweep = load_sweep(_sweep_file(tmp_path, built_fmus, cases={"x": {"rig.mu0": 0.3}, "y": {}}))
    assert [(case.name, case.values) for case in sweep.cases] == [("x", {"rig.mu0": 0.3}), ("y", {})]


@pytest.mark.parametrize("cases, key, fragment", [
    ({"x": {"fmus.controller.proces": "own"}}, "cases.x.fmus.controller.proces",
     "fmus.controller has no key 'proces' (did you mean 'process'?)"),
    ({"x": {"algoritm": "jacobi"}}, "cases.x.algoritm", "(did you mean 'algorithm'?)"),
    ({"x": {"inputs.rig.mu00": 0.3}}, "cases.x.inputs.rig.mu00", "rig has no variable 'mu00' (did you mean 'mu0'?)"),
    ({"x": {"fmus.controller.parameters.sample_tme": 1e-4}}, "cases.x.fmus.controller.parameters.sample_tme",
     "controller has no variable 'sample_tme' (did you mean 'sample_time'?)"),
    ({"x": {"rig.mu00": 0.3}}, "cases.x.rig.mu00", "rig has no variable 'mu00'"),
    ({"x": {CONTROL: True}}, f"cases.x.{CONTROL}", "also in the grid"),
    ({"x": {"inputs.rig.mu0": 0.3, "rig.mu0": 0.2}}, "cases.x.rig.mu0", "sets the same value as inputs.rig.mu0"),
    ({"x": {"inputs.controller.omega_ref": {"value": 1.0}, "inputs.controller.omega_ref.steps[1][1]": 3.0}},
     "cases.x.inputs.controller.omega_ref.steps[1][1]", "overlaps inputs.controller.omega_ref"),
    ({"x": {"inputs.controller.omega_ref.steps[2][1]": 3.0}}, "cases.x.inputs.controller.omega_ref.steps[2][1]",
     "is a list of 2: there is no [2]"),
    ({"x": {"output.interval": 1e-3}}, "cases.x.output.interval", "output cannot be varied"),
    ({"x": {"inputs.rig.B.value": 0.3}}, "cases.x.inputs.rig.B.value", "inputs.rig.B is not a mapping"),
    ({}, "cases", "must not be empty"),
    ({"x": [1]}, "cases.x", "expected a mapping"),
], ids=["unknown-key", "unknown-top-level-key", "unknown-input", "unknown-parameter", "unknown-variable",
        "also-in-the-grid", "same-value-twice", "one-inside-the-other", "no-such-list-entry", "output",
        "not-inside-a-mapping",
        "empty", "not-a-mapping"])
def test_a_bad_case_name_is_one_line_naming_file_and_key(tmp_path, built_fmus, cases, key, fragment):
    from cosim.problems import ScenarioError
    from cosim.sweep.sweep_file import load_sweep

    path = _sweep_file(tmp_path, built_fmus, grid={CONTROL: [False, True]}, cases=cases)
    with pytest.raises(ScenarioError) as raised:
        load_sweep(path, tmp_path / "out")
    assert raised.value.problems == [str(raised.value)]
    assert str(raised.value).startswith(f"{path}: {key}: ") and fragment in str(raised.value)
    assert not (tmp_path / "out").exists()


def test_cosim_sweep_refuses_a_bad_case_name_with_exit_code_2(tmp_path, built_fmus):
    path = _sweep_file(tmp_path, built_fmus, cases={"x": {"fmus.controller.proces": "own"}})
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(path)], capture_output=True, text=True)
    assert result.returncode == 2
    assert result.stderr.startswith(f"cosim: error: {path}: cases.x.fmus.controller.proces: ")
    assert len(result.stderr.splitlines()) == 1


def test_a_case_value_the_scenario_refuses_fails_that_case_alone(tmp_path, built_fmus):
    from cosim.sweep.runner import plan_sweep
    from cosim.sweep.sweep_file import load_sweep

    sweep = load_sweep(_sweep_file(tmp_path, built_fmus, cases={"bad": {"algorithm": "jakobi"}, "good": {}}),
                       tmp_path / "out")
    plan = plan_sweep(sweep)
    bad, good = sweep.cases
    assert plan.outcomes[bad.id].status == "failed" and "algorithm" in plan.outcomes[bad.id].message
    assert math.isnan(plan.outcomes[bad.id].wall_time)
    assert [case.id for case in plan.pending] == [good.id]
