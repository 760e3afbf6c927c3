"""Our FMUs in other hosts: libcosim (libcosimpy), fmpy.simulate_fmu, and a C program."""
import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fmpy import read_model_description, simulate_fmu

from cosim.analysis.compare import Tolerances, compare_frames
from cosim.interop.export import export_osp
from cosim.master.run import run_scenario
from cosim.scenario.load import load_scenario
from fmu_util import LoadedFmu
from native_lib import compile_host
from third_party_hosts import run_osp_in_libcosim
from scenario_util import PROJECT, plant_step_document, write_scenario

H = 1e-4


# libcosim's CSV observer writes 6 significant digits
LIBCOSIM = Tolerances(time=0.0, relative=1e-4, absolute=1e-5)


def controller_alone_document(built_fmus):
    doc = plant_step_document(built_fmus, algorithm="jacobi", stop_time=0.01)
    doc["fmus"] = {"controller": doc["fmus"]["controller"]}
    doc["fmus"]["controller"]["parameters"] = {"readhesion_enabled": True}
    doc["order"] = ["controller"]
    doc["connections"] = []
    doc["inputs"] = {
        "controller.omega_ref": {"steps": [[0.0, 6.283185307179586], [0.002, 9.42477796076938]]},
        "controller.omega_motor": {"steps": [[0.0, 6.283185307179586], [0.004, 7.5], [0.007, 9.0]]},
        "controller.i_a": 13.85, "controller.i_b": -6.925, "controller.i_c": -6.925,
        "controller.u_a": 20.0, "controller.u_b": -10.0, "controller.u_c": -10.0,
    }
    doc["output"] = {"interval": 1e-4, "variables": ["controller.*"]}
    return doc


def test_libcosim_runs_the_controller_alone_from_a_libcosim_scenario_as_our_master_does(built_fmus, tmp_path):
    path = write_scenario(tmp_path, controller_alone_document(built_fmus))
    ours = pd.read_csv(run_scenario(path, progress=False).csv)
    export_osp(load_scenario(path), tmp_path / "osp")
    theirs = run_osp_in_libcosim(tmp_path / "osp", 0.01)
    results = compare_frames(ours, theirs, LIBCOSIM, ["controller.T_e_ref", "controller.*_est",
                                                      "controller.T_e_limit"])
    assert len(results) == 9  # T_e_ref, T_e_limit and the seven estimates (inertia_est among them)
    assert all(r.passed for r in results), [r for r in results if not r.passed]
    assert ours["controller.T_e_ref"].abs().max() > 100.0  # the case does something


PART = 1.5  # s of the paper scenario


@pytest.mark.slow  # 21 s: libcosim on the OSP export; tests/interop/test_ssp.py and
# tests/native/test_native_hosts.py run libcosim in the normal suite
def test_libcosim_runs_the_exported_paper_scenario_and_matches_our_master(tmp_path):
    """docs/third-party.md's recipe, command for command (libcosim's fixedStep is Jacobi:
    compared with this master's Jacobi run of the same system), over the scenario's first 1.5 s
    (the recipe runs 3.5 s): two speed steps and the change to the wet rail at 1.2 s, slips
    and re-adhesion included, at 43 % of the work."""
    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")

    def cosim(*args):
        result = subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True,
                                text=True, cwd=tmp_path)
        return result

    exported = cosim("export", "scenarios/paper-with-controller.yaml", "--out", "export")
    assert exported.returncode == 0, exported.stderr
    theirs = run_osp_in_libcosim(tmp_path / "export", PART)
    merged = cosim("libcosim-csv", tmp_path / "export" / "logs", "--out", "libcosim.csv")
    assert merged.returncode == 0, merged.stderr
    jacobi = cosim("run", "scenarios/paper-with-controller.yaml", "--algorithm", "jacobi", "--out",
                   "results/paper-jacobi.csv", "--quiet", "--stop-time", PART)
    assert jacobi.returncode == 0, jacobi.stderr
    compared = cosim("compare", "results/paper-jacobi.csv", "libcosim.csv", "--rel-tolerance", "1e-3",
                     "--abs-tolerance", "1e-4", "--skip-first", "--signals", "rig.*", "--signals", "motor.T_e",
                     "--signals", "controller.T_e_ref", "--signals", "controller.*_est")
    assert compared.returncode == 0, compared.stdout
    passed = int(compared.stdout.strip().splitlines()[-1].split()[0])
    assert passed >= 20 and "of" in compared.stdout  # the rig's outputs, the torque, the estimates
    assert len(theirs) == round(PART / H) + 1


