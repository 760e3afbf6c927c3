"""The README's sweep example says what a user sees (issue 27: docs/sweeps.md claimed control held
the peak creepage to 6 % at mu0 = 0.06, where the runs gave 33.65 % with and without it): the
documented table's rows against runs of its cases (on the native builds: the same CSV as Python's
to the byte, docs/native.md, in seconds)."""
import re
import shutil
import subprocess
import sys

import pandas as pd
import pytest

from scenario_util import PROJECT
from native_lib import needs_compiler


@needs_compiler
@pytest.mark.parametrize("mu0", ["0.06", "0.2"])
def test_the_documented_sweep_rows_are_what_the_cases_give(tmp_path, mu0):
    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")
    text = (PROJECT / "docs" / "sweeps.md").read_text()
    peaks = {}
    for control, enabled in (("off", "false"), ("on", "true")):
        csv = tmp_path / f"{control}.csv"
        run = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", "--native", "--out", str(csv),
                              str(tmp_path / "scenarios" / "speed-step.yaml"), "--set", f"rig.mu0={mu0}",
                              "--set", f"controller.readhesion_enabled={enabled}"], capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        peaks[control] = 100 * pd.read_csv(csv)["rig.creepage"].abs().max()
        row = re.search(rf"^\| {re.escape(mu0)} \| {control} \| ([0-9.]+) % \|", text, flags=re.M)
        assert row, f"docs/sweeps.md has no row for mu0 = {mu0}, control {control}"
        assert float(row.group(1)) == pytest.approx(peaks[control], rel=5e-4)  # (4 digits as printed)
    assert peaks["on"] == pytest.approx(peaks["off"], rel=1e-9)  # what the docs say: the same today
