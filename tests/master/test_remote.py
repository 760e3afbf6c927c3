"""An FMU in a process of its own (``process: own``, cosim.master.remote): under Jacobi the same
result as the run in one process, bit for bit; under Gauss-Seidel exchanged as under
Jacobi, the others in their order; the same failures, named the same way."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

from scenario_util import PROJECT, write_scenario
from test_faults import (assert_incomplete_result, cosim_run, fmu_folder, scenario, start_when_stepping,  # noqa: F401
                         the_error_line)


def paper_document(built_fmus, stop_time: float, own: tuple = (), algorithm: str = "jacobi") -> dict:
    """paper-with-controller, short, its FMUs the session's, ``own`` in their own process."""
    doc = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    doc.update(stop_time=stop_time, algorithm=algorithm)
    for name, spec in doc["fmus"].items():
        spec["path"] = str(built_fmus[Path(spec["path"]).stem])
        spec.pop("build", None)
        if name in own:
            spec["process"] = "own"
    doc["output"]["figures"] = []
    return doc


def run(doc: dict, folder: Path, name: str) -> Path:
    doc["output"]["csv"] = str(folder / f"{name}.csv")
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet",
                             str(write_scenario(folder, doc, f"{name}.yaml"))], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return folder / f"{name}.csv"


def _early_step(doc: dict) -> dict:
    """The paper's first speed step (pi rad/s) at 0.05 s instead of 0.5 s, the run 0.15 s: the
    controller's loop and estimator at work after a tenth of the steady start."""
    doc["inputs"]["controller.omega_ref"] = {"steps": [[0.0, 6.283185307179586], [0.05, 9.42477796076938]]}
    return doc


def test_an_fmu_in_its_own_process_gives_the_one_process_jacobi_result_bit_for_bit(built_fmus, tmp_path):
    shared = run(_early_step(paper_document(built_fmus, 0.15)), tmp_path, "shared")
    own = run(_early_step(paper_document(built_fmus, 0.15, own=("controller",))), tmp_path, "own")
    assert own.read_bytes() == shared.read_bytes()
    meta = json.loads(own.with_suffix(".meta.json").read_text())
    controller = meta["fmu_seconds"]["controller"]
    assert controller["doStep"] > 0 and controller["wait"] > 0  # timed in its process, awaited here
    assert "wait" not in meta["fmu_seconds"]["motor"]
    frame = pd.read_csv(own)
    assert frame["controller.T_e_ref"].abs().max() > 10.0  # the torque command does move


def test_two_fmus_each_in_its_own_process(built_fmus, tmp_path):
    shared = run(paper_document(built_fmus, 0.01), tmp_path, "shared")
    own = run(paper_document(built_fmus, 0.01, own=("controller", "rig")), tmp_path, "own")
    assert own.read_bytes() == shared.read_bytes()


def test_under_gauss_seidel_an_fmu_in_its_own_process_is_exchanged_as_under_jacobi(built_fmus, tmp_path):
    """The motor takes the command of the controller's previous step (the controller steps
    beside it), the rig the motor's newest torque (Gauss-Seidel between them)."""
    frames = {}
    for own in ((), ("controller",)):
        doc = paper_document(built_fmus, 0.6, own, algorithm="gauss-seidel")
        doc["output"]["variables"] = ["controller.T_e_ref", "motor.T_e_ref", "motor.T_e", "rig.T_e"]
        frames[own] = pd.read_csv(run(doc, tmp_path, "own" if own else "shared"))
    shared, own = frames[()], frames[("controller",)]
    assert (shared["motor.T_e_ref"] == shared["controller.T_e_ref"]).all()  # the newest command
    assert (own["motor.T_e_ref"].iloc[2:].to_numpy() == own["controller.T_e_ref"].iloc[1:-1].to_numpy()).all()
    for frame in (shared, own):
        assert (frame["rig.T_e"].iloc[1:] == frame["motor.T_e"].iloc[1:]).all()
    assert own["controller.T_e_ref"].abs().max() > 10.0


