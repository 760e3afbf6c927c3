"""Every scenario check: the one-line message that names file and key, and exit code 2."""

import pytest
from click.testing import CliRunner

from cosim.cli import main
from scenario_util import PROJECT, plant_step_document, write_scenario


def validate(path):
    result = CliRunner().invoke(main, ["validate", str(path)])
    return result.exit_code, result.stderr


def mutated(built_fmus, mutate):
    doc = plant_step_document(built_fmus)
    mutate(doc)
    return doc


def _connect(doc, source, target):
    doc["connections"].append({"from": source, "to": target})


CASES = {
    "unknown top-level key": (lambda d: d.update(stpo_time=1.0),
                              "(top level): unknown key 'stpo_time' (did you mean 'stop_time'?)"),
    "unknown nested key": (lambda d: d["fmus"]["motor"].update(stpe=1e-4),
                           "fmus.motor: unknown key 'stpe' (did you mean 'step'?)"),
    "unknown instance": (lambda d: _connect(d, "motr.T_e", "rig.T_e_start"),
                         "connections[11].from: unknown instance 'motr' (did you mean 'motor'?)"),
    "unknown variable": (lambda d: _connect(d, "motor.T_ee", "rig.T_e_start"),
                         "connections[11].from: motor has no variable 'T_ee' (did you mean 'T_e'?)"),
    "connection from an input": (lambda d: d["connections"].__setitem__(1, {"from": "motor.T_e_ref", "to": "rig.T_e"}),
                                 "connections[1].from: motor.T_e_ref is an input, not an output"),
    "connection into an output": (lambda d: _connect(d, "motor.T_e", "rig.omega_motor"),
                                  "connections[11].to: rig.omega_motor is an output, not an input"),
    "type mismatch": (lambda d: d["connections"].__setitem__(0, {"from": "controller.readhesion_active",
                                                                 "to": "motor.T_e_ref"}),
                      "connections[0].to: type mismatch: controller.readhesion_active is Boolean, "
                      "motor.T_e_ref is Real"),
    "two sources into one input": (lambda d: _connect(d, "controller.T_e_ref", "rig.T_e"),
                                   "rig.T_e: driven by two sources: a connection from motor.T_e and "
                                   "a connection from controller.T_e_ref"),
    "signal and connection into one input": (lambda d: d["inputs"].update({"rig.T_e": 3.0}),
                                             "rig.T_e: driven by two sources"),
    "zero step": (lambda d: d["fmus"]["motor"].update(step=0.0), "fmus.motor.step: must be > 0, got 0.0"),
    "negative step": (lambda d: d["fmus"]["rig"].update(step=-1e-4), "fmus.rig.step: must be > 0, got -0.0001"),
    "step not a multiple of the base step": (lambda d: (d.update(base_step=5e-5),
                                                        d["fmus"]["motor"].update(step=1.25e-4)),
                                             "fmus.motor.step: 0.000125 s is not an integer multiple "
                                             "of the base step 5e-05 s"),
    "step that does not divide the run": (lambda d: d["fmus"]["controller"].update(step=3e-4),
                                          "fmus.controller.step: 0.0003 s does not divide the run"),
    "output interval not a multiple of the base step": (lambda d: d["output"].update(interval=1.5e-4),
                                                        "output.interval: 0.00015 s is not a multiple of the base step"),
    "stop before start": (lambda d: d.update(start_time=0.5, stop_time=0.1),
                          "stop_time: must be after start_time (0.5 s), got 0.1 s"),
    "signal on an output": (lambda d: d["inputs"].update({"rig.omega_motor": 1.0}),
                            "inputs.rig.omega_motor: rig.omega_motor is an output: signals drive only "
                            "inputs and tunable parameters"),
    "signal on a fixed parameter": (lambda d: d["inputs"].update({"rig.F_N": 4000.0}),
                                    "inputs.rig.F_N: rig.F_N is a fixed parameter"),
    "unknown parameter": (lambda d: d["fmus"]["rig"]["parameters"].update(F_n=5000.0),
                          "fmus.rig.parameters.F_n: rig has no variable 'F_n' (did you mean 'F_N'?)"),
    "parameter of the wrong type": (lambda d: d["fmus"]["controller"]["parameters"].update(readhesion_enabled=1.0),
                                    "fmus.controller.parameters.readhesion_enabled: readhesion_enabled is "
                                    "Boolean: expected true or false, got 1.0"),
    "wrong type of a key": (lambda d: d.update(stop_time="soon"), "stop_time: expected a number, got 'soon'"),
    "unknown algorithm": (lambda d: d.update(algorithm="gauss"),
                          "algorithm: expected one of 'gauss-seidel', 'jacobi', got 'gauss'"),
    "order missing an instance": (lambda d: d.update(order=["controller", "motor"]),
                                  "order: must list every instance; missing rig"),
    "missing FMU file": (lambda d: d["fmus"]["motor"].update(path="nowhere/Motor.fmu"),
                         "fmus.motor.path: FMU file nowhere/Motor.fmu not found"),
    "output pattern matching nothing": (lambda d: d["output"].update(variables=["rig.omega_rolller"]),
                                        "output.variables[0]: 'rig.omega_rolller' matches no variable "
                                        "(did you mean 'rig.omega_roller'?)"),
    "event on an output": (lambda d: d.update(events=[{"time": 0.01, "variable": "rig.creepage",
                                                       "action": "override", "value": 1.0}]),
                           "events[0].variable: rig.creepage is an output"),
    "steps not increasing": (lambda d: d["inputs"].update({"controller.omega_ref": {"steps": [[0.0, 1.0], [0.0, 2.0]]}}),
                             "inputs.controller.omega_ref: PiecewiseConstant times must be strictly increasing"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_each_problem_is_one_line_naming_file_and_key_with_exit_code_2(built_fmus, tmp_path, case):
    mutate, expected = CASES[case]
    path = write_scenario(tmp_path, mutated(built_fmus, mutate))
    code, err = validate(path)
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"cosim: error: {path}: ")
    assert expected in lines[0]
    assert "Traceback" not in err


def test_unconnected_input_is_a_warning_not_an_error(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    doc["connections"] = [c for c in doc["connections"] if c["to"] != "rig.T_e_start"]
    code, err = validate(write_scenario(tmp_path, doc))
    assert code == 0
    assert "warning" in err and "rig.T_e_start is not connected and has no signal" in err


def test_every_problem_is_reported_not_only_the_first(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    doc["fmus"]["motor"]["step"] = 3e-4
    _connect(doc, "motor.T_ee", "rig.T_e_start")
    code, err = validate(write_scenario(tmp_path, doc))
    assert code == 2
    lines = err.strip().splitlines()
    assert len(lines) >= 2 and all(line.startswith("cosim: error: ") for line in lines)


def test_a_valid_scenario_validates(built_fmus, tmp_path):
    code, _ = validate(write_scenario(tmp_path, plant_step_document(built_fmus)))
    assert code == 0


def test_yaml_syntax_error_names_file_line_and_column(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("fmus:\n  motor: {path: a.fmu\nstop_time: 1\n")
    code, err = validate(path)
    assert code == 2 and f"{path}:3:" in err and "YAML syntax error" in err


def test_a_zip_that_is_not_an_fmu_is_refused(built_fmus, tmp_path):
    import zipfile
    fake = tmp_path / "Fake.fmu"
    with zipfile.ZipFile(fake, "w") as z:
        z.writestr("readme.txt", "not an FMU")
    doc = plant_step_document(built_fmus)
    doc["fmus"]["motor"]["path"] = str(fake)
    code, err = validate(write_scenario(tmp_path, doc))
    assert code == 2 and "is not an FMU (no modelDescription.xml)" in err


@pytest.mark.parametrize("written", ["1e-4", "1E-4", "1.0e-4", "+1e-04"])
def test_exponent_numbers_are_numbers_as_an_engineer_writes_them(built_fmus, tmp_path, written):
    """YAML 1.1 (PyYAML) reads 1e-4 as a string; a scenario reads it as YAML 1.2 does, a number."""
    from cosim.scenario.model import Overrides
    from cosim.scenario.load import load_scenario

    text = write_scenario(tmp_path, plant_step_document(built_fmus)).read_text()
    text = text.replace("step: 0.0001", f"step: {written}")
    assert f"step: {written}" in text
    path = tmp_path / "exponent.yaml"
    path.write_text(text)
    scenario = load_scenario(path, Overrides())
    assert {fmu.step_ns for fmu in scenario.fmus.values()} == {100_000}
    import yaml  # and PyYAML's own loader is left as it was
    assert yaml.safe_load("a: 1e-4") == {"a": "1e-4"}


@pytest.mark.parametrize("name", sorted(p.name for p in (PROJECT / "scenarios").glob("*.yaml")))
def test_the_c_yaml_loader_reads_every_shipped_file_as_the_pure_python_one(name, monkeypatch):
    """The loader on libyaml (where PyYAML has it) gives the documents the pure-Python loader gives."""
    import yaml

    from cosim.scenario import document

    if document.SAFE_LOADER is yaml.SafeLoader:
        pytest.skip("PyYAML without libyaml here: only the pure-Python loader")
    path = PROJECT / "scenarios" / name
    with_c = document.read_document(path)

    class PureLoader(yaml.SafeLoader):
        pass

    PureLoader.yaml_implicit_resolvers = document._Loader.yaml_implicit_resolvers
    monkeypatch.setattr(document, "_Loader", PureLoader)
    assert with_c == document.read_document(path)


def test_running_a_sweep_file_says_it_is_a_sweep(tmp_path):
    from scenario_util import PROJECT

    result = CliRunner().invoke(main, ["run", str(PROJECT / "scenarios" / "robustness.yaml")])
    assert result.exit_code == 2
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "this is a sweep" in lines[0] and "cosim sweep" in lines[0], result.output


def test_loading_without_build_builds_nothing(tmp_path):
    """load_scenario(build=False) only reads: a project FMU that is missing is a problem, not a build."""
    import shutil

    from cosim.problems import ScenarioError
    from cosim.scenario.load import load_scenario
    from scenario_util import PROJECT

    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")
    with pytest.raises(ScenarioError, match="FMU file ../fmus/RollerRig.fmu not found"):
        load_scenario(tmp_path / "scenarios" / "plant-step.yaml", build=False)
    assert not (tmp_path / "fmus").exists()


def test_a_schema_error_does_not_hide_the_problems_after_it(built_fmus, tmp_path):
    """A key of the wrong type (the schema's) and a connection to a variable that does not exist
    (the resolution's) in one file: both are reported at once."""
    doc = plant_step_document(built_fmus)
    doc["description"] = 42  # the schema wants a string
    _connect(doc, "motor.T_ee", "rig.T_e_start")
    code, err = validate(write_scenario(tmp_path, doc))
    assert code == 2
    assert "description" in err and "T_ee" in err, err
    lines = err.strip().splitlines()
    assert all(line.startswith("cosim: error: ") for line in lines) and len(lines) == len(set(lines))
