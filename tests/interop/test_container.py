"""The plant as one FMU (``cosim export --format container``, cosim.interop.container): the motor
and the rig in fmu-manipulation-toolbox's container, stepped in the scenario's Gauss-Seidel order,
give our master's run of the three FMUs, and every FMU passes the toolbox's FMI 2.0 checker."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from scenario_util import plant_step_document, write_scenario

#: the toolbox's command, beside the interpreter that runs the tests (found with the venv not activated too)
FMUTOOL = str(Path(sys.executable).with_name("fmutool"))

pytest.importorskip("fmu_manipulation_toolbox")


def cosim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd)


@pytest.fixture(scope="module")
def exported(built_fmus, tmp_path_factory):
    """plant-step (controller, motor, rig; Gauss-Seidel), run as it is and with its plant exported."""
    folder = tmp_path_factory.mktemp("container")
    doc = plant_step_document(built_fmus)
    doc["output"]["csv"] = str(folder / "three.csv")
    path = write_scenario(folder, doc)
    assert cosim("run", "--quiet", path).returncode == 0
    export = cosim("export", path, "--format", "container", "--out", folder / "export")
    assert export.returncode == 0, export.stderr
    run = cosim("run", "--quiet", folder / "export" / "scenario.yaml")
    assert run.returncode == 0, run.stderr
    return folder, run


def test_the_plant_container_gives_the_gauss_seidel_run_of_the_three_fmus(exported):
    """Every recorded signal within 1e-9 of its range (the same arithmetic, in the same order:
    what is left is the container's own copying of doubles, measured 0 to 4e-12)."""
    folder, _ = exported
    three = pd.read_csv(folder / "three.csv")
    container = pd.read_csv(folder / "three-container.csv")
    container.columns = [c.removeprefix("plant.") for c in container.columns]
    assert len(container) == len(three) == 401
    # the rig's torque inputs are the container's internal links (their values are motor.T_e's)
    assert set(three.columns) - set(container.columns) == {"rig.T_e", "rig.T_e_mean", "rig.T_e_start"}
    for column in set(three.columns) & set(container.columns):
        reference, test = three[column].to_numpy(), container[column].to_numpy()
        scale = max(np.ptp(reference), 1e-12)
        assert np.max(np.abs(test - reference)) <= 1e-9 * scale, column
    assert np.ptp(three["rig.creepage"]) > 0.1  # the wheel slips: the case does something


def test_cosim_compare_of_the_run_and_its_container_run_hints_the_rename_and_passes_with_it(exported):
    """Issue 27: the container's plant.rig.* columns failed as missing, with no word of the prefix."""
    folder, _ = exported
    files = (folder / "three.csv", folder / "three-container.csv")
    plain = cosim("compare", *files)
    assert plain.returncode == 1
    assert ("FAIL  rig.creepage  missing in the test file (the test file has plant.rig.creepage: "
            "--rename plant.rig.=rig.)") in plain.stdout
    internal = ("--exclude", "rig.T_e*")  # the container's internal links: not among its outputs
    renamed = cosim("compare", *files, "--rename", "plant.rig.=rig.", "--rename", "plant.motor.=motor.", *internal)
    assert renamed.returncode == 0, renamed.stdout
    assert "FAIL" not in renamed.stdout and "missing" not in renamed.stdout


def test_the_exported_scenario_reads_the_plant_through_its_roles(exported):
    folder, run = exported
    document = yaml.safe_load((folder / "export" / "scenario.yaml").read_text())
    assert document["roles"] == {"rig": "plant.rig", "controller": "controller", "motor": "plant.motor"}
    assert set(document["fmus"]) == {"controller", "plant"}
    assert "peak |creepage|" in run.stdout  # the summary's key figures, through the roles


def test_a_container_of_instances_with_different_steps_is_refused(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    doc["fmus"]["rig"]["step"] = 5e-5
    doc["output"]["csv"] = str(tmp_path / "out.csv")
    result = cosim("export", write_scenario(tmp_path, doc), "--format", "container", "--out", tmp_path / "x")
    assert result.returncode == 2
    assert "step at different rates" in result.stderr


@pytest.mark.parametrize("name", ["TractionMotor", "RollerRig", "ReadhesionController", "container",
                                  "native TractionMotor", "native RollerRig"])
def test_every_fmu_passes_the_toolboxs_fmi_2_checker(built_fmus, exported, name, request):
    if name.startswith("native "):
        fmu = request.getfixturevalue("native_fmus")[name.split()[1]]
    else:
        fmu = exported[0] / "export" / "Plant.fmu" if name == "container" else built_fmus[name]
    result = subprocess.run([FMUTOOL, "-input", str(fmu), "-check"], capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    text = result.stdout + result.stderr
    assert "compliant with FMI-2.0" in text and "No semantic error" in text


def test_a_scenario_with_events_exports_with_its_events_on_the_container(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    doc["events"] = [{"time": 0.02, "variable": "rig.mu0", "action": "override", "value": 0.3}]
    doc["output"]["csv"] = str(tmp_path / "out.csv")
    result = cosim("export", write_scenario(tmp_path, doc), "--format", "container", "--out", tmp_path / "x")
    assert result.returncode == 0, result.stderr
    assert "rig.T_e, rig.T_e_mean, rig.T_e_start: internal links of the container" in result.stderr
    exported = yaml.safe_load((tmp_path / "x" / "scenario.yaml").read_text())
    assert exported["events"][0]["variable"] == "plant.rig.mu0"
    assert cosim("run", "--quiet", tmp_path / "x" / "scenario.yaml").returncode == 0


def test_a_native_export_has_no_python_anywhere_and_runs_in_a_c_host(tmp_path):
    """Issue 27: the container and the SSP archive packed the Python FMUs only, so a host needed Python
    (the SSP archive's signal source too, until its C twin, native/SignalSource.c)."""
    import os
    import shutil
    import zipfile

    from fmpy import read_model_description

    from fmu_util import LoadedFmu
    from scenario_util import PROJECT
    from native_lib import BARE_ENV, compile_host, has_compiler

    if not (has_compiler() and shutil.which("gcc")):
        pytest.skip("needs gcc")
    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")
    scenario = tmp_path / "scenarios" / "plant-step.yaml"
    export = cosim("export", scenario, "--format", "container", "--native", "--out", tmp_path / "export")
    assert export.returncode == 0, export.stderr
    plant = tmp_path / "export" / "Plant.fmu"
    with zipfile.ZipFile(plant) as archive:
        names = archive.namelist()
        embedded = [archive.read(n).decode() for n in names if n.startswith("resources/") and
                    n.endswith("/modelDescription.xml")]
        archive.extractall(tmp_path / "plant")
    assert len(embedded) == 2 and all('generationTool="readhesion-cosim native (C)' in md for md in embedded)
    assert not [n for n in names if n.endswith((".py", "slavemodule.txt"))], names
    document = yaml.safe_load((tmp_path / "export" / "scenario.yaml").read_text())
    assert document["fmus"]["controller"]["path"] == "../fmus/native/ReadhesionController.fmu"
    # the container in the tests' C host, nothing of Python in its environment, as fmpy steps it
    md = read_model_description(str(plant))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    host = compile_host(tmp_path)
    run = subprocess.run([str(host), str(tmp_path / "plant" / "binaries" / "linux64" / "Plant.so"),
                          (tmp_path / "plant" / "resources").as_uri(), md.guid, "30", repr(1e-4),
                          str(vr["rig.omega_wheel"]), f"{vr['motor.T_e_ref']}=100.0"],
                         capture_output=True, text=True, env=BARE_ENV)
    assert run.returncode == 0, run.stderr
    from_c = [float(v) for v in run.stdout.split()]
    loaded = LoadedFmu(plant, inputs={"motor.T_e_ref": 100.0})
    from_fmpy = []
    try:
        for k in range(30):
            loaded.set(**{"motor.T_e_ref": 100.0})
            loaded.time = k * 1e-4
            assert loaded.step(1e-4) == 0
            from_fmpy.append(loaded.get("rig.omega_wheel")[0])
    finally:
        loaded.close()
    assert from_c == from_fmpy and from_c[-1] > from_c[0]  # the wheel speeds up under 100 N.m
    # the SSP archive: the three FMUs and the signal source (the time-varying omega_ref) native, nothing said
    ssp = cosim("export", scenario, "--format", "ssp", "--native", "--out", tmp_path / "ssp")
    assert ssp.returncode == 0, ssp.stderr
    assert "Python" not in ssp.stderr
    with zipfile.ZipFile(tmp_path / "ssp" / "plant-step.ssp") as archive:
        for name in ("TractionMotor", "RollerRig", "ReadhesionController", "SignalSource"):
            with zipfile.ZipFile(archive.open(f"resources/{name}.fmu")) as fmu:
                assert f"binaries/linux64/{name}.so" in fmu.namelist() and "resources/slavemodule.txt" not in fmu.namelist()
    assert os.path.exists(tmp_path / "fmus" / "native" / "RollerRig.fmu")
