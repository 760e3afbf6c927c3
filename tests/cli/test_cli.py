"""The command line: exit codes, one-line errors, results on disk."""
import subprocess
import sys

import pandas as pd
import pytest


def cosim(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *args], capture_output=True,
                          text=True, cwd=cwd)


def test_reference_writes_csv_plot_and_summary(tmp_path):
    out = tmp_path / "ref.csv"
    result = cosim("reference", "--stop-time", "0.02", "--out", str(out))
    assert result.returncode == 0, result.stderr
    frame = pd.read_csv(out)
    assert frame.columns[0] == "time"
    assert frame["time"].iloc[-1] == pytest.approx(0.02)
    assert {"rig.omega_roller", "rig.creepage", "motor.T_e", "controller.T_e_ref"} <= set(frame)
    assert out.with_suffix(".png").stat().st_size > 10_000
    assert "real-time factor" in result.stdout
    assert "peak |creepage|" in result.stdout


@pytest.mark.parametrize("args, fragment", [
    (["reference", "--stop-time", "-1"], "'--stop-time'"),
    (["reference", "--output-interval", "3e-5"], "output_interval"),
    (["reference", "--reading", "sideways"], "'--reading'"),
    (["reference", "--bogus"], "--bogus"),
    (["frobnicate"], "frobnicate"),
])
def test_bad_input_is_one_line_and_exit_code_2(args, fragment, tmp_path):
    result = cosim(*args, "--out", str(tmp_path / "x.csv")) if args[0] == "reference" else cosim(*args)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("cosim: error:")
    assert fragment in lines[0]
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "x.csv").exists()


def test_build_writes_every_fmu_then_reports_them_up_to_date(tmp_path):
    first = cosim("build", "--out", str(tmp_path))
    assert first.returncode == 0, first.stderr
    assert sorted(p.name for p in tmp_path.glob("*.fmu")) == [
        "OracleController.fmu", "ReadhesionController.fmu", "RollerRig.fmu",
        "TractionMotor.fmu"]
    assert first.stdout.count(" built ") == 4
    second = cosim("build", "--out", str(tmp_path))
    assert second.stdout.count("up to date") == 4
    assert {oct(p.stat().st_mode & 0o777) for p in tmp_path.glob("*.fmu")} == {oct(0o666 & ~current_umask())}


def current_umask() -> int:
    import os

    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_build_of_an_unknown_fmu_is_bad_input():
    result = cosim("build", "Pantograph")
    assert result.returncode == 2 and "unknown FMU 'Pantograph'" in result.stderr


# ---- run, validate, info, plot -------------------------------------------------------
import json
import os
import shutil

import yaml
from scenario_util import PROJECT, plant_step_document, write_scenario


def _scenario(built_fmus, folder, **changes):
    doc = plant_step_document(built_fmus)
    doc["output"]["csv"] = str(folder / "out.csv")
    doc.update(changes)
    return write_scenario(folder, doc)


def test_run_writes_csv_and_metadata_and_prints_a_summary(built_fmus, tmp_path):
    result = cosim("run", "--quiet", str(_scenario(built_fmus, tmp_path)))
    assert result.returncode == 0, result.stderr
    assert "completed at t=0.04 s" in result.stdout and "real-time factor" in result.stdout
    assert "peak |creepage|" in result.stdout
    assert pd.read_csv(tmp_path / "out.csv")["time"].iloc[-1] == pytest.approx(0.04)
    assert json.loads((tmp_path / "out.meta.json").read_text())["completed"] is True


def test_run_options_set_stop_time_step_and_out(built_fmus, tmp_path):
    out = tmp_path / "elsewhere" / "custom.csv"
    result = cosim("run", "--quiet", str(_scenario(built_fmus, tmp_path)), "--out", str(out),
                   "--stop-time", "0.02", "--step", "controller=2e-4", "--set", "rig.mu0=0.3",
                   "--set", "rig.F_N=4000")
    assert result.returncode == 0, result.stderr
    frame = pd.read_csv(out)
    assert frame["time"].iloc[-1] == pytest.approx(0.02)
    assert (frame["rig.mu0"] == 0.3).all()
    meta = json.loads(out.with_suffix(".meta.json").read_text())
    assert meta["fmus"]["controller"]["step"] == 2e-4
    assert meta["fmus"]["rig"]["parameters"]["F_N"] == 4000.0


