"""Figures read back as matplotlib objects (issue 27): one colour and line per kind of run in every
figure, a sweep's two series distinguishable when they coincide, friction labels that do not
overlap, and `cosim plot`'s axes labelled from the FMUs' descriptions and units."""
from types import SimpleNamespace

import matplotlib
import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_hex

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cosim.analysis import paper_report, plotting  # noqa: E402
from cosim.analysis.style import RUN_STYLES, run_kind  # noqa: E402


@pytest.fixture
def figures(monkeypatch):
    """Every figure drawn while the test runs, kept open (the modules close theirs after saving)."""
    drawn, close = [], plt.close
    monkeypatch.setattr(plt, "close", lambda fig=None: drawn.append(fig))
    yield drawn
    close("all")


def _frame(mu0_changes=((0.0, 0.55), (1.2, 0.3), (2.2, 0.06)), stop=3.5, n=351, offset=0.0):
    t = np.linspace(0.0, stop, n)
    mu0 = np.select([t >= a for a, _ in reversed(mu0_changes)], [v for _, v in reversed(mu0_changes)])
    return pd.DataFrame({"time": t, "rig.mu0": mu0, "rig.creepage": -0.01 * (1 + offset) * np.sin(t),
                         "rig.creep_force": 1000 + offset * np.cos(t), "rig.omega_wheel": 6 + offset * t})


def _colours(ax):
    return {line.get_label(): to_hex(line.get_color()) for line in ax.get_lines() if not line.get_label().startswith("_")}


@pytest.mark.parametrize("label, kind", [
    ("without controller", "without control"), ("without re-adhesion control", "without control"),
    ("paper's method", "paper method"), ("the paper's controller", "paper method"),
    ("with controller", "robust controller"), ("with control", "robust controller"),
    ("robust controller", "robust controller"), ("oracle (lag 2)", "oracle"),
    ("controller.readhesion_enabled = False", "without control"),
    ("controller.readhesion_enabled = True", "robust controller"), ("monolithic reference", "reference"),
])
def test_each_run_label_is_its_kind(label, kind):
    assert run_kind(label) == kind


def test_a_kind_of_run_has_one_colour_in_the_study_figures_and_the_reports_zooms(figures, tmp_path):
    """Before: the line-speed overview drew without control red and with blue, its study's figures
    blue and orange; the paper's zooms the matplotlib cycle again."""
    study = {"without controller": _frame(), "paper's method": _frame(offset=0.1), "with controller": _frame(offset=0.2)}
    plotting.draw(study, {"y": "rig.creepage"}, tmp_path / "study.png")
    zooms = {"without re-adhesion control": _frame(), "the paper's controller": _frame(offset=0.1),
             "robust controller": _frame(offset=0.2)}
    paper_report.comparison_zoom(zooms, paper_report.COMPARISONS[2], tmp_path / "zoom.png", (2.5, 2.6))
    paper_report.creepage_force_plane({k: v.assign(**{"rig.mu0": 0.06}) for k, v in zooms.items()},
                                      tmp_path / "plane.png")
    from cosim.analysis.line_speed_report import RUNS

    expected = {kind: to_hex(style["color"]) for kind, style in RUN_STYLES.items()}
    assert len(set(expected.values())) == len(expected)  # five kinds, five colours
    seen = {}
    for fig in figures:
        for label, colour in _colours(fig.axes[0]).items():
            seen.setdefault(run_kind(label), set()).add(colour)
    for label, colour in RUNS:
        seen.setdefault(run_kind(label), set()).add(to_hex(colour))
    assert seen == {"without control": {expected["without control"]}, "paper method": {expected["paper method"]},
                    "robust controller": {expected["robust controller"]}}
    study_lines = {line.get_label(): line for line in figures[0].axes[0].get_lines()}
    assert study_lines["paper's method"].get_linestyle() == "--"  # and a line of its own too


def test_a_sweeps_two_series_of_the_same_values_are_both_seen(figures, tmp_path):
    """sweep-mu0 today: with and without control the same peak creepage at every mu0, and its
    figure drew one line on the other in the next colour of the cycle."""
    from cosim.sweep.summary import draw_figure

    mu0 = [0.03, 0.06, 0.1, 0.2, 0.3, 0.55]
    peaks = [0.3999, 0.3365, 0.2656, 0.1361, 0.0584, 0.01055]
    frame = pd.DataFrame({"rig.mu0": mu0 * 2, "controller.readhesion_enabled": [False] * 6 + [True] * 6,
                          "peak_creepage": peaks * 2})
    sweep = SimpleNamespace(name="sweep-mu0", varied={"rig.mu0": SimpleNamespace(unit="1")},
                            figure={"x": "rig.mu0", "y": "peak_creepage", "group": "controller.readhesion_enabled",
                                    "title": None, "file": str(tmp_path / "sweep.png")})
    draw_figure(sweep, frame)
    off, on = figures[0].axes[0].get_lines()
    assert np.array_equal(off.get_ydata(), on.get_ydata())  # the same values ...
    assert to_hex(off.get_color()) == to_hex(RUN_STYLES["without control"]["color"])
    assert to_hex(on.get_color()) == to_hex(RUN_STYLES["robust controller"]["color"])
    # ... told apart: marker, its fill and size, line width (the wider one shows at both edges)
    assert off.get_marker() != on.get_marker() and off.get_fillstyle() == "none"
    assert off.get_markersize() > on.get_markersize() and off.get_linewidth() > on.get_linewidth()
    assert [t.get_text() for t in figures[0].axes[0].get_legend().get_texts()] == [
        "controller.readhesion_enabled = False", "controller.readhesion_enabled = True"]


