"""The benchmark scripts run (not timed: bench/ measures speed, tests only that it can)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

PROJECT = Path(__file__).resolve().parent.parent


def test_benchmark_script_reports_every_figure_for_a_short_run(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(PROJECT), str(PROJECT / "bench")])}
    done = subprocess.run([sys.executable, str(PROJECT / "bench" / "benchmark.py"), "--stop-time", "0.05",
                           "--engines", "ours,jacobi,parallel", "--long-stop-time", "0.1", "--out", str(tmp_path)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)
    assert done.returncode == 0, done.stderr
    report = (tmp_path / "benchmark.md").read_text()
    for line in ("| with controller | this master, gauss-seidel |", "| without controller | this master, jacobi |",
                 "| with controller | this master, gauss-seidel, controller in its own process |",
                 "the controller in its own process: ",
                 "real-time factor, with controller", "controller doStep: median", "peak memory:"):
        assert line in report
    data = json.loads((tmp_path / "benchmark.json").read_text())
    ours = [r for r in data["records"] if r["key"] == "ours"]
    assert len(ours) == 2 and all("error" not in r for r in ours)
    for r in ours:  # the shares are parts of the wall time
        parts = sum(r["doStep_share"].values()) + r["exchange_share"] + r["master_share"]
        assert abs(parts - 1) < 1e-9 and 0 < r["master_share"] < 1
        assert set(r["doStep_share"]) == {"motor", "rig", "controller"}
    # the replay through fmpy reproduces the recorded torque command (same work timed)
    assert data["controller_steps"]["steps"] == 500
    assert data["controller_steps"]["max_torque_difference"] < 1e-6
