"""The paper scenario, end to end: estimation (section 3) and re-adhesion control (section 4).

Runs scenarios/paper.yaml once (its three scenarios: without control, the paper's own
controller, the robust one; figures and report) in a scratch copy of the project.
Claims of the paper that cannot hold at the rig's speed are strict xfails that state the
measured value and the bound: they fail the suite if the behaviour changes either way.
The robustness of the controller beyond the paper's setting is tests/controller/test_robustness_matrix.py.
"""
import math

import pandas as pd
import pytest
from traction_physics.parameters import RigParams

from cosim.analysis import metrics

LOW = 0.06
CAPACITY_LOW = 112.0  # N.m at the motor that mu0 = 0.06 carries without slip (docs/parameters.md)


@pytest.fixture(scope="module")
def paper(paper_study):
    results = paper_study
    return {"without": pd.read_csv(results / "paper-without-controller.csv"),
            "with": pd.read_csv(results / "paper-with-controller.csv"),
            "published": pd.read_csv(results / "paper-method.csv"), "folder": results / "paper"}


def low_phase(frame):
    return next(p for p in metrics.friction_phases(frame) if p[2] == LOW)


def low_steps(frame):
    return [s for s in metrics.command_steps(frame) if metrics.phase_of(frame, s)[2] == LOW]


# ---- estimation, on the run without re-adhesion control (the paper's section 3) ----------

def test_torque_estimate_rms_error_is_below_5_percent_of_peak_outside_step_transients(paper):
    e = metrics.estimation_errors(paper["without"])
    assert e.torque_rms < 0.05 * e.torque_peak  # measured 0.0004 % of 742 N.m


def test_creepage_and_creep_force_estimates_track_the_truth(paper):
    e = metrics.estimation_errors(paper["without"])
    # bounds: 1e-4 creepage is a twentieth of the smallest optimum creepage (2.4 %);
    # 3 N is 1 % of the smallest saturated force (mu0 F_N = 300 N). Measured 1e-8 and 0.02 N.
    assert e.creepage_rms < 1e-4
    assert e.creep_force_rms < 3.0


def test_traction_coefficient_within_15_percent_at_the_end_of_large_creep_in_wet_and_low(paper):
    ends = [row for row in metrics.mu_at_episode_ends(paper["without"]) if row[1] in (0.3, LOW)]
    assert len(ends) >= 4  # two episodes in each phase
    for t_end, mu0, mu, estimated in ends:
        assert abs(estimated - mu) <= 0.15 * mu, (t_end, mu, estimated)  # measured within 2.7 %


# ---- re-adhesion control (section 4) -------------------------------------------------------

def test_without_control_low_adhesion_creepage_reaches_30_percent(paper):
    assert dict(metrics.peak_creepage(paper["without"]))[LOW] >= 0.30  # measured 40.1 %


def test_the_drive_asks_for_more_torque_than_low_adhesion_carries(paper):
    for frame in (paper["without"], paper["with"], paper["published"]):
        part = metrics.in_phase(frame, low_phase(frame))
        assert part["controller.T_e_ref"].abs().max() > 3 * CAPACITY_LOW


def test_control_cuts_the_low_phase_peak_creepage_by_at_least_four(paper):
    for key in ("with", "published"):
        peaks = [dict(metrics.peak_creepage(paper[k]))[LOW] for k in ("without", key)]
        assert peaks[1] < peaks[0] / 4  # measured 40.1 % -> 5.1 % (robust), 7.75 % (the paper's)


def test_with_control_low_phase_peak_creepage_is_at_most_the_papers_5_5_percent(paper):
    assert dict(metrics.peak_creepage(paper["with"]))[LOW] <= 0.055  # measured 5.1 %


def test_the_papers_controller_as_published_holds_the_low_phase_creepage_to_7_75_percent(paper):
    # the reproduction of the published algorithm (method 0), unchanged by the robust one
    assert dict(metrics.peak_creepage(paper["published"]))[LOW] == pytest.approx(0.0775, abs=0.001)


def test_the_roller_cannot_follow_faster_than_the_creep_force_allows(paper):
    bound = metrics.fastest_roller_t90(math.pi, LOW, RigParams())
    for key in ("without", "with", "published"):
        for s in low_steps(paper[key]):
            assert metrics.roller_step_response(paper[key], s).t90 >= bound * 0.999
    # the drive without control already comes within 3 % of that bound
    for s in low_steps(paper["without"]):
        assert metrics.roller_step_response(paper["without"], s).t90 <= 1.03 * bound


@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="the uncontrolled drive is already at the physical bound (3.6 ms against 3.51 ms); "
                          "with control 3.7 to 4.0 ms")
def test_with_control_the_roller_reaches_each_low_phase_command_sooner(paper):
    for s in low_steps(paper["with"]):
        assert (metrics.roller_step_response(paper["with"], s).t90
                < metrics.roller_step_response(paper["without"], s).t90)


@pytest.mark.xfail(strict=True, raises=AssertionError,
                   reason="at the rig's 0.26 m/s the creep curve is flat past its optimum: measured 0.0575 "
                          "without, 0.052 to 0.057 with")
def test_with_control_the_mean_used_adhesion_during_low_phase_accelerations_is_higher(paper):
    for s in low_steps(paper["with"]):
        assert (metrics.roller_step_response(paper["with"], s).mean_adhesion
                > metrics.roller_step_response(paper["without"], s).mean_adhesion)


def test_report_and_figures_are_written(paper):
    folder = paper["folder"]
    report = (folder / "report.md").read_text()
    assert "peak creepage, without control" in report and "peak creepage, robust controller" in report
    assert "paper's controller" in report and "t90" in report
    for name in ("fig02-creep-curves.png", "fig04-estimate-T_e_est.png", "fig07-estimate-mu_est.png",
                 "fig12-zoom-creepage.png", "fig14-low-phase-plane.png", "fig15-robust-controller.png",
                 "fig10-wheel-speed.png"):
        assert (folder / name).stat().st_size > 10_000, name
        assert name in report or name.startswith("fig10-wheel")
