"""Building the FMUs: validity, units, start values, source hash, incremental rebuild."""
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from cosim.fmu.fmu_build import FMU_NAMES, FmuSource, build, built_digest, default_source_dir
from traction_physics.parameters import (ContactParams, FocParams, MachineParams, RigParams, speed_loop,
                                         SpeedLoopParams)
from scenario_util import copy_fmu_sources
from traction_physics.polach import TABLE1


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmpy_validation_reports_no_problem(plant_fmus, name):
    assert validate_fmu(str(plant_fmus[name])) == []


@pytest.mark.parametrize("name", FMU_NAMES)
def test_every_variable_has_a_description_and_every_real_a_unit(plant_fmus, name):
    md = read_model_description(plant_fmus[name])
    units = {u.name for u in md.unitDefinitions}
    for v in md.modelVariables:
        assert v.description, v.name
        if v.type == "Real":
            assert v.unit in units, v.name


def test_units_are_si_with_base_unit_exponents(plant_fmus):
    md = read_model_description(plant_fmus["TractionMotor"])
    base = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert (base["V"].kg, base["V"].m, base["V"].s, base["V"].A) == (1, 2, -3, -1)
    unit = {v.name: v.unit for v in md.modelVariables}
    assert unit["T_e"] == "N.m" and unit["psi_r"] == "Wb" and unit["omega_motor"] == "rad/s"


def _starts(path):
    return {v.name: v.start for v in read_model_description(path).modelVariables}


def test_parameter_start_values_are_the_documented_parameter_set(plant_fmus):
    motor = _starts(plant_fmus["TractionMotor"])
    m, f = MachineParams(), FocParams()
    for name in ("L_m", "L_s", "L_r", "R_s", "R_r"):
        assert float(motor[name]) == getattr(m, name)
    assert int(motor["pole_pairs"]) == m.pole_pairs
    for name in ("psi_r_ref", "current_bandwidth", "sample_time", "U_max", "I_max"):
        assert float(motor[name]) == getattr(f, name)
    rig = _starts(plant_fmus["RollerRig"])
    r, c, dry = RigParams(), ContactParams(), TABLE1["dry"]
    for name in ("R_wheel", "R_roller", "gear_ratio", "J_motor", "J_wheel", "J_roller", "F_N"):
        assert float(rig[name]) == getattr(r, name)
    for name in ("G", "a", "b", "C11", "creep_speed_floor"):  # prefixed: no a, b beside the inputs A, B
        assert float(rig[f"contact_{name}"]) == getattr(c, name)
    for name in ("mu0", "A", "B", "k_A", "k_S"):
        assert float(rig[name]) == getattr(dry, name)
    ctrl = _starts(plant_fmus["ReadhesionController"])
    s = SpeedLoopParams()
    for name in ("T_max", "sample_time"):
        assert float(ctrl[name]) == getattr(s, name)
    # K_p, K_i 0: derived from speed_bandwidth on the model's inertia, at the default sample
    # time the documented gains
    assert float(ctrl["K_p"]) == float(ctrl["K_i"]) == 0.0
    derived = speed_loop(float(ctrl["sample_time"]), float(ctrl["T_max"]), r.J_total,
                         float(ctrl["speed_bandwidth"]))
    assert (derived.K_p, derived.K_i) == (s.K_p, s.K_i)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_outputs_have_no_direct_feedthrough_and_are_initial_unknowns(plant_fmus, name):
    md = read_model_description(plant_fmus[name])
    outputs = [v for v in md.modelVariables if v.causality == "output"]
    assert [u.variable for u in md.outputs] == outputs
    assert all(u.dependencies == [] for u in md.outputs)
    assert {u.variable.name for u in md.initialUnknowns} == {v.name for v in outputs}
    # the initial outputs come from the parameters and the few inputs the shell says (no
    # dependency on all knowns, which a container reads as an algebraic loop at initialisation)
    parameters = {v.name for v in md.modelVariables if v.causality == "parameter"}
    initial_inputs = {"TractionMotor": {"omega_motor"}, "RollerRig": {"mu0", "k_A", "k_S", "A", "B"},
                      "ReadhesionController": {"omega_motor"}, "OracleController": set()}[name]
    for unknown in md.initialUnknowns:
        assert {v.name for v in unknown.dependencies} == parameters | initial_inputs, unknown.variable.name


@pytest.mark.parametrize("name", FMU_NAMES)
def test_fmu_records_the_hash_of_its_sources(built_fmus, name):
    digest = FmuSource(name, default_source_dir()).digest()
    md = read_model_description(built_fmus[name])
    assert md.version.endswith(f"+src.{digest}")
    assert digest in md.description
    assert built_digest(built_fmus[name]) == digest


