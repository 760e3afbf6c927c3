"""cosim compare: tube comparison with value and time tolerances."""
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from cosim.cli import main


def write(path, time, **columns):
    pd.DataFrame({"time": time, **columns}).to_csv(path, index=False)
    return path


@pytest.fixture
def reference(tmp_path):
    t = np.linspace(0.0, 1.0, 1001)
    return write(tmp_path / "ref.csv", t, step=np.where(t < 0.5, 0.0, 1.0), wave=np.sin(2 * np.pi * t))


def compare(ref, test, *options):
    result = CliRunner().invoke(main, ["compare", str(ref), str(test), *options])
    return result.exit_code, result.stdout + result.stderr


def test_identical_files_pass(reference):
    code, out = compare(reference, reference)
    assert code == 0 and "2 of 2 signals pass" in out


def test_noise_inside_the_tolerance_passes(reference, tmp_path):
    ref = pd.read_csv(reference)
    rng = np.random.default_rng(1)
    # bounded noise, at most half the tube's half-height of max(1e-3, 1e-3 x range)
    noisy = write(tmp_path / "noisy.csv", ref["time"], step=ref["step"] + rng.uniform(-5e-4, 5e-4, len(ref)),
                  wave=ref["wave"] + rng.uniform(-5e-4, 5e-4, len(ref)))
    code, out = compare(reference, noisy, "--rel-tolerance", "1e-3", "--abs-tolerance", "1e-3")
    assert code == 0, out


def test_a_bias_outside_the_tolerance_fails_naming_signal_and_excess(reference, tmp_path):
    ref = pd.read_csv(reference)
    biased = write(tmp_path / "biased.csv", ref["time"], step=ref["step"], wave=ref["wave"] + 0.05)
    code, out = compare(reference, biased, "--rel-tolerance", "1e-3")
    assert code == 1
    assert "PASS  step" in out and "FAIL  wave  outside the tube by up to 0.048" in out


def test_a_missing_signal_fails(reference, tmp_path):
    ref = pd.read_csv(reference)
    partial = write(tmp_path / "partial.csv", ref["time"], step=ref["step"])
    code, out = compare(reference, partial)
    assert code == 1 and "FAIL  wave  missing in the test file" in out


def test_a_different_time_grid_is_fine(reference, tmp_path):
    t = np.linspace(0.0, 1.0, 737)
    other = write(tmp_path / "grid.csv", t, step=np.where(t < 0.5, 0.0, 1.0), wave=np.sin(2 * np.pi * t))
    code, out = compare(reference, other, "--time-tolerance", "2e-3")
    assert code == 0, out


@pytest.mark.parametrize("shift, expected", [(0.004, 0), (0.02, 1)])
def test_a_step_shifted_within_the_time_tolerance_passes_and_beyond_it_fails(reference, tmp_path,
                                                                             shift, expected):
    ref = pd.read_csv(reference)
    t = ref["time"]
    shifted = write(tmp_path / "shifted.csv", t, step=np.where(t < 0.5 + shift, 0.0, 1.0), wave=ref["wave"])
    code, out = compare(reference, shifted, "--time-tolerance", "0.005")
    assert code == expected, out
    if expected:
        assert "FAIL  step" in out and "at t=0.50" in out


def test_failing_signals_are_drawn(reference, tmp_path):
    ref = pd.read_csv(reference)
    biased = write(tmp_path / "biased.csv", ref["time"], step=ref["step"], wave=ref["wave"] * 1.1)
    code, _ = compare(reference, biased, "--plot", str(tmp_path / "plots"))
    assert code == 1
    assert [p.name for p in (tmp_path / "plots").iterdir()] == ["wave.png"]


