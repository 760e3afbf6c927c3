"""The all-native loop (motor, rig and the C controller) in the third-party hosts: exported as
SSP with constant inputs (so no signal-source FMU, which is a Python one, travels with it) and
run by libcosim and by Ecos in processes whose environment has no LD_PRELOAD of libpython and
no PYTHONPATH (the FMUs link only libc and libm: tests/test_native.py), each matching our
master under the same coupling (Jacobi) within 1e-6 of every signal's range. The plain C host
runs the controller with nothing of Python in its environment in tests/test_native.py."""
import os
import subprocess
import sys
import zipfile

import pandas as pd
import pytest
import yaml

from scenario_util import PROJECT, write_scenario
from ssp_hosts import assert_matches

STOP, STEP = 0.3, 1e-4
SIGNALS = ["rig.omega_motor", "rig.creepage", "rig.creep_force", "motor.T_e", "controller.T_e_ref",
           "controller.creepage_est", "controller.mu0_est", "controller.T_e_limit"]


@pytest.fixture(scope="module")
def exported(native_fmus, tmp_path_factory):
    """A speed step onto the low-adhesion rail, all native, exported and run here under Jacobi."""
    folder = tmp_path_factory.mktemp("native-ssp")
    doc = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    for spec in doc["fmus"].values():
        spec["path"] = str(native_fmus[spec.pop("build")])
    # the rig starts at 2 pi rad/s (the scenario's start): a step to 3 pi from t = 0 on the low rail
    doc["inputs"].update({"controller.omega_ref": 9.42477796076938, "rig.mu0": 0.06, "rig.B": 0.2})
    doc.update(stop_time=STOP, algorithm="jacobi")
    doc["output"].update(csv=str(folder / "ours.csv"), figures=[])
    path = write_scenario(folder, doc, "native.yaml")
    for args in (("export", path, "--format", "ssp", "--out", folder), ("run", "--quiet", path)):
        result = subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True)
        assert result.returncode == 0, result.stderr
    return folder / "paper-with-controller.ssp", pd.read_csv(folder / "ours.csv")


def _run_without_python_in_the_environment(host: str, ssp, folder) -> pd.DataFrame:
    out = folder / f"{host}.csv"
    script = (f"import sys; sys.path.insert(0, {str(PROJECT / 'tests')!r}); import ssp_hosts; "
              f"ssp_hosts.run_in_{host}({str(ssp)!r}, {STOP!r}, {STEP!r}, {SIGNALS!r}).to_csv({str(out)!r}, "
              f"index=False)")
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    return pd.read_csv(out)


def _assert_matches(theirs: pd.DataFrame, ours: pd.DataFrame) -> None:
    assert_matches(theirs, ours, SIGNALS, STOP, STEP)  # the wheel slipped: the controller had work


def test_the_archive_carries_only_the_three_native_fmus(exported):
    ssp, _ = exported
    with zipfile.ZipFile(ssp) as archive:
        fmus = sorted(n for n in archive.namelist() if n.endswith(".fmu"))
        descriptions = [archive.read(n) for n in fmus]
    assert fmus == ["resources/ReadhesionController.fmu", "resources/RollerRig.fmu", "resources/TractionMotor.fmu"]
    import io

    for blob in descriptions:
        with zipfile.ZipFile(io.BytesIO(blob)) as fmu:
            assert b"native C build" in fmu.read("modelDescription.xml")


def test_libcosim_runs_the_all_native_loop_as_our_master_does(exported, tmp_path):
    pytest.importorskip("libcosimpy")
    ssp, ours = exported
    _assert_matches(_run_without_python_in_the_environment("libcosim", ssp, tmp_path), ours)


def test_ecos_runs_the_all_native_loop_as_our_master_does(exported, tmp_path):
    from ssp_hosts import load_ecospy

    try:
        load_ecospy()
    except (ImportError, OSError) as exc:  # not installed, or its TBB library missing
        pytest.skip(f"ecospy: {exc}")
    ssp, ours = exported
    _assert_matches(_run_without_python_in_the_environment("ecos", ssp, tmp_path), ours)
