"""cosim sweep: cases over a grid and random samples, in parallel processes and on Dask,
skipping finished cases on a rerun, failing one case alone, one-line errors for bad files.

The cases are the plant-step scenario cut to 0.02 s (a process start and a fraction
of a second of run each), so the whole file takes well under a minute on two cores.
"""
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
import yaml

from scenario_util import plant_step_document, write_scenario

OMEGA_AFTER_STEP = "inputs.controller.omega_ref.steps[1][1]"  # a schedule value: the command after the step
GRID = {"rig.mu0": [0.06, 0.3], OMEGA_AFTER_STEP: [7.0, 8.0, 9.0]}


def cosim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], capture_output=True, text=True, cwd=cwd)


def _sweep_file(folder, built_fmus, grid=None, **changes):
    scenario = write_scenario(folder, plant_step_document(built_fmus, stop_time=0.02))
    document = {"scenario": scenario.name, "grid": GRID if grid is None else grid, **changes}
    path = folder / "sweep.yaml"
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    return path


@pytest.fixture(scope="module")
def grid_sweep(tmp_path_factory, built_fmus):
    """The 2 x 3 grid run once with 2 local workers: (sweep file, output folder, cosim's result)."""
    folder = tmp_path_factory.mktemp("sweep")
    path = _sweep_file(folder, built_fmus)
    result = cosim("sweep", str(path), "--workers", "2", "--out", str(folder / "pool"), "--quiet")
    return path, folder / "pool", result


def _summary(out):
    return pd.read_csv(out / "summary.csv")


def _case_csvs(out):
    return {p.parent.name: p.read_bytes() for p in sorted((out / "cases").glob("*/result.csv"))}


def test_a_2_by_3_grid_with_2_workers_gives_6_rows_with_the_values_in_each_case(grid_sweep):
    path, out, result = grid_sweep
    assert result.returncode == 0, result.stderr
    assert "6 cases" in result.stdout and "running on 2 local workers" in result.stdout
    summary = _summary(out)
    expected = [(mu0, omega) for mu0 in GRID["rig.mu0"] for omega in GRID[OMEGA_AFTER_STEP]]
    assert list(zip(summary["rig.mu0"], summary[OMEGA_AFTER_STEP])) == expected  # exact: floats round-trip
    assert (summary["status"] == "completed").all()
    assert summary["case"].is_unique
    for _, row in summary.iterrows():
        folder = out / "cases" / row["case"]
        meta = json.loads((folder / "result.meta.json").read_text())
        values = {name: row[name] for name in GRID}
        assert meta["completed"] and meta["sweep"]["values"] == values and meta["sweep"]["case"] == row["case"]
        frame = pd.read_csv(folder / "result.csv")
        assert frame["time"].iloc[-1] == pytest.approx(0.02)
        assert (frame["rig.mu0"] == values["rig.mu0"]).all()  # the input held at the case's value
        # the recorded command holds the step's value from the row after the step (0.005 s) on
        assert frame["controller.omega_ref"].iloc[-1] == values[OMEGA_AFTER_STEP]
        # the key figure is the CSV's own peak, exactly (both are the same floats)
        assert row["peak_creepage"] == frame["rig.creepage"].abs().max()
        assert row["wall_time"] > 0
    # more friction, the same command: less creepage (the physics is in the figures)
    low, high = summary[summary["rig.mu0"] == 0.06], summary[summary["rig.mu0"] == 0.3]
    assert (low["peak_creepage"].to_numpy() > high["peak_creepage"].to_numpy()).all()
    assert (out / "summary.png").stat().st_size > 10_000
    for column in ("case", "rig.mu0", "status", "peak_creepage"):
        assert column in result.stdout


@pytest.mark.slow  # 8 s: a dask cluster's start; the local workers' sweeps stay
def test_the_same_sweep_on_a_local_dask_cluster_gives_byte_identical_case_csvs(grid_sweep):
    path, pool_out, _ = grid_sweep
    dask_out = pool_out.parent / "dask"
    result = cosim("sweep", str(path), "--dask", "--workers", "2", "--out", str(dask_out), "--quiet")
    assert result.returncode == 0, result.stderr
    assert "local Dask cluster" in result.stdout
    pool, dask = _case_csvs(pool_out), _case_csvs(dask_out)
    assert len(pool) == 6 and pool == dask
    pd.testing.assert_frame_equal(_summary(pool_out).drop(columns="wall_time"),
                                  _summary(dask_out).drop(columns="wall_time"))


