"""Fresh runs against the committed reference results (tests/controller/reference_data), with cosim compare.

A failure here means the behaviour changed. If that was intended, regenerate the
references (python tests/controller/reference_data/regenerate.py) and say why in the commit.
"""
import importlib.util
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from scenario_util import plant_step_document, write_scenario

REFERENCES = Path(__file__).resolve().parent / "reference_data"
_spec = importlib.util.spec_from_file_location("regenerate", REFERENCES / "regenerate.py")
regenerate = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(regenerate)
SIGNALS = ["--signals", "rig.*", "--signals", "motor.*", "--signals", "controller.*"]


def compare(reference, fresh, *options):
    return subprocess.run([sys.executable, "-m", "cosim.cli", "compare", str(reference), str(fresh),
                           *options, *SIGNALS], capture_output=True, text=True)


def test_plant_step_matches_its_reference(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    doc["output"]["csv"] = str(tmp_path / "plant-step.csv")
    path = write_scenario(tmp_path, doc)
    assert subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path)]).returncode == 0
    # same grid; the reference keeps 7 significant digits
    result = compare(REFERENCES / "plant-step.csv", tmp_path / "plant-step.csv",
                     "--rel-tolerance", "1e-5", "--abs-tolerance", "1e-6")
    assert result.returncode == 0, result.stdout
    assert "6 of 6 signals pass" in result.stdout


@pytest.mark.parametrize("name", ["paper-without-controller", "paper-with-controller", "paper-method"])
def test_paper_scenarios_match_their_references(paper_study, name, tmp_path):
    # the fresh run decimated as the reference was, so both sample the same instants
    _, interval = regenerate.REFERENCES[f"{name}.csv"]
    fresh = tmp_path / f"{name}.csv"
    regenerate.decimate(pd.read_csv(paper_study / f"{name}.csv"), interval).to_csv(fresh, index=False)
    result = compare(REFERENCES / f"{name}.csv", fresh, "--rel-tolerance", "1e-4", "--abs-tolerance", "1e-6")
    assert result.returncode == 0, result.stdout
    assert "9 of 9 signals pass" in result.stdout


def test_the_regression_check_sees_a_changed_behaviour(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    doc["output"]["csv"] = str(tmp_path / "changed.csv")
    doc["fmus"]["rig"]["parameters"]["F_N"] = 5100.0  # 2 % more normal force
    assert subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet",
                           str(write_scenario(tmp_path, doc))]).returncode == 0
    result = compare(REFERENCES / "plant-step.csv", tmp_path / "changed.csv",
                     "--rel-tolerance", "1e-5", "--abs-tolerance", "1e-6")
    assert result.returncode == 1 and "FAIL  rig.creep_force" in result.stdout
