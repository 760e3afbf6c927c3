"""The paper scenario exported as SSP 1.0 (``cosim export --format ssp``, cosim.interop.ssp) runs
unchanged in libcosim and in Ecos, its time-varying inputs travelling with it as a signal-source
FMU, and each matches our master under the same coupling (Jacobi) within 1e-6 of every signal's
range, over the scenario's first 1.5 s (two speed steps, the change to the wet rail at 1.2 s)."""
import subprocess
import sys
import zipfile
from xml.etree import ElementTree

import pandas as pd
import pytest
import yaml

from scenario_util import PROJECT, write_scenario
from third_party_hosts import assert_matches, load_ecospy, run_in_ecos, run_in_libcosim

PART, STEP = 1.5, 1e-4
SIGNALS = ["rig.omega_motor", "rig.omega_roller", "rig.creepage", "rig.creep_force", "motor.T_e",
           "controller.T_e_ref", "controller.T_e_est", "controller.mu0_est"]


def cosim(*args):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True)


def _export_and_run(built_fmus, folder, stop_time):
    """paper-with-controller to ``stop_time`` on the session's FMUs: exported, and run here under Jacobi."""
    doc = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    for spec in doc["fmus"].values():
        spec["path"] = str(built_fmus[spec.pop("build")])
    doc.update(stop_time=stop_time, algorithm="jacobi")
    doc["output"].update(csv=str(folder / "ours.csv"), figures=[])
    path = write_scenario(folder, doc, "paper.yaml")
    export = cosim("export", path, "--format", "ssp", "--out", folder)
    assert export.returncode == 0, export.stderr
    assert cosim("run", "--quiet", path).returncode == 0
    return folder / "paper-with-controller.ssp", pd.read_csv(folder / "ours.csv")


@pytest.fixture(scope="module")
def exported(built_fmus, tmp_path_factory):
    return _export_and_run(built_fmus, tmp_path_factory.mktemp("ssp"), PART)


def _assert_matches(theirs: pd.DataFrame, ours: pd.DataFrame, stop_time: float = PART) -> None:
    assert_matches(theirs, ours, SIGNALS, stop_time, STEP)


def test_the_archive_holds_the_system_its_fmus_and_a_signal_source(exported):
    ssp, _ = exported
    with zipfile.ZipFile(ssp) as archive:
        names = set(archive.namelist())
        ssd = ElementTree.fromstring(archive.read("SystemStructure.ssd"))
    assert names == {"SystemStructure.ssd", "resources/ReadhesionController.fmu", "resources/TractionMotor.fmu",
                     "resources/RollerRig.fmu", "resources/SignalSource.fmu"}
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    components = {c.get("name") for c in ssd.iter(f"{{{ns['ssd']}}}Component")}
    assert components == {"signals", "controller", "motor", "rig"}
    fed = {(c.get("endElement"), c.get("endConnector")) for c in ssd.iter(f"{{{ns['ssd']}}}Connection")
           if c.get("startElement") == "signals"}
    assert fed == {("controller", "omega_ref"), ("rig", "mu0"), ("rig", "B")}  # the scenario's step inputs


def test_libcosim_runs_the_archive_as_our_master_runs_the_scenario_under_jacobi(exported):
    ssp, ours = exported
    _assert_matches(run_in_libcosim(ssp, PART, STEP, SIGNALS), ours)


def test_ecos_runs_the_archive_as_our_master_runs_the_scenario_under_jacobi(exported):
    try:
        load_ecospy()
    except (ImportError, OSError) as exc:  # not installed, or its TBB library missing
        pytest.skip(f"ecospy: {exc}")
    ssp, ours = exported
    _assert_matches(run_in_ecos(ssp, PART, STEP, SIGNALS), ours)


def test_a_scenario_with_events_is_refused_naming_the_key(built_fmus, tmp_path):
    doc = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    for spec in doc["fmus"].values():
        spec["path"] = str(built_fmus[spec.pop("build")])
    doc["events"] = [{"time": 0.1, "variable": "rig.mu0", "action": "override", "value": 0.2}]
    result = cosim("export", write_scenario(tmp_path, doc), "--format", "ssp", "--out", tmp_path)
    assert result.returncode == 2 and "events: an SSP has no events" in result.stderr


@pytest.mark.slow
def test_the_whole_paper_scenario_runs_in_both_hosts_as_in_our_master(built_fmus, tmp_path):
    """The same over all 3.5 s (three friction phases, seven speed steps)."""
    try:
        load_ecospy()
    except (ImportError, OSError) as exc:
        pytest.skip(f"ecospy: {exc}")
    ssp, ours = _export_and_run(built_fmus, tmp_path, 3.5)
    _assert_matches(run_in_libcosim(ssp, 3.5, STEP, SIGNALS), ours, 3.5)
    _assert_matches(run_in_ecos(ssp, 3.5, STEP, SIGNALS), ours, 3.5)