def _completed_cases(out):
    done = []
    for meta in (out / "cases").glob("*/result.meta.json"):
        try:
            record = json.loads(meta.read_text())
        except ValueError:
            continue
        if record.get("completed") and "sweep" in record:
            done.append(meta.parent.name)
    return done


def test_a_sweep_stopped_part_way_and_rerun_skips_the_finished_cases_and_ends_the_same(grid_sweep):
    path, pool_out, _ = grid_sweep
    out = pool_out.parent / "stopped"
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--workers", "1",
                                "--out", str(out), "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    deadline = time.monotonic() + 60
    while not (out / "cases").is_dir() or not _completed_cases(out):
        assert process.poll() is None and time.monotonic() < deadline, "no case completed"
        time.sleep(0.05)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=60)
    assert process.returncode == 1, stderr
    assert "sweep interrupted" in stderr and "Traceback" not in stderr
    stopped = _summary(out)
    finished = sorted(stopped.loc[stopped["status"] == "completed", "case"])
    assert 1 <= len(finished) < 6
    assert set(stopped["status"]) <= {"completed", "interrupted", "not run"}
    mtimes = {case: (out / "cases" / case / "result.csv").stat().st_mtime_ns for case in finished}

    rerun = cosim("sweep", str(path), "--workers", "2", "--out", str(out), "--quiet")
    assert rerun.returncode == 0, rerun.stderr
    assert f"{len(finished)} complete and unchanged (skipped)" in rerun.stdout
    assert f"{6 - len(finished)} to run" in rerun.stdout
    assert {case: (out / "cases" / case / "result.csv").stat().st_mtime_ns for case in finished} == mtimes
    assert _case_csvs(out) == _case_csvs(pool_out)
    pd.testing.assert_frame_equal(_summary(out).drop(columns="wall_time"),
                                  _summary(pool_out).drop(columns="wall_time"))


@pytest.mark.parametrize("grid, bad, message", [
    # rejected by the rig FMU when it initialises: the run fails
    ({"rig.mu0": [0.06, -0.1, 0.3]}, -0.1, "PolachCondition.mu0 must be > 0, got -0.1"),
    # rejected by the scenario loader: the case never starts
    ({"rig.torque_profile": [1, 0.5]}, 0.5,
     "invalid value: fmus.rig.parameters.torque_profile: torque_profile is Integer: expected a whole number, got 0.5"),
], ids=["fmu-rejects", "loader-rejects"])
def test_a_case_with_an_invalid_value_fails_alone(tmp_path, built_fmus, grid, bad, message):
    path = _sweep_file(tmp_path, built_fmus, grid=grid)
    result = cosim("sweep", str(path), "--workers", "2", "--out", str(tmp_path / "out"), "--quiet")
    assert result.returncode == 1
    summary = _summary(tmp_path / "out")
    (name, values), = grid.items()
    assert list(summary[name]) == values
    failed = summary[summary[name] == bad]
    assert list(failed["status"]) == ["failed"] and message in failed["message"].iloc[0]
    assert message in result.stderr and "Traceback" not in result.stderr
    others = summary[summary[name] != bad]
    assert (others["status"] == "completed").all() and others["peak_creepage"].notna().all()
    for case in others["case"]:
        assert pd.read_csv(tmp_path / "out" / "cases" / case / "result.csv")["time"].iloc[-1] == pytest.approx(0.02)


