"""The paper scenario exported as SSP 1.0 (``cosim export --format ssp``, cosim.interop.ssp) runs
unchanged in libcosim and in Ecos, its time-varying inputs travelling with it as a signal-source
FMU, and each matches our master under the same coupling (Jacobi) within 1e-6 of every signal's
range, over the scenario's first 1.5 s (two speed steps, the change to the wet rail at 1.2 s).
Exported with --native the archive has nothing of Python (the FMUs and the signal source the C
builds) and each host gives the Python archive's results to the bit."""
import io
import subprocess
import sys
import zipfile
from xml.etree import ElementTree

import pandas as pd
import pytest
import yaml

from cosim.fmu.fmu_info import NATIVE_GENERATION_TOOL
from scenario_util import PROJECT, paper_document, write_scenario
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


@pytest.fixture(scope="module")
def exported_native(native_fmus, tmp_path_factory):
    """The same scenario on the native builds, exported with --native: (the archive, the export's stderr)."""
    folder = tmp_path_factory.mktemp("ssp-native")
    path = write_scenario(folder, paper_document(native_fmus, stop_time=PART, algorithm="jacobi"), "paper.yaml")
    export = cosim("export", path, "--format", "ssp", "--native", "--out", folder)
    assert export.returncode == 0, export.stderr
    return folder / "paper-with-controller.ssp", export.stderr


@pytest.fixture(scope="module")
def in_libcosim(exported, exported_native):
    """Each archive's run in libcosim: {"python": ..., "native": ...}."""
    return {build: run_in_libcosim(ssp, PART, STEP, SIGNALS)
            for build, ssp in (("python", exported[0]), ("native", exported_native[0]))}


@pytest.fixture(scope="module")
def in_ecos(exported, exported_native):
    try:
        load_ecospy()
    except (ImportError, OSError) as exc:  # not installed, or its TBB library missing
        pytest.skip(f"ecospy: {exc}")
    return {build: run_in_ecos(ssp, PART, STEP, SIGNALS)
            for build, ssp in (("python", exported[0]), ("native", exported_native[0]))}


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


def test_libcosim_runs_the_archive_as_our_master_runs_the_scenario_under_jacobi(exported, in_libcosim):
    _assert_matches(in_libcosim["python"], exported[1])


def test_ecos_runs_the_archive_as_our_master_runs_the_scenario_under_jacobi(exported, in_ecos):
    _assert_matches(in_ecos["python"], exported[1])


def test_the_native_archive_has_nothing_of_python(exported_native):
    ssp, stderr = exported_native
    with zipfile.ZipFile(ssp) as archive:
        fmus = {n: archive.read(n) for n in archive.namelist() if n.endswith(".fmu")}
    assert sorted(fmus) == ["resources/ReadhesionController.fmu", "resources/RollerRig.fmu",
                            "resources/SignalSource.fmu", "resources/TractionMotor.fmu"]
    for name, blob in fmus.items():
        with zipfile.ZipFile(io.BytesIO(blob)) as fmu:
            root = ElementTree.fromstring(fmu.read("modelDescription.xml"))
            inside = fmu.namelist()
        assert root.get("generationTool").startswith(NATIVE_GENERATION_TOOL), name
        assert not [n for n in inside if n.startswith("resources/") or n.endswith(".py") or "pythonfmu" in n], name
    assert "Python" not in stderr  # (the export's note on Python left in the host: none is)


def test_libcosim_runs_the_native_archive_as_the_python_one_to_the_bit(exported, in_libcosim):
    pd.testing.assert_frame_equal(in_libcosim["native"], in_libcosim["python"], check_exact=True)
    _assert_matches(in_libcosim["native"], exported[1])


def test_ecos_runs_the_native_archive_as_the_python_one_to_the_bit(exported, in_ecos):
    pd.testing.assert_frame_equal(in_ecos["native"], in_ecos["python"], check_exact=True)
    _assert_matches(in_ecos["native"], exported[1])


def test_an_all_native_scenario_exported_without_native_is_told_its_signal_source_is_python(native_fmus, tmp_path):
    path = write_scenario(tmp_path, paper_document(native_fmus), "paper.yaml")
    export = cosim("export", path, "--format", "ssp", "--out", tmp_path)
    assert export.returncode == 0, export.stderr
    assert ("is the Python build, the one FMU that needs Python in the host: --native packs its C build"
            in export.stderr), export.stderr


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
