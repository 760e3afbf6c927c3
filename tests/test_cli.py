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


def test_build_writes_three_fmus_then_reports_them_up_to_date(tmp_path):
    first = cosim("build", "--out", str(tmp_path))
    assert first.returncode == 0, first.stderr
    assert sorted(p.name for p in tmp_path.glob("*.fmu")) == [
        "ReadhesionController.fmu", "RollerRig.fmu", "TractionMotor.fmu"]
    assert first.stdout.count(" built ") == 3
    second = cosim("build", "--out", str(tmp_path))
    assert second.stdout.count("up to date") == 3


def test_build_of_an_unknown_fmu_is_bad_input():
    result = cosim("build", "Pantograph")
    assert result.returncode == 2 and "unknown FMU 'Pantograph'" in result.stderr
