"""Faulty FMUs, a wall-clock timeout and signals: the run stops cleanly and keeps its rows.

The faulty FMUs (tests/master/faulty_fmus, built here with pythonfmu) are a torque source
``source`` driving the roller rig at 50 N.m; three fail at ``fault_time`` = 5 ms
and one is slow. Every case goes through ``cosim run`` as a user would, and checks
the error line (instance, time, status), the CSV (every row up to the fault, on
the output grid) and the metadata (marked incomplete, with how far it got).
"""
from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Optional

import numpy as np
import pandas as pd
import pytest
import yaml

from faulty_fmus.build import build as build_faulty

STEP = 1e-4
FIGURE = "out-omega.png"
SCENARIO = """\
name: faulty-{fmu}
stop_time: {stop_time}
fmus:
  source: {{path: {fmu}.fmu, step: {step}, parameters: {parameters}}}
  rig: {{path: RollerRig.fmu, step: {step}}}
connections:
  - {{from: source.y, to: rig.T_e}}
output:
  csv: out.csv
  interval: {step}
  variables: [source.y, rig.omega_motor]
"""


@pytest.fixture(scope="module")
def fmu_folder(tmp_path_factory, built_fmus):
    folder = tmp_path_factory.mktemp("faulty")
    build_faulty(folder)
    shutil.copy(built_fmus["RollerRig"], folder)
    return folder


def scenario(folder: Path, tmp_path: Path, fmu: str, stop_time=0.02, **parameters) -> Path:
    for fmu_file in folder.glob("*.fmu"):
        if not (tmp_path / fmu_file.name).exists():  # (a second scenario in the same folder)
            (tmp_path / fmu_file.name).symlink_to(fmu_file)
    text = SCENARIO.format(fmu=fmu, stop_time=stop_time, step=STEP, parameters=json.dumps(parameters))
    path = tmp_path / f"{fmu}.yaml"
    path.write_text(text)
    return path


def cosim_run(path: Path, *options, timeout=120):
    return subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", *options, str(path)],
                          capture_output=True, text=True, timeout=timeout)


def the_error_line(stderr: str) -> str:
    assert "Traceback" not in stderr
    errors = [line for line in stderr.splitlines() if line.startswith("cosim: error:")]
    assert len(errors) == 1, stderr
    return errors[0]


def assert_incomplete_result(folder: Path, status: str, last_time: float, previous: Optional[dict] = None) -> dict:
    """The partial CSV holds every output-grid row from 0 to ``last_time``; its metadata says so;
    where a complete result would be is either nothing or, byte for byte, the ``previous`` one
    (file name -> bytes, as ``result_files`` gives)."""
    frame = pd.read_csv(folder / "out.partial.csv")
    meta = json.loads((folder / "out.partial.meta.json").read_text())
    assert result_files(folder) == (previous or {})
    assert meta["status"] == status and meta["completed"] is False
    assert frame["time"].iloc[-1] == pytest.approx(last_time, abs=1e-12)
    assert np.allclose(frame["time"], STEP * np.arange(len(frame)), atol=1e-12)
    assert meta["rows"] == len(frame) and meta["time_reached"] == pytest.approx(last_time)
    assert np.isfinite(frame.to_numpy()).all()
    assert not (folder / "out.csv.part").exists()
    return meta


def result_files(folder: Path) -> dict:
    """The complete result's files in ``folder`` (CSV, metadata, figure): name -> bytes."""
    return {name: (folder / name).read_bytes() for name in ("out.csv", "out.meta.json", FIGURE)
            if (folder / name).exists()}


def start_when_stepping(path: Path, folder: Path) -> subprocess.Popen:
    """``cosim run path`` in a process of its own, returned a second after its run began stepping."""
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    meta_file = folder / "out.partial.meta.json"
    deadline = time.monotonic() + 60
    while not (meta_file.exists() and '"running"' in meta_file.read_text()):
        assert time.monotonic() < deadline and process.poll() is None, "the run did not start"
        time.sleep(0.05)
    time.sleep(1.0)  # several hundred steps into the run
    return process


