"""Safety of the files around a run: a file that is not a result is never overwritten unasked.

(Scenarios are parsed with yaml.safe_load and FMU archives are checked before
extraction; both are shown with the malformed corpus in test_malformed.py.)
"""
import json
import subprocess
import sys

from scenario_util import plant_step_document, write_scenario


def cosim_run(*args):
    return subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", "--stop-time", "0.002", *args],
                          capture_output=True, text=True)


def test_an_existing_file_that_is_not_a_result_is_kept_unless_forced(built_fmus, tmp_path):
    scenario = write_scenario(tmp_path, plant_step_document(built_fmus))
    notes = tmp_path / "notes.csv"
    notes.write_text("my hand-made measurements\n")
    refused = cosim_run("--out", str(notes), str(scenario))
    assert refused.returncode == 2
    assert refused.stderr.strip().splitlines() == [
        f"cosim: error: {notes}: exists and is not a cosim result (no notes.meta.json beside it); "
        f"use --force to overwrite it"]
    assert notes.read_text() == "my hand-made measurements\n"
    assert not (tmp_path / "notes.meta.json").exists()
    forced = cosim_run("--out", str(notes), "--force", str(scenario))
    assert forced.returncode == 0, forced.stderr
    assert notes.read_text().startswith("time,")
    assert json.loads((tmp_path / "notes.meta.json").read_text())["status"] == "completed"


def test_a_previous_result_is_replaced_without_force(built_fmus, tmp_path):
    scenario = write_scenario(tmp_path, plant_step_document(built_fmus))
    out = tmp_path / "run.csv"
    assert cosim_run("--out", str(out), str(scenario)).returncode == 0
    first = out.read_text()
    again = cosim_run("--out", str(out), "--stop-time", "0.001", str(scenario))
    assert again.returncode == 0, again.stderr
    assert out.read_text() != first and len(out.read_text()) < len(first)


def test_an_output_path_that_is_a_folder_is_bad_input(built_fmus, tmp_path):
    scenario = write_scenario(tmp_path, plant_step_document(built_fmus))
    folder = tmp_path / "taken.csv"
    folder.mkdir()
    result = cosim_run("--out", str(folder), str(scenario))
    assert result.returncode == 2 and "is a directory" in result.stderr and str(folder) in result.stderr
    assert result.stderr.count("\n") == 1
