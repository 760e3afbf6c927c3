"""A study stopped part way (issue 27): `cosim run scenarios/paper.yaml` interrupted used to leave
the earlier report.md and figures beside CSVs they no longer described.

A two-run study (plant-step without and with re-adhesion control, Python FMUs, the paper report)
is run to completion, then run again with its second run made long and stopped by SIGINT while it
steps. The stopped run's last complete result stays as it was; the report and every figure are
removed, report.md saying why, when a run that completed changed its CSV, and kept byte for byte
when none did.
"""
from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from scenario_util import plant_step_document, write_scenario

STUDY = {"name": "two-runs", "runs": {"without": "without.yaml", "with": "with.yaml"},
         "figures": [{"file": "study-creepage.png", "y": "rig.creepage"}],
         "report": {"kind": "paper", "folder": "report", "without": "without", "with": "with"}}


def write_runs(folder: Path, built_fmus, without_stop: float, with_stop: float) -> Path:
    for label, stop, enabled in (("without", without_stop, False), ("with", with_stop, True)):
        document = plant_step_document(built_fmus, stop_time=stop)
        document["fmus"]["controller"]["parameters"] = {"readhesion_enabled": enabled}
        document["output"].update(csv=f"{label}.csv", variables=["rig.*", "motor.*", "controller.*"])
        write_scenario(folder, document, f"{label}.yaml")
    return write_scenario(folder, STUDY, "study.yaml")


def outputs(folder: Path) -> dict:
    """The study's figure and its report's files: name -> bytes."""
    files = [folder / "study-creepage.png", *sorted((folder / "report").glob("*"))]
    return {str(f.relative_to(folder)): f.read_bytes() for f in files if f.is_file()}


def interrupt_while_with_runs(study: Path) -> subprocess.CompletedProcess:
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(study)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    meta = study.parent / "with.partial.meta.json"
    deadline = time.monotonic() + 120
    try:
        while not (meta.is_file() and '"running"' in meta.read_text()):
            assert process.poll() is None and time.monotonic() < deadline, "the second run did not start"
            time.sleep(0.05)
        time.sleep(1.0)
        process.send_signal(signal.SIGINT)
        stdout, stderr = process.communicate(timeout=60)
    finally:
        process.kill()
    return subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr)


@pytest.mark.parametrize("first_changes", [True, pytest.param(False, marks=pytest.mark.slow)],  # 9 s each
                         ids=["first-run-changed", "first-run-unchanged"])
def test_an_interrupted_study_removes_the_report_and_figures_that_no_longer_match(tmp_path, built_fmus,
                                                                                   first_changes):
    study = write_runs(tmp_path, built_fmus, 0.04, 0.04)
    done = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(study)],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    before = outputs(tmp_path)
    assert "report/report.md" in before and "study-creepage.png" in before and len(before) > 5
    with_result = {name: (tmp_path / name).read_bytes() for name in ("with.csv", "with.meta.json")}

    write_runs(tmp_path, built_fmus, 0.03 if first_changes else 0.04, 10.0)  # 'with' now takes minutes
    result = interrupt_while_with_runs(study)
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert "run interrupted: interrupted (SIGINT)" in result.stderr
    assert {name: (tmp_path / name).read_bytes() for name in with_result} == with_result
    assert json.loads((tmp_path / "with.partial.meta.json").read_text())["status"] == "interrupted"
    if not first_changes:  # the CSVs are as the report read them: it still holds
        assert outputs(tmp_path) == before
        return
    assert len((tmp_path / "without.csv").read_text().splitlines()) == 1 + 301  # the new 0.03 s run
    assert list(outputs(tmp_path)) == ["report/report.md"]  # every figure removed
    note = (tmp_path / "report" / "report.md").read_text()
    assert note.startswith("# No report: the study did not complete")
    assert "the runs 'without' completed with new results, the runs 'with' did not" in note
    assert "study incomplete: removed" in result.stdout
