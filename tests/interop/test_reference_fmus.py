"""Third-party FMUs in our master: the FMI project's Reference FMUs (third_party/reference_fmus,
cosim/fmu/reference_fmus.py), FMI 2.0 and FMI 3.0 co-simulation, each run from a one-FMU
scenario and compared with ``cosim compare`` against the reference result its sources ship.

The reference results (``<Model>_out.csv``) are the output of each model's default experiment:
the co-simulation FMU stepped with the default experiment's step size as communication step and
output interval, the model integrated inside by the same fixed-step forward Euler
(``FIXED_SOLVER_STEP`` of its config.h) in both FMI versions. Our scenario takes the same stop
time and the same step, so the values are the same computation and come out the same to the bit
(``MEASURED``). What differs is the time column: the reference's times are sums of steps
(0.30000000000000004), ours integer nanoseconds (0.3), at most 3.6e-15 s apart. So the tube is
1e-9 s wide in time (far below any step, 0.01 s the smallest) and 1e-12 of each signal's range
high: room for the time grids' rounding, none for a different computation (one Euler step of any
of these models changes a value by far more).
"""
import subprocess
import sys

import pandas as pd
import pytest
from click.testing import CliRunner

from cosim.fmu.reference_fmus import MODELS, build_all, reference_result
from cosim.cli import main
from cosim.errors import InputError
from cosim.master.run import run_scenario
from scenario_util import write_scenario

#: model: (stop time, step) of its default experiment (FMI2.xml and FMI3.xml: the same); Feedthrough
#: names no step, its reference result has rows every 0.1 s
EXPERIMENTS = {"BouncingBall": (3.0, 0.01), "Dahlquist": (10.0, 0.1), "Stair": (10.0, 0.2),
               "VanDerPol": (20.0, 0.01), "Feedthrough": (2.0, 0.1)}
#: the reference result's signals each FMI version has (the result is the FMI 3.0 build's; Feedthrough's
#: String and Binary outputs are not numbers, and FMI 2.0's Feedthrough has fewer types)
FEEDTHROUGH_FMI2 = ["Float64_continuous_output", "Float64_discrete_output", "Int32_output", "Boolean_output",
                    "Enumeration_output"]
TUBE = ["--time-tolerance", "1e-9", "--rel-tolerance", "1e-12", "--abs-tolerance", "0"]
#: the largest |ours - reference| per model and FMI version, row by row, as measured (docs/third-party.md)
MEASURED = {(m, v): 0.0 for m in MODELS for v in (2, 3)}


@pytest.fixture(scope="session")
def reference_fmus(tmp_path_factory):
    """The five Reference FMUs, FMI 2.0 and 3.0, compiled once a test session (about 10 s on 2 cores)."""
    try:
        return build_all(tmp_path_factory.mktemp("reference-fmus"))
    except InputError as exc:  # no C compiler
        pytest.skip(str(exc))


def one_fmu_document(fmu, model: str, csv, inputs=None) -> dict:
    stop, step = EXPERIMENTS[model]
    return {"name": f"reference-{model}", "start_time": 0.0, "stop_time": stop, "algorithm": "gauss-seidel",
            "order": ["m"], "fmus": {"m": {"path": str(fmu), "step": step}}, "connections": [],
            "inputs": inputs or {}, "output": {"csv": str(csv), "interval": step, "variables": ["m.*"]}}


def signals(model: str, version: int) -> list[str]:
    columns = list(pd.read_csv(reference_result(model), nrows=0).columns[1:])
    if model != "Feedthrough":
        return columns
    return FEEDTHROUGH_FMI2 if version == 2 else [c for c in columns if c not in ("String_output", "Binary_output")]


def cosim_compare(reference, test, names: list[str]):
    """``cosim compare`` (in this process: the command's own code, without a new interpreter's start)."""
    arguments = ["compare", str(reference), str(test), "--rename", "m.=", *TUBE]
    for name in names:
        arguments += ["--signals", name]
    return CliRunner().invoke(main, arguments)


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("model", MODELS)
def test_the_reference_fmu_in_our_master_matches_its_reference_result(reference_fmus, model, version, tmp_path):
    doc = one_fmu_document(reference_fmus[(model, version)], model, tmp_path / "ours.csv")
    run = run_scenario(write_scenario(tmp_path, doc), progress=False)
    assert run.status.completed, run.status.message
    assert run.scenario.fmus["m"].model_description.fmiVersion == f"{version}.0"
    names = signals(model, version)
    result = cosim_compare(reference_result(model), run.csv, names)
    assert result.exit_code == 0, result.output
    assert f"{len(names)} of {len(names)} signals pass" in result.output
    ours, reference = pd.read_csv(run.csv), pd.read_csv(reference_result(model))
    assert len(ours) == len(reference)  # row for row: the same grid
    for name in names:
        deviation = (ours[f"m.{name}"] - reference[name].replace({"false": 0, "true": 1}).astype(float)).abs().max()
        assert deviation <= MEASURED[(model, version)], (name, deviation)