def test_simulate_fmu_replays_recorded_measurements_into_the_controller_alone(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    doc["fmus"]["controller"]["parameters"] = {"readhesion_enabled": True}
    doc["output"].update(csv=str(tmp_path / "loop.csv"), variables=["controller.*"])
    loop = pd.read_csv(run_scenario(write_scenario(tmp_path, doc), progress=False).csv)
    inputs = ["omega_ref", "omega_motor", "i_a", "i_b", "i_c", "u_a", "u_b", "u_c"]
    # a recorded input holds the value of the step that ends at its row: the step from t_k
    # used the values of row k + 1. A staircase (each value from t_k to t_k+1, repeated time
    # points) holds it exactly, however fmpy rounds its communication points.
    times = loop["time"].to_numpy()
    rows = []
    for k in range(len(loop) - 1):
        values = [loop[f"controller.{n}"].iloc[k + 1] for n in inputs]
        rows += [(times[k], *values), (times[k + 1], *values)]
    table = np.array(rows, dtype=[("time", float)] + [(n, float) for n in inputs])
    replay = simulate_fmu(built_fmus["ReadhesionController"], stop_time=0.04, output_interval=H,
                          input=table, output=["T_e_ref", "creepage_est"],
                          start_values={"readhesion_enabled": True})
    assert np.array_equal(replay["T_e_ref"][1:], loop["controller.T_e_ref"].to_numpy()[1:])
    assert np.array_equal(replay["creepage_est"][1:], loop["controller.creepage_est"].to_numpy()[1:])
    assert loop["controller.readhesion_active"].any()  # the replay crossed the limiter at work


@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    return compile_host(tmp_path_factory.mktemp("c_host"))


def libpython() -> str:
    return str(Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME"))


def test_a_c_program_runs_the_controller_fmu_as_fmpy_does(built_fmus, c_host, tmp_path):
    fmu = built_fmus["ReadhesionController"]
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(tmp_path / "fmu")
    inputs = {"omega_ref": 9.42477796076938, "omega_motor": 6.283185307179586, "i_a": 13.85,
              "i_b": -6.925, "i_c": -6.925, "u_a": 20.0, "u_b": -10.0, "u_c": -10.0}
    args = [str(c_host), str(tmp_path / "fmu" / "binaries" / "linux64" / "ReadhesionController.so"),
            (tmp_path / "fmu" / "resources").as_uri(), md.guid, "20", repr(H), str(vr["T_e_ref"]),
            *(f"{vr[n]}={v!r}" for n, v in inputs.items())]
    # what a non-Python host needs: libpython preloaded, and the packages the FMU imports
    env = {**os.environ, "LD_PRELOAD": libpython(), "PYTHONPATH": sysconfig.get_paths()["purelib"]}
    result = subprocess.run(args, capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    from_c = [float(line) for line in result.stdout.split()]
    loaded = LoadedFmu(fmu, inputs=inputs)
    from_fmpy = []
    for _ in range(20):
        loaded.set(**inputs)
        assert loaded.step(H) == 0
        from_fmpy.append(loaded.get("T_e_ref")[0])
    loaded.close()
    assert from_c == from_fmpy
    # and without libpython preloaded the FMU cannot even be instantiated
    bare = {k: v for k, v in env.items() if k != "LD_PRELOAD"}
    failed = subprocess.run(args, capture_output=True, text=True, env=bare)
    assert failed.returncode != 0
    assert "undefined symbol" in failed.stderr or "fmi2Instantiate failed" in failed.stderr