def test_bundled_modules_carry_the_hash_and_no_unhashed_import_remains(built_fmus):
    path = built_fmus["RollerRig"]
    digest = built_digest(path)
    with zipfile.ZipFile(path) as archive:
        names = archive.namelist()
        module = archive.read("resources/slavemodule.txt").decode().strip()
        script = archive.read(f"resources/{module}.py").decode()
        support = archive.read(f"resources/fmu_support_{digest}.py").decode()
    assert module == f"RollerRig_{digest}"
    assert f"resources/traction_physics_{digest}/polach.py" in names
    assert all(f"resources/{m}_{digest}.py" in names for m in ("fmu_support", "fmu_description", "sample_clock"))
    assert "from traction_physics." not in script and "from fmu_support " not in script
    assert f"from fmu_description_{digest} import" in support and f"from sample_clock_{digest} import" in support
    assert "from fmu_description " not in support and "from sample_clock " not in support
    assert f"from traction_physics_{digest}.mechanics import" in script


def test_build_skips_up_to_date_fmus_and_rebuilds_changed_ones(tmp_path):
    source = copy_fmu_sources(tmp_path / "src")
    out = tmp_path / "fmus"
    first, rebuilt = build("RollerRig", out, source)
    assert rebuilt
    mtime = first.stat().st_mtime_ns
    _, rebuilt = build("RollerRig", out, source)
    assert not rebuilt and first.stat().st_mtime_ns == mtime
    # a change in a bundled physics file changes the hash and forces a rebuild
    polach = source / "traction_physics" / "polach.py"
    polach.write_text(polach.read_text() + "\n# changed\n")
    old_digest = built_digest(first)
    _, rebuilt = build("RollerRig", out, source)
    assert rebuilt and built_digest(first) != old_digest
    # the motor does not bundle anything that changed... but it does bundle physics:
    # a change to another FMU's script leaves this one alone
    script = source / "TractionMotor.py"
    script.write_text(script.read_text() + "\n# changed\n")
    _, rebuilt = build("RollerRig", out, source)
    assert not rebuilt


def test_unknown_fmu_name_is_a_clear_error(tmp_path):
    from cosim.errors import InputError
    with pytest.raises(InputError, match="Nonexistent.py does not exist"):
        build("Nonexistent", tmp_path)


@pytest.mark.parametrize("name", FMU_NAMES)
def test_every_variable_is_documented_in_docs_fmus_md(built_fmus, name):
    from pathlib import Path
    text = (Path(__file__).resolve().parents[2] / "docs" / "fmus.md").read_text()
    section = text.split(f"### {name}\n", 1)[1].split("\n### ", 1)[0]
    for v in read_model_description(built_fmus[name]).modelVariables:
        assert f"| `{v.name}` |" in section, f"{name}.{v.name} missing from docs/fmus.md"


@pytest.mark.parametrize("name", FMU_NAMES)
def test_the_model_description_names_author_license_and_a_default_experiment(plant_fmus, name):
    md = read_model_description(plant_fmus[name])
    assert md.author and md.license == "MIT"
    experiment = md.defaultExperiment
    assert (experiment.startTime, experiment.stopTime, experiment.stepSize) == ("0.0", "3.5", "0.0001")


def test_variances_have_the_unit_of_their_quantity_squared(built_fmus):
    md = read_model_description(built_fmus["ReadhesionController"])
    unit = {v.name: v.unit for v in md.modelVariables}
    assert (unit["q_current"], unit["r_current"], unit["q_flux"], unit["q_force"]) == ("A2", "A2", "Wb2", "N2")
    assert unit["q_speed"] == unit["r_speed"] == unit["q_slip"] == "rad2/s2"
    base = {u.name: u.baseUnit for u in md.unitDefinitions}
    assert (base["rad2/s2"].rad, base["rad2/s2"].s) == (2, -2)
    described = {v.name: v.description for v in md.modelVariables}
    assert "[(rad/s)^2]" in described["q_speed"] and "rad/s^2" not in described["q_speed"]


@pytest.mark.parametrize("name", FMU_NAMES)
def test_every_unit_defined_is_used_by_a_real_variable(plant_fmus, name):
    md = read_model_description(plant_fmus[name])
    used = {v.unit for v in md.modelVariables if v.type == "Real"}
    assert {u.name for u in md.unitDefinitions} == used


@pytest.mark.parametrize("name", ["TractionMotor", "RollerRig", "ReadhesionController"])
def test_no_two_variable_names_differ_only_by_case(plant_fmus, name):
    """Some hosts fold case (a Windows file of signals, Modelica tools' lookups): the rig's contact
    semi-axes are contact_a and contact_b beside its Polach inputs A and B."""
    from fmpy import read_model_description

    names = [v.name for v in read_model_description(str(plant_fmus[name])).modelVariables]
    folded = {}
    for n in names:
        folded.setdefault(n.lower(), []).append(n)
    assert [group for group in folded.values() if len(group) > 1] == []