def test_friction_labels_half_a_second_apart_on_a_20_s_axis_do_not_overlap(figures):
    """The line-speed figures' labels at 4 s and 4.5 s were drawn on each other."""
    frame = _frame(((0.0, 0.55), (2.0, 0.08), (4.0, 0.55), (4.5, 0.3)), stop=20.0, n=2001)
    fig, ax = plt.subplots(figsize=(10, 3))
    ax.plot(frame["time"], frame["rig.mu0"])
    plotting.mark_friction_changes(ax, frame)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = {text.get_text(): text.get_window_extent(renderer) for text in ax.texts}
    assert set(boxes) == {"mu0 = 0.08", "mu0 = 0.55", "mu0 = 0.3"}
    assert not boxes["mu0 = 0.55"].overlaps(boxes["mu0 = 0.3"])
    assert not boxes["mu0 = 0.08"].overlaps(boxes["mu0 = 0.55"])


def test_cosim_plot_labels_its_axes_from_the_fmus_descriptions_and_units(built_fmus, tmp_path, figures):
    """`cosim plot` labelled its axes with raw column names; creepage (unit 1) now in %."""
    from scenario_util import plant_step_document, write_scenario
    from cosim.master.run import run_scenario

    doc = plant_step_document(built_fmus)
    doc["output"]["csv"] = str(tmp_path / "out.csv")
    doc["stop_time"] = 0.01
    summary = run_scenario(write_scenario(tmp_path, doc), progress=False)
    assert summary.status.completed
    plotting.plot_csv(tmp_path / "out.csv", ["rig.creepage", "rig.omega_wheel"], tmp_path / "out.png")
    creepage, omega = figures[0].axes
    assert creepage.get_ylabel().replace("\n", " ") == "Longitudinal creepage [%]"
    assert omega.get_ylabel().replace("\n", " ") == "Wheelset speed [rad/s]"
    assert creepage.get_title(loc="left") == "rig.creepage"
    table = pd.read_csv(tmp_path / "out.csv")
    assert np.allclose(creepage.get_lines()[0].get_ydata(), 100 * table["rig.creepage"])
    assert np.abs(table["rig.creepage"]).max() > 0  # (the run does something)


def test_a_study_figure_with_zooms_is_an_overview_and_a_panel_per_window(figures, tmp_path):
    """Figs 10-14 over 3.5 s showed millisecond slips as spikes: each window its own panel."""
    study = {"without controller": _frame(n=35001), "with controller": _frame(n=35001, offset=0.2)}
    plotting.draw(study, {"y": "rig.creepage", "scale": {"rig.creepage": 100},
                          "zooms": [[1.5, 1.508], [2.5, 2.508]]}, tmp_path / "zoomed.png")
    overview, *zooms = figures[0].axes
    assert len(zooms) == 2 and len(overview.patches) == 2  # the windows shaded on the overview
    for ax, t0 in zip(zooms, (1.5, 2.5)):
        lines = {line.get_label(): line for line in ax.get_lines()}
        x = lines["without controller"].get_xdata()
        assert x.min() >= 0 and x.max() == pytest.approx(8.0) and len(x) == 81  # ms after t0, every row
        assert to_hex(lines["with controller"].get_color()) == to_hex(RUN_STYLES["robust controller"]["color"])
        assert ax.get_xlabel() == f"time after {t0:g} s [ms]"


def test_a_zoom_window_ending_before_it_starts_is_one_line_of_bad_input(tmp_path):
    import shutil
    import subprocess
    import sys

    from scenario_util import PROJECT

    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")
    study = tmp_path / "scenarios" / "paper.yaml"
    study.write_text(study.read_text().replace("[[1.5, 1.508],", "[[1.5, 1.4],", 1))
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "validate", str(study)], capture_output=True, text=True)
    assert result.returncode == 2
    # (one line a figure: the five share the windows, a YAML anchor)
    assert result.stderr.splitlines() == [f"cosim: error: {study}: figures[{k}].zooms[0]: [1.5, 1.4]: the window's "
                                          f"end must be after its start" for k in range(5)]
