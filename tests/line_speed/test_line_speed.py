"""Traction at line speed (scenarios/line-speed.yaml, docs/line-speed.md): with re-adhesion control
the drive uses at least 90 % of the adhesion the low-adhesion patch offers, reaches the target
speed sooner than without, and keeps the wheel's creepage within the curve's optimum plus one
percentage point; without control the wheel spins far past the peak and the figures show what
that costs. The runs take the native FMUs (each back to back with its Python source,
tests/line_speed/test_native_line_speed.py) and, with --runslow, the Python ones."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from cosim.analysis import line_speed_report, traction

PROJECT = Path(__file__).resolve().parents[2]
#: the key figures settle by then: with control the train reaches 99 % of 20 m/s at 6.5 s, without at 9.4 s
STOP_TIME = 11.0


def _run(folder: Path, fmus: dict, control: bool) -> pd.DataFrame:
    document = yaml.safe_load((PROJECT / "scenarios" / "line-speed.yaml").read_text())
    for spec in document["fmus"].values():
        spec["path"] = str(fmus[Path(spec["path"]).stem])
        spec.pop("build", None)
    document["stop_time"] = STOP_TIME
    document["fmus"]["controller"]["parameters"]["readhesion_enabled"] = control
    document["output"]["csv"] = str(folder / f"control-{control}.csv")
    path = folder / f"line-speed-{control}.yaml"
    path.write_text(yaml.safe_dump(document, sort_keys=False))
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return pd.read_csv(folder / f"control-{control}.csv")


@pytest.fixture(scope="module", params=["native", pytest.param("python", marks=pytest.mark.slow)])
def line_speed_tables(request, tmp_path_factory, built_fmus):
    fmus = dict(built_fmus)
    if request.param == "native":
        fmus.update(request.getfixturevalue("native_fmus"))
    folder = tmp_path_factory.mktemp(f"line-speed-{request.param}")
    return folder, {control: _run(folder, fmus, control) for control in (False, True)}


@pytest.fixture(scope="module")
def line_speed_runs(line_speed_tables):
    contact = traction.Contact.of()
    return {control: traction.traction_figures(frame, contact) for control, frame in line_speed_tables[1].items()}


def test_the_report_shows_every_key_figure_and_its_verdicts_with_figures(line_speed_tables):
    from cosim.sweep.rig_parameters import RigParameters
    folder, tables = line_speed_tables
    rig = RigParameters(0.1, 3.0, 0.2, 5000.0, 0.895, 8.08e10, 1.3e-3, 1.2e-3, 4.37)  # the scenario's rig
    report = line_speed_report.write(tables[False], tables[True], folder / "report", rig).read_text()
    for _, label, _ in traction.TractionFigures.ROWS:
        assert f"| {label} |" in report
    assert report.count("- PASS:") == 3  # the three requirements with control
    for name in ("line-speed-overview.png", "line-speed-patch.png"):
        assert f"![{name}]({name})" in report and (folder / "report" / name).stat().st_size > 20_000


def test_with_control_the_drive_uses_at_least_90_percent_of_the_patchs_adhesion(line_speed_runs):
    with_control, without = line_speed_runs[True], line_speed_runs[False]
    assert with_control.patch_utilisation >= line_speed_report.UTILISATION_LIMIT
    assert without.patch_utilisation < 0.7  # the spinning wheel runs far down the curve's falling side


def test_with_control_the_train_reaches_its_target_speed_sooner_and_in_less_distance(line_speed_runs):
    with_control, without = line_speed_runs[True], line_speed_runs[False]
    assert with_control.time_to_target < 0.9 * without.time_to_target
    assert with_control.distance_to_target < without.distance_to_target


def test_with_control_the_patchs_peak_creepage_stays_within_the_optimum_plus_a_point(line_speed_runs):
    with_control = line_speed_runs[True]
    assert with_control.patch_peak_creepage <= \
        with_control.patch_optimum_creepage + line_speed_report.CREEPAGE_MARGIN
    assert with_control.peak_creepage < 0.05  # and nowhere in the run does the wheel slip far


def test_without_control_the_wheel_spins_and_the_contact_wears(line_speed_runs):
    with_control, without = line_speed_runs[True], line_speed_runs[False]
    assert without.patch_peak_creepage > 0.3
    assert without.slip_energy > 10 * with_control.slip_energy