@pytest.mark.parametrize("changes, key, fragment", [
    ({"grdi": {"rig.mu0": [0.1]}}, "(top level)", "unknown key 'grdi' (did you mean 'grid'?)"),
    ({"grid": {"rig.mu00": [0.1]}}, "grid.rig.mu00", "rig has no variable 'mu00' (did you mean 'mu0'?)"),
    ({"grid": {"inputs.controller.omega_ref.steps[2][1]": [1.0]}},
     "grid.inputs.controller.omega_ref.steps[2][1]", "is a list of 2: there is no [2]"),
    ({"grid": {}}, "grid", "must not be empty"),
    ({"grid": {"rig.mu0": []}}, "grid.rig.mu0", "must not be empty"),
    ({"random": {"samples": 3, "seed": 1, "variables": {"rig.mu0": {"gauss": [0.1, 0.01]}}}},
     "random.variables.rig.mu0", "unknown key 'gauss'"),
    ({"random": {"samples": 3, "seed": 1, "variables": {"rig.mu0": {"uniform": [0.3, 0.1]}}}},
     "random.variables.rig.mu0.uniform", "low must be below high"),
], ids=["unknown-key", "unknown-variable", "no-such-schedule-entry", "empty-grid", "empty-values",
        "unknown-distribution", "reversed-range"])
def test_a_bad_sweep_file_is_one_line_naming_file_and_key_and_exit_2(tmp_path, built_fmus, changes, key, fragment):
    path = _sweep_file(tmp_path, built_fmus, grid={"rig.mu0": [0.1]})
    document = {k: v for k, v in yaml.safe_load(path.read_text()).items() if k != "grid"}
    path.write_text(yaml.safe_dump({**document, **changes}))
    result = cosim("sweep", str(path), "--out", str(tmp_path / "out"))
    assert result.returncode == 2
    assert result.stderr.splitlines() == [result.stderr.strip()]
    assert result.stderr.startswith(f"cosim: error: {path}: {key}: ") and fragment in result.stderr
    assert not (tmp_path / "out").exists()


def test_a_scenario_given_as_a_sweep_file_is_bad_input(tmp_path, built_fmus):
    scenario = write_scenario(tmp_path, plant_step_document(built_fmus))
    result = cosim("sweep", str(scenario))
    assert result.returncode == 2
    assert result.stderr == f"cosim: error: {scenario}: is a scenario, not a sweep file (which names a " \
                            f"scenario); run it with cosim run\n"


def test_random_samples_are_numpys_draws_for_the_seed_with_every_grid_combination(tmp_path, built_fmus):
    from cosim.sweep.sweep_file import load_sweep

    random = {"samples": 4, "seed": 11, "variables": {"rig.mu0": {"uniform": [0.05, 0.5]},
                                                      "controller.noise_seed": {"integers": [1, 9]},
                                                      "rig.k_S": {"choice": [0.3, 0.4]}}}
    path = _sweep_file(tmp_path, built_fmus, grid={"controller.readhesion_enabled": [False, True]}, random=random)
    sweep = load_sweep(path)
    rng = np.random.default_rng(11)  # each variable drawn in file order from one generator
    mu0, seed, k_S = rng.uniform(0.05, 0.5, 4), rng.integers(1, 9, 4, endpoint=True), rng.integers(0, 2, 4)
    samples = [{"rig.mu0": float(mu0[k]), "controller.noise_seed": int(seed[k]), "rig.k_S": [0.3, 0.4][k_S[k]]}
               for k in range(4)]
    assert [case.values for case in sweep.cases] == [{"controller.readhesion_enabled": on, **sample}
                                                     for on in (False, True) for sample in samples]
    assert [case.id for case in load_sweep(path).cases] == [case.id for case in sweep.cases]  # stable ids
    case = sweep.cases[5]
    assert case.document["inputs"]["rig.mu0"] == case.values["rig.mu0"]  # an input: held constant
    assert case.document["fmus"]["controller"]["parameters"]["noise_seed"] == case.values["controller.noise_seed"]
    assert case.document["output"]["csv"] == "result.csv"
    assert sweep.figure["x"] == "controller.readhesion_enabled" and sweep.figure["group"] is None


def test_the_terminal_table_names_the_unit_of_every_figure_and_draws_it_in_that_unit(grid_sweep):
    _, out, result = grid_sweep
    assert result.returncode == 0, result.stderr
    for header in ("peak_creepage [%]", "wall_time [s]", "t90 [ms]"):
        assert header in result.stdout, result.stdout
    summary = _summary(out)
    first = summary.iloc[0]
    # the CSV keeps recorded units (creepage [1]); the table shows them as drawn (creepage [%])
    assert f"{first['peak_creepage'] * 100:.4g}" in result.stdout
