"""The step loop in C (cosim.master.compiled_loop) against the Python loop it stands in for:
the same scenario run both ways (COSIM_LOOP=python forces the Python loop) writes the same
CSV to the byte, under Gauss-Seidel and Jacobi, on native and on Python FMUs, and a failing
or timed-out run ends with the same status, message and rows."""
import json
import os
import subprocess
import sys

import pytest
import yaml

from cosim.analysis.csvio import metadata_path, partial_path
from scenario_util import PROJECT, plant_step_document, write_scenario


def _run(path, loop, *options):
    env = {**os.environ, "COSIM_LOOP": loop}
    out = path.with_name(f"{path.stem}-{loop}.csv")
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path), "--out", str(out),
                             *options], capture_output=True, text=True, env=env)
    if partial_path(out).exists():  # the run did not complete
        out = partial_path(out)
    meta = json.loads(metadata_path(out).read_text())
    return result, out, meta


def _paper(folder, fmus, **changes):
    doc = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    for spec in doc["fmus"].values():
        spec["path"] = str(fmus[spec.pop("build")])
    doc.update(changes)
    return write_scenario(folder, doc, "paper.yaml")


def _both(path, *options):
    python = _run(path, "python", *options)
    compiled = _run(path, "auto", *options)
    return python, compiled


def _assert_same(python, compiled, status="completed"):
    (r1, csv1, meta1), (r2, csv2, meta2) = python, compiled
    assert meta1["status"] == meta2["status"] == status, (r1.stderr, r2.stderr)
    assert meta1["message"] == meta2["message"] and meta1["rows"] == meta2["rows"]
    assert meta1["loop"] == "python" and meta2["loop"] == "compiled"
    assert csv1.read_bytes() == csv2.read_bytes()


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_compiled_loop_writes_the_python_loops_csv_on_the_native_fmus(native_fmus, tmp_path, algorithm):
    path = _paper(tmp_path, native_fmus, stop_time=2.6, algorithm=algorithm)  # into the low-adhesion phase
    _assert_same(*_both(path))


@pytest.mark.parametrize("algorithm, controller_step, plant_step, order", [
    ("gauss-seidel", 2.0e-4, 5.0e-5, None), ("jacobi", 1.5e-4, 1.0e-4, None),
    ("gauss-seidel", 5.0e-5, 1.0e-4, ["motor", "rig", "controller"]), ("jacobi", 1.0e-3, 5.0e-5, None)])
def test_fmus_at_several_rates_give_the_python_loops_csv(native_fmus, tmp_path, algorithm, controller_step,
                                                          plant_step, order):
    """Multi-rate, as the robustness envelope draws it: each FMU steps at the multiples of its own
    ticks, and a reader sees a producer's outputs from the start of its step in progress (the hold
    rule) under Jacobi and in the recorded rows."""
    path = _paper(tmp_path, native_fmus, stop_time=2.301, algorithm=algorithm, **({"order": order} if order else {}))
    doc = yaml.safe_load(path.read_text())
    doc["fmus"]["controller"]["step"] = controller_step
    doc["fmus"]["controller"]["parameters"]["sample_time"] = controller_step
    doc["fmus"]["motor"]["step"] = doc["fmus"]["rig"]["step"] = plant_step
    doc["output"]["interval"] = 5.0e-5
    path = write_scenario(tmp_path, doc, "multirate.yaml")
    _assert_same(*_both(path))


def test_the_compiled_loop_writes_the_python_loops_csv_on_the_python_fmus(built_fmus, tmp_path):
    path = write_scenario(tmp_path, plant_step_document(built_fmus, stop_time=0.05))
    _assert_same(*_both(path))


@pytest.mark.parametrize("signal", [
    {"table": {"time": [0.0, 0.01, 0.03], "value": [0.06, 0.3, 0.1], "interpolation": "linear"}},
    {"table": {"time": [0.0, 0.01, 0.03], "value": [0.06, 0.3, 0.1], "interpolation": "hold"}},
    {"ramp": {"from": 0.06, "to": 0.3, "start": 0.005, "duration": 0.02}},
], ids=["table-linear", "table-hold", "ramp"])
def test_every_kind_of_signal_gives_the_python_loops_csv(native_fmus, tmp_path, signal):
    doc = plant_step_document(native_fmus, stop_time=0.05)
    doc["inputs"]["rig.mu0"] = signal
    _assert_same(*_both(write_scenario(tmp_path, doc)))


def test_a_failing_step_ends_both_loops_alike(native_fmus, tmp_path):
    path = write_scenario(tmp_path, plant_step_document(native_fmus, stop_time=0.05))
    # a step size the rig refuses at initialisation: its first step reports it
    python, compiled = _both(path, "--set", "rig.step_size=-1")
    _assert_same(python, compiled, status="failed")
    assert "step_size" in python[2]["message"]