def with_figure(path: Path) -> Path:
    """The scenario at ``path`` drawing a figure of its result, as the paper's scenarios do."""
    document = yaml.safe_load(path.read_text())
    document["output"]["figures"] = [{"file": FIGURE, "y": "rig.omega_motor"}]
    path.write_text(yaml.safe_dump(document))
    return path


def a_complete_result(folder: Path, tmp_path: Path) -> dict:
    """A completed run's CSV, metadata and figure in ``tmp_path`` (``result_files``)."""
    result = cosim_run(with_figure(scenario(folder, tmp_path, "SlowStep", delay=0.0)))
    assert result.returncode == 0, result.stderr
    files = result_files(tmp_path)
    assert sorted(files) == sorted(["out.csv", "out.meta.json", FIGURE])
    return files


def test_an_error_status_at_a_known_time_stops_the_run_naming_instance_time_and_status(fmu_folder, tmp_path):
    result = cosim_run(scenario(fmu_folder, tmp_path, "ErrorAtTime"))
    assert result.returncode == 1
    line = the_error_line(result.stderr)
    assert "source: fmi2DoStep at t=0.005 s returned discard" in line
    assert "deliberate refusal of the step at t=0.005 s" in line  # the FMU's own log message
    meta = assert_incomplete_result(tmp_path, "failed", 0.005)  # the state before the refused step
    assert any("deliberate refusal" in m["message"] for m in meta["fmu_log"]["source"])


def test_a_nan_output_stops_the_run_before_the_nan_reaches_the_csv(fmu_folder, tmp_path):
    result = cosim_run(scenario(fmu_folder, tmp_path, "NanOutput"))
    assert result.returncode == 1
    assert "source: output y is nan at t=0.005 s" in the_error_line(result.stderr)
    assert_incomplete_result(tmp_path, "failed", 0.0049)  # the last state with finite outputs


def test_an_exception_in_the_fmus_python_is_a_fatal_status_and_the_master_exits_cleanly(fmu_folder, tmp_path):
    result = cosim_run(scenario(fmu_folder, tmp_path, "RaisesInStep"))
    assert result.returncode == 1  # not a crash (negative) and not bad input (2)
    line = the_error_line(result.stderr)
    assert "source: fmi2DoStep at t=0.005 s returned fatal" in line
    assert "RuntimeError('deliberate failure at t=0.005 s')" in line
    assert_incomplete_result(tmp_path, "failed", 0.005)


def test_a_slow_fmu_is_stopped_by_the_wall_clock_timeout(fmu_folder, tmp_path):
    # 10 ms a step: the 0.02 s run would take 2 s of wall-clock time; it is given 0.5 s
    started = time.perf_counter()
    result = cosim_run(scenario(fmu_folder, tmp_path, "SlowStep", delay=0.01), "--timeout", "0.5")
    assert result.returncode == 1
    assert "run timeout: wall-clock timeout of 0.5 s exceeded at t=" in the_error_line(result.stderr)
    meta = json.loads((tmp_path / "out.partial.meta.json").read_text())
    assert 0.001 < meta["time_reached"] < 0.02
    assert_incomplete_result(tmp_path, "timeout", meta["time_reached"])
    assert meta["run_wall_time"] < 1.0 and time.perf_counter() - started < 30


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_the_run_stops_it_at_a_step_and_keeps_every_row(fmu_folder, tmp_path, signum):
    # 1 ms a step over 10 s simulated: the run would take 100 s unless stopped
    path = scenario(fmu_folder, tmp_path, "SlowStep", stop_time=10.0, delay=0.001)
    process = start_when_stepping(path, tmp_path)
    try:
        process.send_signal(signum)
        _, stderr = process.communicate(timeout=30)
    finally:
        process.kill()  # only matters when the run ignored the signal
    assert process.returncode == 1
    name = signal.Signals(signum).name
    assert f"run interrupted: interrupted ({name}) at t=" in the_error_line(stderr)
    meta = json.loads((tmp_path / "out.partial.meta.json").read_text())
    assert 0.01 < meta["time_reached"] < 10.0
    assert_incomplete_result(tmp_path, "interrupted", meta["time_reached"])
    assert meta["close_problems"] == []  # every FMU terminated and freed