@pytest.mark.parametrize("process", ["shared", "own"])
@pytest.mark.parametrize("version", [2, 3])
def test_stair_asks_to_end_the_simulation_at_9_s_and_the_run_ends_there(reference_fmus, version, process, tmp_path):
    """Stair counts to 10 and then asks to end the simulation (FMI 3.0: terminateSimulation from
    fmi3DoStep; FMI 2.0: fmi2Discard, then fmi2Terminated): the run ends after that step, as the
    reference result does, where the scenario would go on to 10 s; also from a process of its own."""
    doc = one_fmu_document(reference_fmus[("Stair", version)], "Stair", tmp_path / "ours.csv")
    doc["fmus"]["m"]["process"] = process
    run = run_scenario(write_scenario(tmp_path, doc), progress=False)
    assert run.status.completed and run.status.time_reached == 9.0, run.status.message
    assert run.status.message == "m asked to end the simulation at t=9 s (FMI terminateSimulation)"
    counter = pd.read_csv(run.csv)["m.counter"]
    assert len(counter) == 46 and counter.iloc[-1] == 10
    if process == "shared":
        assert run.status.loop_note == ("m may ask to end the simulation (fmi2Terminated), which the Python loop "
                                        "handles" if version == 2 else
                                        "m is an FMI 3.0 FMU; the compiled loop calls FMI 2.0 only")


#: Feedthrough's inputs set from the scenario (constant signals): each output is its input
FEEDTHROUGH_INPUTS = {2: {"Float64_continuous_input": 3.25, "Float64_discrete_input": -1.5, "Int32_input": -7,
                          "Boolean_input": True, "Enumeration_input": 2},
                      3: {"Float64_continuous_input": 3.25, "Float64_discrete_input": -1.5, "Float32_continuous_input": 0.5,
                          "Int8_input": -128, "UInt8_input": 255, "Int16_input": -32768, "UInt16_input": 65535,
                          "Int32_input": -2147483648, "UInt32_input": 4294967295, "Int64_input": -2 ** 53,
                          "UInt64_input": 2 ** 53, "Boolean_input": True, "Enumeration_input": 2}}


@pytest.mark.parametrize("version", [2, 3])
def test_feedthrough_passes_every_input_type_to_its_output(reference_fmus, version, tmp_path):
    inputs = FEEDTHROUGH_INPUTS[version]
    doc = one_fmu_document(reference_fmus[("Feedthrough", version)], "Feedthrough", tmp_path / "ours.csv",
                           {f"m.{name}": value for name, value in inputs.items()})
    run = run_scenario(write_scenario(tmp_path, doc), progress=False)
    assert run.status.completed, run.status.message
    last = pd.read_csv(run.csv).iloc[-1]
    for name, value in inputs.items():
        assert last[f"m.{name.replace('_input', '_output')}"] == float(value), name


@pytest.mark.parametrize("version", [2, 3])
def test_a_model_exchange_only_fmu_is_refused_in_one_line_naming_it(reference_fmus, version, tmp_path):
    import re
    import zipfile

    fmu = reference_fmus[("Dahlquist", version)]
    broken = tmp_path / "OnlyME.fmu"
    with zipfile.ZipFile(fmu) as source, zipfile.ZipFile(broken, "w") as target:
        for item in source.infolist():
            data = source.read(item)
            if item.filename == "modelDescription.xml":
                data = re.sub(r"<CoSimulation\b[^>]*?(/>|>.*?</CoSimulation>)", "", data.decode(), flags=re.S).encode()
            target.writestr(item, data)
    path = write_scenario(tmp_path, one_fmu_document(broken, "Dahlquist", tmp_path / "ours.csv"))
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path)],
                            capture_output=True, text=True)
    assert result.returncode == 2
    assert f"{broken} has no co-simulation interface (a model-exchange-only FMU)" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr



def test_the_tube_fails_a_run_of_another_computation(reference_fmus, tmp_path):
    """The tube has room for the time grids only: Dahlquist with its k changed by one part in 1e9
    (x changes by about 1e-10, 100 times the tube's half-height) fails."""
    doc = one_fmu_document(reference_fmus[("Dahlquist", 3)], "Dahlquist", tmp_path / "ours.csv")
    doc["fmus"]["m"]["parameters"] = {"k": 1.0 + 1e-9}
    run = run_scenario(write_scenario(tmp_path, doc), progress=False)
    result = cosim_compare(reference_result("Dahlquist"), run.csv, ["x"])
    assert result.exit_code == 1 and "FAIL  x  outside the tube" in result.output, result.output


def test_without_the_vendored_sources_the_build_says_so_in_one_line(tmp_path, monkeypatch, capsys):
    """An installed package carries no third_party/: one line naming the folder, exit 1."""
    from cosim.errors import RunError
    from cosim.fmu import reference_fmus

    with pytest.raises(RunError, match=r"not in .*missing \(no BouncingBall/model.c\)"):
        build_all(tmp_path / "out", models=("BouncingBall",), versions=(2,), sources=tmp_path / "missing")
    monkeypatch.setattr(reference_fmus, "source_dir", lambda: tmp_path / "missing")
    assert reference_fmus.main([str(tmp_path / "out")]) == 1
    error = capsys.readouterr().err
    assert error.startswith("reference_fmus: the Reference FMUs' sources are not in ") and error.count("\n") == 1