def jacobi_own(path: Path) -> Path:
    """A test_faults scenario under Jacobi with the faulty source in a process of its own."""
    doc = yaml.safe_load(path.read_text())
    doc["algorithm"] = "jacobi"
    doc["fmus"]["source"]["process"] = "own"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


@pytest.mark.parametrize("fmu, fragments, last_time", [
    ("ErrorAtTime", ["source: fmi2DoStep at t=0.005 s returned discard",
                     "deliberate refusal of the step at t=0.005 s"], 0.005),
    ("RaisesInStep", ["source: fmi2DoStep at t=0.005 s returned fatal",
                      "RuntimeError('deliberate failure at t=0.005 s')"], 0.005),
    ("NanOutput", ["source: output y is nan at t=0.005 s"], 0.0049),  # the last finite state
])
def test_a_failure_in_its_own_process_is_reported_as_in_one_process(fmu_folder, tmp_path, fmu, fragments,
                                                                    last_time):
    result = cosim_run(jacobi_own(scenario(fmu_folder, tmp_path, fmu)))
    assert result.returncode == 1
    line = the_error_line(result.stderr)
    assert all(fragment in line for fragment in fragments), line
    meta = assert_incomplete_result(tmp_path, "failed", last_time)
    if fmu == "ErrorAtTime":  # its log came back from its process
        assert any("deliberate refusal" in m["message"] for m in meta["fmu_log"]["source"])


def children(pid: int) -> list[tuple[int, str]]:
    """(pid, command line) of the processes whose parent is ``pid`` (Linux /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            parent = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
            command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
        except (OSError, IndexError, ValueError):
            continue
        if parent == pid:
            found.append((int(entry.name), command))
    return found


def start_slow_run(fmu_folder, tmp_path) -> subprocess.Popen:
    """A 10 s run of the slow source (1 ms a step) in its own process, once it is stepping (its process
    is started after the metadata says running: multiprocessing is imported only then)."""
    path = jacobi_own(scenario(fmu_folder, tmp_path, "SlowStep", stop_time=10.0, delay=0.001))
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    meta_file = tmp_path / "out.partial.meta.json"  # (a running run's metadata)
    deadline = time.monotonic() + 60
    while not (meta_file.exists() and '"running"' in meta_file.read_text()
               and any("spawn_main" in command for _, command in children(process.pid))):
        assert time.monotonic() < deadline and process.poll() is None, "the run did not start"
        time.sleep(0.05)
    time.sleep(1.0)  # (the FMU's process started: a second to instantiate it and step)
    return process


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="finds the FMU's process in /proc")
def test_a_killed_fmu_process_fails_the_run_naming_the_instance(fmu_folder, tmp_path):
    process = start_slow_run(fmu_folder, tmp_path)
    try:
        workers = [pid for pid, command in children(process.pid) if "spawn_main" in command]
        assert len(workers) == 1, children(process.pid)
        os.kill(workers[0], signal.SIGKILL)
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 1
    line = the_error_line(stderr)
    assert "source: its process ended (exit code -9) during the step from t=" in line
    meta = json.loads((tmp_path / "out.partial.meta.json").read_text())
    assert_incomplete_result(tmp_path, "failed", meta["time_reached"])


def test_a_signal_stops_a_run_with_an_fmu_in_its_own_process_and_ends_that_process(fmu_folder, tmp_path):
    process = start_slow_run(fmu_folder, tmp_path)
    try:
        workers = [pid for pid, command in children(process.pid) if "spawn_main" in command]
        process.send_signal(signal.SIGINT)  # as Ctrl-C, to the master only
        _, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    assert process.returncode == 1
    assert "run interrupted: interrupted (SIGINT) at t=" in the_error_line(stderr)
    meta = json.loads((tmp_path / "out.partial.meta.json").read_text())
    assert_incomplete_result(tmp_path, "interrupted", meta["time_reached"])
    assert workers and not any(Path(f"/proc/{pid}").exists() for pid in workers)