def test_a_wall_clock_timeout_ends_the_compiled_loop_with_every_row_up_to_it(native_fmus, tmp_path):
    path = _paper(tmp_path, native_fmus, stop_time=60.0)
    result, csv, meta = _run(path, "auto", "--timeout", "0.3")
    assert meta["status"] == "timeout" and "wall-clock timeout of 0.3 s" in meta["message"], result.stderr
    lines = csv.read_text().splitlines()
    assert len(lines) == meta["rows"] + 1 and meta["rows"] > 100  # the header, then every row


def test_runs_the_compiled_loop_cannot_take_are_named(native_fmus, tmp_path):
    from cosim.master import compiled_loop
    from cosim.master.execution import Execution
    from cosim.master.run import _instantiate
    from cosim.master.simulator import close_all
    from cosim.scenario.load import load_scenario

    doc = yaml.safe_load(_paper(tmp_path, native_fmus).read_text())
    doc["events"] = [{"time": 0.1, "variable": "rig.mu0", "action": "override", "value": 0.2}]
    scenario = load_scenario(write_scenario(tmp_path, doc, "events.yaml"))
    simulators = _instantiate(scenario, tmp_path / "work")
    try:
        execution = Execution(scenario, simulators)
        execution.initialise()
        assert compiled_loop.unfit_reason(execution.loop_plan()) == "the scenario has events"
    finally:
        close_all(simulators)


def test_without_a_c_compiler_a_run_says_so_in_one_line_and_takes_the_python_loop(built_fmus, tmp_path):
    path = write_scenario(tmp_path, plant_step_document(built_fmus, stop_time=0.01))
    env = {**os.environ, "PATH": str(tmp_path), "CC": "", "COSIM_CACHE": str(tmp_path / "cache")}
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path), "--out",
                             str(tmp_path / "out.csv")], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    notes = [line for line in result.stderr.splitlines() if "C compiler" in line]
    assert len(notes) == 1 and "no C compiler found" in notes[0] and "run in Python" in notes[0], result.stderr
    assert json.loads((tmp_path / "out.meta.json").read_text())["loop"] == "python"


def _by_hand(jacobi: bool) -> list[str]:
    """tests/c_host/master_loop_harness.c's two fake FMUs, stepped here as the loop must step them:
    the gain every tick, the integrator every second tick over two (multi-rate); rows on the even
    ticks, before the steps, when both have just ended a step."""
    gain_y, integ_y, integ_u, lines = 0.0, 1.0, 0.0, []
    for k in range(8):
        t = k * 100000 / 1e9
        if k % 2 == 0:
            lines.append("\t".join(["1" if jacobi else "0", *(f"{v!r}" for v in (t, gain_y, integ_y, integ_u, 42.0))]))
        held = gain_y
        gain_y = 0.5 * (1.0 + k)
        if k % 2:
            continue  # the integrator is in the middle of its step
        integ_u = held if jacobi else gain_y  # Jacobi: the gain's output as of tick k, from before its step
        if t >= 0.00045:
            lines.append(f"failure\t{int(jacobi)}\t{k}\t1\t2\t3")
            return lines
        integ_y = integ_y + 2e-4 * integ_u
    return lines


def test_the_c_loop_runs_clean_under_address_and_undefined_behaviour_sanitizers(tmp_path):
    """native/master_loop.c with two fake FMUs in a C program built with -fsanitize=address,undefined:
    Gauss-Seidel and Jacobi, a signal, a link, an integer output, a constant column, a failing step;
    the rows are the ones worked out by hand."""
    import shutil

    from cosim.fmu.native_build import native_source_dir

    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    harness = tmp_path / "harness"
    subprocess.run(["gcc", "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-fsanitize=address,undefined",
                    "-fno-omit-frame-pointer", "-fno-sanitize-recover=undefined", f"-I{native_source_dir()}",
                    str(native_source_dir() / "master_loop.c"),
                    str(PROJECT / "tests" / "c_host" / "master_loop_harness.c"), "-o", str(harness), "-lm"], check=True)
    run = subprocess.run([str(harness)], capture_output=True, text=True, env={"ASAN_OPTIONS": "detect_leaks=1"})
    assert run.returncode == 0 and "runtime error" not in run.stderr and "Sanitizer" not in run.stderr, run.stderr
    printed = [line.split("\t") for line in run.stdout.splitlines()]
    expected = [line.split("\t") for line in _by_hand(False) + _by_hand(True)]
    as_numbers = [[float(x) if x != "failure" else x for x in line] for line in printed]
    assert as_numbers == [[float(x) if x != "failure" else x for x in line] for line in expected]
