"""Our master runs FMI 3.0 co-simulation FMUs beside FMI 2.0 ones (issue 29, item 3).

scenarios/paper-fmi3-controller.yaml is the paper scenario with the FMI 3.0 native controller and
the FMI 2.0 native motor and rig. The same C model is behind both interfaces (docs/native.md,
"FMI 3.0"), the master gives it the same doubles in the same order, and the Python loop's results
equal the compiled loop's to the bit (tests/master/test_compiled_loop.py): so its CSV is the all-FMI-2.0
native run's, to the byte.
"""
from pathlib import Path

import pytest
import yaml

from cosim.fmu.native_build import build_all_native
from cosim.master.run import run_scenario
from cosim.master.summary import what_ran
from scenario_util import PROJECT, write_scenario

SCENARIOS = PROJECT / "scenarios"


@pytest.fixture(scope="module")
def fmi3_controller(native_fmus, tmp_path_factory):
    """The FMI 3.0 native controller, built from the working tree (after native_fmus: its compiler check)."""
    out = tmp_path_factory.mktemp("fmi3-controller")
    ((path, _),) = build_all_native(out, ["ReadhesionController"], fmi_version=3)
    return path


def _document(name: str, paths: dict, csv: Path, **changes) -> dict:
    doc = yaml.safe_load((SCENARIOS / name).read_text())
    for instance, spec in doc["fmus"].items():
        spec["path"] = str(paths[instance])
        spec.pop("build")
    doc["output"]["csv"] = str(csv)
    doc.update(changes)
    return doc


def test_the_scenario_is_the_paper_scenario_with_the_fmi3_controller_and_the_fmi2_native_plant():
    mixed = yaml.safe_load((SCENARIOS / "paper-fmi3-controller.yaml").read_text())
    paper = yaml.safe_load((SCENARIOS / "paper-with-controller.yaml").read_text())
    assert [mixed["fmus"][n]["path"] for n in ("controller", "motor", "rig")] == [
        "../fmus/native-fmi3/ReadhesionController.fmu", "../fmus/native/TractionMotor.fmu",
        "../fmus/native/RollerRig.fmu"]
    for doc in (mixed, paper):
        for spec in doc["fmus"].values():
            spec.pop("path")
        for key in ("name", "description"):
            doc.pop(key)
        doc["output"].pop("csv")
    assert mixed == paper


def test_the_fmi3_controller_beside_the_fmi2_plant_gives_the_all_fmi2_native_csv_to_the_byte(
        native_fmus, fmi3_controller, tmp_path):
    plant = {"motor": native_fmus["TractionMotor"], "rig": native_fmus["RollerRig"]}
    fmi2 = _document("paper-with-controller.yaml", {**plant, "controller": native_fmus["ReadhesionController"]},
                     tmp_path / "fmi2.csv")
    mixed = _document("paper-fmi3-controller.yaml", {**plant, "controller": fmi3_controller},
                      tmp_path / "mixed.csv")
    reference = run_scenario(write_scenario(tmp_path, fmi2, "fmi2.yaml"), progress=False)
    run = run_scenario(write_scenario(tmp_path, mixed, "mixed.yaml"), progress=False)
    assert reference.status.completed and run.status.completed, (reference.status.message, run.status.message)
    assert run.scenario.fmus["controller"].model_description.fmiVersion == "3.0"
    assert run.status.rows == reference.status.rows == 35001
    assert run.csv.read_bytes() == reference.csv.read_bytes()
    assert run.status.loop == "python"
    assert "controller is an FMI 3.0 FMU; the compiled loop calls FMI 2.0 only" in run.status.loop_note
    line = what_ran(run.scenario, run.status.loop, run.status.loop_note)
    assert line.startswith("ran: controller native (C) FMI 3.0, motor native (C), rig native (C); loop Python "
                           "(controller is an FMI 3.0 FMU; the compiled loop calls FMI 2.0 only)")


def test_an_fmi3_fmu_in_a_process_of_its_own_runs_as_in_the_masters_process(native_fmus, fmi3_controller, tmp_path):
    plant = {"motor": native_fmus["TractionMotor"], "rig": native_fmus["RollerRig"]}
    runs = []
    for own in (False, True):
        doc = _document("paper-fmi3-controller.yaml", {**plant, "controller": fmi3_controller},
                        tmp_path / f"own-{own}.csv", stop_time=0.05, algorithm="jacobi")
        if own:
            doc["fmus"]["controller"]["process"] = "own"
        runs.append(run_scenario(write_scenario(tmp_path, doc, f"own-{own}.yaml"), progress=False))
    assert all(r.status.completed for r in runs), [r.status.message for r in runs]
    assert runs[0].csv.read_bytes() == runs[1].csv.read_bytes()
