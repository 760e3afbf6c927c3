"""The loop-delay bound behind criterion (a) (bench/oracle_bound.py, docs/estimator.md 'Loop
delay'): motor and rig with an oracle that knows the true creepage in place of the controller."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "bench"))

from oracle_bound import peak_creepage  # noqa: E402

WET_LIMIT = 452.0  # N.m: the remembered limit the paper scenario's 2.5 s step starts with


def test_the_later_the_cut_the_higher_the_peak():
    peaks = [peak_creepage(0.06, 0.2, 90.0, lag, torque=WET_LIMIT) for lag in range(3)]
    assert peaks[0] < peaks[1] < peaks[2]


def test_a_cut_one_sample_after_the_slip_begins_is_what_the_paper_figure_allows_and_no_more():
    # the robust controller's nominal peak is 5.11 %: the oracle's for a cut one sample late
    assert peak_creepage(0.06, 0.2, 90.0, 1, torque=WET_LIMIT) == pytest.approx(0.0511, abs=0.002)


def test_under_jacobi_even_an_instant_cut_peaks_above_6_percent():
    assert peak_creepage(0.06, 0.2, 90.0, 0, jacobi=True, torque=531.0) > 0.06
    assert peak_creepage(0.06, 0.2, 90.0, 0, jacobi=True, torque=300.0) < 0.06  # a lower start would hold it
