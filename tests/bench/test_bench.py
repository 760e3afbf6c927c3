"""The benchmark scripts run (not timed: bench/ measures speed, tests only that it can)."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

PROJECT = Path(__file__).resolve().parents[2]


@pytest.mark.slow  # 11 s: the other bench scripts' runs stay
def test_benchmark_script_reports_every_figure_for_a_short_run(tmp_path):
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(PROJECT), str(PROJECT / "bench")])}
    done = subprocess.run([sys.executable, str(PROJECT / "bench" / "benchmark.py"), "--stop-time", "0.05",
                           "--engines", "ours,native-plant,jacobi,parallel", "--long-stop-time", "0.1", "--out", str(tmp_path)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=600)
    assert done.returncode == 0, done.stderr
    report = (tmp_path / "benchmark.md").read_text()
    for line in ("| with controller | this master, gauss-seidel |", "| without controller | this master, jacobi |",
                 "| with controller | this master, gauss-seidel, controller in its own process |",
                 "the controller in its own process: ",
                 "real-time factor, with controller", "controller doStep: median", "peak memory:",
                 "| with controller | this master, gauss-seidel, native motor and rig |",
                 "native plant, Python controller, with controller: real-time factor",
                 "native plant, without controller: the master's own time per step"):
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


def test_the_controller_replay_compares_two_controllers_in_one_process(tmp_path):
    """The robust controller against the paper's published one, the ratio of their doStep medians."""
    csvs = {}
    for name in ("paper-with-controller", "paper-method"):
        csvs[name] = tmp_path / f"{name}.csv"
        run = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(PROJECT / "scenarios" / f"{name}.yaml"),
                              "--stop-time", "0.05", "--out", str(csvs[name]), "--quiet"],
                             capture_output=True, text=True, cwd=tmp_path, timeout=600)
        assert run.returncode == 0, run.stderr
    done = subprocess.run([sys.executable, str(PROJECT / "bench" / "controller_replay.py"),
                           str(PROJECT / "scenarios" / "paper-with-controller.yaml"), str(csvs["paper-with-controller"]),
                           "--baseline", str(PROJECT / "scenarios" / "paper-method.yaml"), str(csvs["paper-method"]),
                           "--rounds", "1"], capture_output=True, text=True, cwd=PROJECT, timeout=600)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith("baseline (500 steps, best of 1): doStep median")
    assert lines[1].startswith("subject  (500 steps, best of 1): doStep median")
    assert all("largest |T_e_ref - recorded| 0 N.m" in line for line in lines[:2])  # the same work replayed
    assert float(lines[2].split(":")[1]) > 0


def test_the_single_run_bench_times_every_engine_and_reports_every_target(tmp_path):
    """bench/single_run.py, one short round: each engine ran (ours, libcosim, Ecos, the C floor) and
    each of issue 30's Targets is reported as a ratio of the same round."""
    import pytest

    pytest.importorskip("libcosimpy")
    from third_party_hosts import load_ecospy

    try:
        load_ecospy()
    except (ImportError, OSError) as exc:
        pytest.skip(f"ecospy: {exc}")
    if not Path("/usr/bin/time").exists():
        pytest.skip("GNU time (the peak memory) is not installed")
    done = subprocess.run([sys.executable, str(PROJECT / "bench" / "single_run.py"), "--rounds", "1", "--stop-time",
                           "0.05", "--long-stop-time", "0.1", "--out", str(tmp_path)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert done.returncode == 0, done.stderr
    data = json.loads((tmp_path / "single_run.json").read_text())
    records = data["records"]
    assert set(records) == {"ours", "ours-0.1", "ours-empty", "python", "libcosim", "ecos", "floor", "ours-long"}
    for name in ("ours", "ours-0.1", "libcosim", "ecos", "floor"):
        assert 0 < records[name][0]["loop"] < records[name][0]["process"]
    assert records["ours"][0]["loop_kind"] == "compiled" and records["ours"][0]["writer"] == "thread"
    for key in ("process_over_ecos", "empty_process_s", "full_loop_over_sparse_loop", "memory_long_over_short",
                "loop_over_floor"):
        assert data["ratios"][key] > 0
    assert "| floor |" in (tmp_path / "single_run.md").read_text()


def test_the_elementary_functions_cost_is_measured_against_the_c_librarys():
    done = subprocess.run([sys.executable, str(PROJECT / "bench" / "elementary_cost.py"), "--rounds", "1", "--calls", "50"],
                          capture_output=True, text=True, cwd=PROJECT, timeout=600)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].split() == ["function", "ours", "[us]", "C", "library", "[us]", "ratio"]
    names = [line[:14].strip() for line in lines[1:]]
    assert names == ["exp", "log", "sin", "cos", "cos_sin", "atan", "complex exp", "complex sqrt", "square", "gauss"]
    assert all(float(line.split()[-1]) > 0 for line in lines[1:])