def test_bad_input_is_exit_code_2(reference, tmp_path):
    code, out = compare(reference, tmp_path / "nowhere.csv")
    assert code == 2 and "nowhere.csv: file not found" in out
    (tmp_path / "nottime.csv").write_text("a,b\n1,2\n3,4\n")
    code, out = compare(reference, tmp_path / "nottime.csv")
    assert code == 2 and "no 'time' column" in out
    code, out = compare(reference, reference, "--rel-tolerance", "-1")
    assert code == 2 and "relative tolerance must be a number >= 0" in out
    for bad_time in ("0\ninf", "0\nnan", "1\n0", "0\nsoon"):
        (tmp_path / "badtime.csv").write_text(f"time,a\n{bad_time.replace(chr(10), ',1' + chr(10))},1\n")
        code, out = compare(reference, tmp_path / "badtime.csv")
        assert code == 2 and "the time column must be finite numbers that do not decrease" in out, bad_time


def test_a_file_that_is_not_a_table_is_one_whole_line(reference, tmp_path):
    """Issue 27: `cosim compare X.csv X.meta.json` split pandas' message, its last line ')'."""
    (tmp_path / "x.meta.json").write_text('{\n  "status": "completed",\n  "rows": [1, 2, 3, 4, 5]\n}\n')
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "compare", str(reference),
                             str(tmp_path / "x.meta.json")], capture_output=True, text=True)
    assert result.returncode == 2
    [line] = result.stderr.splitlines()
    assert line.startswith(f"cosim: error: {tmp_path / 'x.meta.json'}: not a readable CSV table (")
    assert line.endswith(")") and "Expected" in line


def test_a_file_compared_with_itself_passes_at_the_tightest_tolerance(paper_study):
    """A result is inside its own tube at any tolerance: at rel 1e-9 and abs 1e-12, pyfunnel's
    tube, built in floating point, missed 4 of the paper result's signals by up to 1.6e-9
    (rig.omega_roller, v_wheel, v_roller, V; largest difference 0)."""
    paper = paper_study / "paper-with-controller.csv"
    code, out = compare(paper, paper, "--rel-tolerance", "1e-9", "--abs-tolerance", "1e-12")
    assert code == 0, [line for line in out.splitlines() if line.startswith("FAIL")]
    assert "FAIL" not in out


def test_one_point_outside_by_less_than_the_grid_resolution_still_fails(reference, tmp_path):
    """The exact path on one time grid still fails a point just outside the tube."""
    ref = pd.read_csv(reference)
    wave = ref["wave"].to_numpy().copy()
    wave[300] += 2.1e-3  # the half-height is max(1e-3, 1e-3 x 2) = 2e-3
    code, out = compare(reference, write(tmp_path / "one.csv", ref["time"], step=ref["step"], wave=wave),
                        "--rel-tolerance", "1e-3", "--abs-tolerance", "1e-3")
    assert code == 1 and "FAIL  wave" in out and "PASS  step" in out


def test_libcosim_logs_keep_instance_names_with_underscores(tmp_path):
    from cosim.interop.libcosim_logs import read_libcosim_logs

    logs = tmp_path / "logs"
    logs.mkdir()
    pd.DataFrame({"Time": [0.0, 0.1], "StepCount": [0, 1], "omega_roller": [1.0, 2.0]}).to_csv(
        logs / "my_rig_20261216_141708_358271.csv", index=False)
    pd.DataFrame({"Time": [0.0, 0.1], "StepCount": [0, 1], "T_e": [3.0, 4.0]}).to_csv(
        logs / "motor_20261216_141708_358272.csv", index=False)
    merged = read_libcosim_logs(logs)
    assert list(merged.columns) == ["time", "motor.T_e", "my_rig.omega_roller"]


@pytest.mark.parametrize("content", [b"\x00\xff\xfe binary", b"a,b\n1,2\n", b""])
def test_a_bad_libcosim_log_is_a_one_line_input_error(tmp_path, content):
    logs = tmp_path / "logs"
    logs.mkdir()
    (logs / "rig_20261216_141708_358271.csv").write_bytes(content)
    result = CliRunner().invoke(main, ["libcosim-csv", str(logs), "--out", str(tmp_path / "out.csv")])
    assert result.exit_code == 2, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and "rig_20261216_141708_358271.csv" in lines[0] and "report" not in lines[0], lines
    assert not (tmp_path / "out.csv").exists()