@pytest.mark.parametrize("args, fragment", [
    (["--set", "rig.mu00=0.3"], "rig has no variable 'mu00' (did you mean 'mu0'?)"),
    (["--set", "rig.mu0"], "--set 'rig.mu0': expected NAME=VALUE"),
    (["--step", "motr=1e-4"], "--step motr: unknown instance (did you mean 'motor'?)"),
    (["--stop-time", "-1"], "stop_time: must be after start_time"),
    (["--set", "rig.creepage=1"], "rig.creepage is an output"),
])
def test_bad_run_options_are_bad_input(built_fmus, tmp_path, args, fragment):
    result = cosim("run", "--quiet", str(_scenario(built_fmus, tmp_path)), *args)
    assert result.returncode == 2, result.stdout + result.stderr
    assert fragment in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "out.csv").exists()


@pytest.mark.parametrize("assignment", ["controller.readhesion_enabled=no", "controller.omega_ref=fast"],
                         ids=["parameter", "input"])
def test_a_set_value_that_is_neither_a_number_nor_true_or_false_is_one_line(built_fmus, tmp_path, assignment):
    """Issue 27: a second line followed, about the value 0.0 the first had been replaced with."""
    result = cosim("run", "--quiet", str(_scenario(built_fmus, tmp_path)), "--set", assignment)
    name, _, text = assignment.partition("=")
    assert result.returncode == 2
    assert result.stderr.splitlines() == [f"cosim: error: --set {name}: expected a number or true/false, "
                                          f"got {text!r}"]


def test_failed_run_exits_1_naming_instance_and_time(built_fmus, tmp_path):
    events = [{"time": 0.002, "variable": "motor.T_e_ref", "action": "override", "value": float("inf")}]
    result = cosim("run", "--quiet", str(_scenario(built_fmus, tmp_path, events=events)))
    assert result.returncode == 1
    assert "run failed: motor: fmi2DoStep at t=0.002 s returned discard" in result.stderr
    assert "input T_e_ref is inf" in result.stderr


def test_info_lists_variables_with_units(built_fmus):
    result = cosim("info", str(built_fmus["RollerRig"]))
    assert result.returncode == 0
    assert "creep_force" in result.stdout and "N.m" in result.stdout and "co-simulation" in result.stdout
    bad = cosim("info", "nowhere.fmu")
    assert bad.returncode == 2 and "nowhere.fmu: file not found" in bad.stderr


def test_plot_draws_chosen_columns(built_fmus, tmp_path):
    assert cosim("run", "--quiet", str(_scenario(built_fmus, tmp_path))).returncode == 0
    result = cosim("plot", str(tmp_path / "out.csv"), "rig.creepage", "motor.T_e")
    assert result.returncode == 0 and (tmp_path / "out.png").stat().st_size > 10_000
    bad = cosim("plot", str(tmp_path / "out.csv"), "rig.creepge")
    assert bad.returncode == 2 and "no column 'rig.creepge' (did you mean 'rig.creepage'?)" in bad.stderr


@pytest.fixture()
def project_copy(tmp_path):
    """The shipped scenarios in a scratch project: their FMUs build into its fmus/."""
    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")
    return tmp_path


def test_shipped_scenarios_validate(project_copy):
    for path in sorted((project_copy / "scenarios").glob("*.yaml")):
        result = cosim("validate", str(path))
        assert result.returncode == 0, f"{path.name}: {result.stderr}"
        assert "warning" not in result.stderr, f"{path.name}: {result.stderr}"
    assert sorted(p.name for p in (project_copy / "fmus").glob("*.fmu")) == [
        "ReadhesionController.fmu", "RollerRig.fmu", "TractionMotor.fmu"]


