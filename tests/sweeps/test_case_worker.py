"""The reused case process of a local sweep (cosim.sweep.case_worker, runner.CaseProcess): the same
results as a process per case, the process kept across native cases, retired after a case that
loaded pythonfmu, and a crash failing only the case it ran."""
import os
import signal
import threading
import time

import yaml
from scenario_util import plant_step_document, write_scenario

from cosim.sweep.runner import CaseProcess, plan_sweep, run_case
from cosim.sweep.sweep_file import load_sweep

MU0 = "rig.mu0"


def _plan(folder, fmus, values, stop_time=0.02):
    """The sweep of ``values`` of the rig's mu0 on the plant-step scenario with ``fmus``, planned."""
    scenario = write_scenario(folder, plant_step_document(fmus, stop_time=stop_time))
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump({"scenario": scenario.name, "grid": {MU0: values}}, sort_keys=False))
    return plan_sweep(load_sweep(path, out=folder / "out")).pending


def _run(worker, case):
    return worker.run(str(case.folder), case.input_hash, None, lambda: False)


def test_native_cases_share_one_process_and_give_the_bytes_of_a_process_each(tmp_path, native_fmus):
    cases = _plan(tmp_path, native_fmus, [0.06, 0.3, 0.55])
    worker = CaseProcess()
    pids = []
    try:
        for case in cases:
            assert _run(worker, case).status == "completed", (case.folder / "case.log").read_text()
            pids.append(worker._process.pid)
    finally:
        worker.close()
    assert len(set(pids)) == 1
    reused = [case.csv.read_bytes() for case in cases]
    for case in cases:
        assert run_case(str(case.folder), case.input_hash, None, lambda: False).status == "completed"
    assert [case.csv.read_bytes() for case in cases] == reused
    assert len({r for r in reused}) == 3  # three different runs, not one result thrice


def test_a_case_that_loads_pythonfmu_retires_its_process(tmp_path, built_fmus):
    cases = _plan(tmp_path, built_fmus, [0.06, 0.3])
    worker = CaseProcess()
    try:
        assert _run(worker, cases[0]).status == "completed"
        assert worker._process is None  # retired: the next case gets a fresh interpreter
        assert _run(worker, cases[1]).status == "completed"
    finally:
        worker.close()


def test_a_crash_fails_only_its_case_and_the_next_case_runs_in_a_new_process(tmp_path, native_fmus):
    long_case, next_case = _plan(tmp_path, native_fmus, [0.06, 0.3], stop_time=60.0)
    worker = CaseProcess()
    outcome = {}
    try:
        thread = threading.Thread(target=lambda: outcome.update(first=_run(worker, long_case)))
        thread.start()
        deadline = time.monotonic() + 60
        while not (long_case.folder / "result.csv.part").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        os.kill(worker._process.pid, signal.SIGKILL)
        thread.join(60)
        assert outcome["first"].status == "failed" and "exit code -9" in outcome["first"].message
        short = yaml.safe_load((next_case.folder / "scenario.yaml").read_text())
        short["stop_time"] = 0.02
        (next_case.folder / "scenario.yaml").write_text(yaml.safe_dump(short, sort_keys=False))
        assert _run(worker, next_case).status == "completed"
    finally:
        worker.close()


def test_a_stop_request_ends_the_reused_process_s_run_cleanly(tmp_path, native_fmus):
    (case,) = _plan(tmp_path, native_fmus, [0.06], stop_time=60.0)
    worker = CaseProcess()
    try:
        started = time.monotonic()
        outcome = worker.run(str(case.folder), case.input_hash, None, lambda: time.monotonic() - started > 2.0)
        assert outcome.status == "interrupted", outcome
    finally:
        worker.close()