@pytest.mark.parametrize("end", ["SIGINT", "SIGTERM", "failure"])
def test_a_run_that_does_not_complete_leaves_the_last_complete_result_byte_for_byte(fmu_folder, tmp_path, end):
    """Issue 27: a Ctrl-C used to replace the complete CSV with the partial one. The previous CSV,
    metadata and figure stay as they were; this run's rows are in out.partial.csv."""
    previous = a_complete_result(fmu_folder, tmp_path)
    if end == "failure":  # an FMU error at t = 5 ms
        result = cosim_run(with_figure(scenario(fmu_folder, tmp_path, "RaisesInStep")))
        stdout, stderr = result.stdout, result.stderr
        assert result.returncode == 1
    else:
        process = start_when_stepping(with_figure(scenario(fmu_folder, tmp_path, "SlowStep", stop_time=10.0,
                                                           delay=0.001)), tmp_path)
        try:
            process.send_signal(getattr(signal, end))
            stdout, stderr = process.communicate(timeout=30)
        finally:
            process.kill()
        assert process.returncode == 1
    meta = json.loads((tmp_path / "out.partial.meta.json").read_text())
    assert_incomplete_result(tmp_path, "failed" if end == "failure" else "interrupted", meta["time_reached"],
                             previous)
    assert f"the last complete result, {tmp_path / 'out.csv'}, is as it was" in stdout
    assert "rows in " + str(tmp_path / "out.partial.csv") in stdout, stdout


def test_a_killed_run_leaves_the_last_complete_result_and_a_part_file(fmu_folder, tmp_path):
    """SIGKILL cannot be handled: the previous result is untouched, the rows so far are in
    out.csv.part (as far as they were flushed) and the partial metadata still says running, which no reader takes for done."""
    previous = a_complete_result(fmu_folder, tmp_path)
    process = start_when_stepping(scenario(fmu_folder, tmp_path, "SlowStep", stop_time=10.0, delay=0.001),
                                  tmp_path)
    process.kill()
    process.communicate(timeout=30)
    assert process.returncode == -signal.SIGKILL
    assert result_files(tmp_path) == previous
    assert json.loads((tmp_path / "out.partial.meta.json").read_text())["status"] == "running"
    assert (tmp_path / "out.csv.part").is_file() and not (tmp_path / "out.partial.csv").exists()


def test_a_refused_read_of_outputs_is_an_error_not_stale_values(native_fmus, tmp_path):
    """fmi2GetReal's status is checked: an FMU that refuses the read (here the native rig,
    read after fmi2Reset, when FMI 2.0 allows no get) stops the run naming the variables and
    the status."""
    from fmpy import extract, read_model_description

    from cosim.errors import RunError
    from cosim.master.simulator import Simulator

    path = native_fmus["RollerRig"]
    sim = Simulator("rig", read_model_description(path), extract(path, tmp_path / "rig"))
    try:
        sim.setup(0.0)
        sim.exit_initialization()
        batch = sim.batch(["omega_motor", "creepage"], getter=True)
        assert batch.read()[0] == pytest.approx(2 * 3.141592653589793)
        sim._fmu.reset()
        with pytest.raises(RunError, match=r"rig: getting omega_motor, creepage returned error"):
            batch.read()
    finally:
        sim._fmu.free_instance()
        sim._fmu.free_library()