def test_the_summary_says_which_builds_and_loop_ran_and_where_the_fmus_were_built(project_copy):
    """Issue 27: a scenario copied out of the repository built three FMUs beside the copy, unsaid."""
    scenario = project_copy / "scenarios" / "plant-step.yaml"
    first = cosim("run", "--quiet", str(scenario))
    assert first.returncode == 0, first.stderr
    fmus = project_copy / "fmus"
    assert (f"  ran: controller Python, motor Python, rig Python; loop compiled (C); FMUs in {fmus} "
            f"(built now: ReadhesionController.fmu, TractionMotor.fmu, RollerRig.fmu)") in first.stdout.splitlines()
    again = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(scenario)], capture_output=True,
                           text=True, env={**os.environ, "COSIM_LOOP": "python"})
    assert again.returncode == 0, again.stderr
    assert (f"  ran: controller Python, motor Python, rig Python; loop Python; FMUs in {fmus}"
            in again.stdout.splitlines())


def test_a_run_whose_stderr_is_not_a_terminal_prints_progress_lines_unless_quiet(built_fmus, tmp_path):
    path = _scenario(built_fmus, tmp_path, stop_time=0.4)  # 4000 steps: progress at every 1000
    result = cosim("run", str(path))
    assert result.returncode == 0, result.stderr
    shares = [line.split(": ")[1].split(" ")[0] for line in result.stderr.splitlines()]
    assert shares == ["25%", "50%", "75%", "100%"], result.stderr
    assert "plant-step: 100% (t=0.4 of 0.4 s, " in result.stderr
    quiet = cosim("run", "--quiet", "--force", str(path))
    assert quiet.returncode == 0 and quiet.stderr == ""


def test_paper_study_runs_both_scenarios_and_draws_the_comparison(project_copy):
    result = cosim("run", "--quiet", str(project_copy / "scenarios" / "paper.yaml"), "--stop-time", "0.6")
    assert result.returncode == 0, result.stderr
    results = project_copy / "results"
    for name in ("paper-without-controller", "paper-with-controller"):
        assert pd.read_csv(results / f"{name}.csv")["time"].iloc[-1] == pytest.approx(0.6)
    figures = {p.name for p in (results / "paper").glob("*.png")}
    assert {"fig10-wheel-speed.png", "fig11-roller-speed.png", "fig12-creepage.png",
            "fig13-creep-force.png", "fig14-creepage-force.png"} <= figures
    assert (results / "paper" / "report.md").exists()


@pytest.mark.parametrize("debug", [False, True], ids=["default", "COSIM_DEBUG"])
def test_an_internal_error_is_one_line_exit_1_or_a_traceback_on_request(built_fmus, monkeypatch, capsys, debug):
    from cosim import cli
    from cosim.fmu import fmu_info

    def broken(fmu):
        raise ValueError("a bug of ours")

    monkeypatch.setattr(fmu_info, "describe", broken)
    if debug:
        monkeypatch.setenv("COSIM_DEBUG", "1")
        with pytest.raises(ValueError, match="a bug of ours"):
            cli.main(["info", str(built_fmus["RollerRig"])])
        return
    monkeypatch.delenv("COSIM_DEBUG", raising=False)
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["info", str(built_fmus["RollerRig"])])
    assert exit_info.value.code == 1
    assert capsys.readouterr().err.splitlines() == [
        "cosim: error: internal error: ValueError: a bug of ours (set COSIM_DEBUG=1 for the traceback, "
        "and please report it)"]


def test_help_lists_every_command_whole_in_the_order_of_the_work_and_h_is_help():
    from cosim.cli import COMMAND_SUMMARIES, main

    short, long = cosim("-h"), cosim("--help")
    assert short.returncode == 0 and short.stdout == long.stdout
    listed = [line.split()[0] for line in short.stdout.split("Commands:")[1].splitlines() if line.strip()]
    assert listed == list(COMMAND_SUMMARIES)  # in the order of the work, not alphabetical
    assert set(listed) == set(main.commands)
    for name, summary in COMMAND_SUMMARIES.items():
        assert summary in short.stdout  # whole, not cut mid-phrase
    assert cosim("run", "-h").returncode == 0