def test_excluded_signals_and_a_skipped_first_row_are_left_out(reference, tmp_path):
    """As libcosim logs it: an input 0 in the first row (before its first exchange), and a signal
    the two tools record differently."""
    t = np.linspace(0.0, 1.0, 1001)
    wave = np.sin(2 * np.pi * t)
    step = np.where(t < 0.5, 0.0, 1.0)
    step[0] = 7.0  # the first row only
    test = write(tmp_path / "test.csv", t, step=step, wave=wave + 1.0)
    code, out = compare(reference, test)
    assert code == 1 and "0 of 2 signals pass" in out
    code, out = compare(reference, test, "--skip-first", "--exclude", "wav*")
    assert code == 0 and "1 of 1 signals pass" in out and "wave" not in out
    code, out = compare(reference, test, "--exclude", "*")
    assert code == 2 and "no column matches * but not *" in out


def test_columns_under_another_prefix_fail_with_the_rename_that_maps_them_and_pass_with_it(reference, tmp_path):
    """Issue 27: a run against its container run failed 23 columns as missing (they were plant.rig.*),
    with no word of the prefix; the hint's own options make them compare."""
    ref = pd.read_csv(reference)
    ours = write(tmp_path / "ours.csv", ref["time"], **{"rig.step": ref["step"], "motor.wave": ref["wave"]})
    container = write(tmp_path / "container.csv", ref["time"],
                      **{"plant.rig.step": ref["step"], "plant.motor.wave": ref["wave"]})
    code, out = compare(ours, container)
    assert code == 1
    assert "FAIL  rig.step  missing in the test file (the test file has plant.rig.step: --rename plant.rig.=rig.)" in out
    assert "FAIL  motor.wave  missing in the test file (the test file has plant.motor.wave: " \
           "--rename plant.motor.=motor.)" in out
    code, out = compare(ours, container, "--rename", "plant.rig.=rig.", "--rename", "plant.motor.=motor.")
    assert code == 0 and "2 of 2 signals pass" in out
    code, out = compare(ours, container, "--rename", "plant.=")  # one prefix for both instances
    assert code == 0 and "2 of 2 signals pass" in out
    code, out = compare(container, ours, "--rename", "plant.=")  # either way round: both files renamed
    assert code == 0 and "2 of 2 signals pass" in out


def test_no_hint_where_two_columns_could_be_meant(reference, tmp_path):
    ref = pd.read_csv(reference)
    ours = write(tmp_path / "ours.csv", ref["time"], **{"rig.step": ref["step"]})
    other = write(tmp_path / "other.csv", ref["time"], **{"a.step": ref["step"], "b.step": ref["step"]})
    code, out = compare(ours, other)
    assert code == 1 and "FAIL  rig.step  missing in the test file\n" in out


@pytest.mark.parametrize("rename, message", [
    ("plant.rig.", "--rename plant.rig.: expected OLD=NEW, a column-name prefix and its replacement"),
    ("=rig.", "--rename =rig.: expected OLD=NEW"),
    ("a.=b.", "ours.csv: --rename gives two columns the name b.step"),
])
def test_a_bad_rename_is_one_line_exit_2(reference, tmp_path, rename, message):
    ref = pd.read_csv(reference)
    ours = write(tmp_path / "ours.csv", ref["time"], **{"a.step": ref["step"], "b.step": ref["step"]})
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "compare", str(ours), str(ours), "--rename", rename],
                            capture_output=True, text=True)
    assert result.returncode == 2
    [line] = result.stderr.splitlines()
    assert line.startswith("cosim: error: ") and message in line, line
