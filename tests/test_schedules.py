"""Piecewise-constant schedules and the paper's eq. 3-10 and 3-11."""
import math

import pytest

from cosim.scenario.schedules import PiecewiseConstant, paper_friction, paper_speed_command
from traction_physics.parameters import ParameterError


def test_paper_speed_command_is_eq_3_10():
    w = paper_speed_command()
    two, three = 2 * math.pi, 3 * math.pi
    for t, expected in [(0.0, two), (0.49, two), (0.5, three), (0.99, three), (1.0, two),
                        (1.7, three), (2.2, two), (2.6, three), (3.2, two), (3.5, two)]:
        assert w(t) == expected


def test_paper_friction_is_eq_3_11_with_table_1_switching():
    f = paper_friction()
    assert [f(t).mu0 for t in (0.0, 1.19, 1.3, 2.19, 2.3, 3.5)] == [0.55, 0.55, 0.3, 0.3, 0.06, 0.06]
    assert f(2.5).B == 0.2 and f(0.1).B == 0.6


def test_sample_times_with_rounding_error_land_on_the_breakpoint():
    w = paper_speed_command()
    t = 5000 * 1e-4  # 0.5 computed as k * T_s
    assert w(t - 1e-12) == 3 * math.pi
    assert w(0.5 - 1e-6) == 2 * math.pi
    assert paper_friction().breakpoints(0.0, 3.5) == [1.2, 2.2]


def test_non_increasing_times_are_refused():
    with pytest.raises(ParameterError, match="strictly increasing"):
        PiecewiseConstant((0.0, 1.0, 1.0), (1, 2, 3))
    with pytest.raises(ParameterError, match="as many times as values"):
        PiecewiseConstant((0.0, 1.0), (1,))