def test_output_closed_early_is_a_one_line_error_not_an_internal_one(built_fmus):
    """cosim info FMU | head -1: the reader has gone; cosim says so in one line, no traceback."""
    import os

    read_end, write_end = os.pipe()
    os.close(read_end)  # the reader left before cosim wrote: the first write breaks the pipe
    try:
        process = subprocess.run([sys.executable, "-m", "cosim.cli", "info", str(built_fmus["ReadhesionController"])],
                                 stdout=write_end, stderr=subprocess.PIPE, timeout=60)
    finally:
        os.close(write_end)
    lines = process.stderr.decode().strip().splitlines()
    assert process.returncode == 2, process.stderr
    assert len(lines) == 1 and "broken pipe" in lines[0] and "report" not in lines[0], lines


def test_the_summary_says_what_the_real_time_factor_is_and_profiles_only_when_asked(built_fmus, tmp_path):
    plain = cosim("run", "--quiet", str(_scenario(built_fmus, tmp_path)))
    assert plain.returncode == 0, plain.stderr
    assert "simulated seconds per wall-clock second" in plain.stdout
    assert "doStep" not in plain.stdout
    profiled = cosim("run", "--quiet", "--force", "--profile", str(_scenario(built_fmus, tmp_path)))
    assert profiled.returncode == 0, profiled.stderr
    assert "wall time in doStep: controller" in profiled.stdout and "in the master" in profiled.stdout


def _renamed(doc: dict, names: dict) -> dict:
    """``doc`` with its instances renamed (``names``: old -> new) everywhere they appear."""
    import re

    text = yaml.safe_dump(doc, sort_keys=False)
    for old, new in names.items():
        text = re.sub(rf"(?<![\w.]){old}(?=\.|:|,|\]| *$)", new, text, flags=re.M)
    return yaml.safe_load(text)


def test_renamed_instances_keep_the_summary_and_record_their_roles(built_fmus, tmp_path):
    """Key figures read through roles: with the instances called my_rig, m and c (inferred from
    the FMUs' outputs) the run summary has the same friction-phase line as with rig, motor, controller."""
    plain = cosim("run", "--quiet", str(_scenario(built_fmus, tmp_path)))
    doc = _renamed(plant_step_document(built_fmus), {"rig": "my_rig", "motor": "m", "controller": "c"})
    doc["output"]["csv"] = str(tmp_path / "renamed.csv")
    assert "my_rig" in doc["fmus"] and "rig" not in doc["fmus"]
    renamed = cosim("run", "--quiet", str(write_scenario(tmp_path, doc, "renamed.yaml")))
    assert plain.returncode == 0 and renamed.returncode == 0, renamed.stderr
    line = [x for x in plain.stdout.splitlines() if "peak |creepage|" in x]
    assert line and line == [x for x in renamed.stdout.splitlines() if "peak |creepage|" in x]
    meta = json.loads((tmp_path / "renamed.meta.json").read_text())
    assert meta["roles"] == {"rig": "my_rig", "controller": "c", "motor": "m"}


def test_a_role_naming_an_unknown_instance_is_refused(built_fmus, tmp_path):
    result = cosim("validate", str(_scenario(built_fmus, tmp_path, roles={"rig": "rgi"})))
    assert result.returncode == 2
    assert "roles.rig: unknown instance 'rgi' (did you mean 'rig'?)" in result.stderr


@pytest.mark.parametrize("roles, fragment", [
    ({"rig": "controller"}, "roles.rig: controller has no output creep_force, creepage, omega_roller: not a rig"),
    ({"rig": "rig", "motor": "rig"}, "roles: an instance plays one role at most"),
    ({"rig": "rig.creepage"}, "roles.rig: rig.creepage has no output"),
])
def test_a_role_given_to_an_instance_that_cannot_play_it_is_refused(built_fmus, tmp_path, roles, fragment):
    result = cosim("validate", str(_scenario(built_fmus, tmp_path, roles=roles)))
    assert result.returncode == 2 and fragment in result.stderr, result.stderr


def test_export_of_a_study_says_so_in_one_line(tmp_path):
    result = cosim("export", str(PROJECT / "scenarios" / "paper.yaml"), "--format", "ssp", "--out", str(tmp_path))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [
        f"cosim: error: {PROJECT / 'scenarios' / 'paper.yaml'}: this is a study, not a scenario: "
        f"export one of the scenarios it runs"]
