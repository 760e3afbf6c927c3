"""Piecewise-constant schedules and the paper's eq. 3-10 and 3-11."""
import math

import pytest
import yaml

from cosim.scenario.schedules import PiecewiseConstant, paper_friction, paper_speed_command
from scenario_util import PROJECT
from traction_physics.parameters import ParameterError


def _scenario_steps(key: str) -> list:
    doc = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    return doc["inputs"][key]["steps"]


def test_the_references_speed_command_is_the_one_the_co_simulation_runs():
    """eq. 3-10 is written twice, as the monolithic reference's schedule and as the paper
    scenario's input: the two must be the same command, and step between 2 pi and 3 pi every 0.5 s."""
    w = paper_speed_command()
    steps = _scenario_steps("controller.omega_ref")
    assert [[t, w(t)] for t, _ in steps] == steps
    assert list(w.times) == [t for t, _ in steps]
    assert {round(v / math.pi, 12) for _, v in steps} == {2.0, 3.0}
    assert all(b - a == pytest.approx(0.5) for a, b in zip(w.times, w.times[1:]))


def test_the_references_friction_is_the_one_the_co_simulation_runs():
    """eq. 3-11 with Table 1 switching: the reference's friction schedule and the paper scenario's
    rig inputs give the same mu0 and B on every phase."""
    f = paper_friction()
    for key, attribute in (("rig.mu0", "mu0"), ("rig.B", "B")):
        steps = _scenario_steps(key)
        assert [[t, getattr(f(t), attribute)] for t, _ in steps] == steps
    assert f.breakpoints(0.0, 3.5) == [t for t, _ in _scenario_steps("rig.mu0")][1:]


def test_a_value_holds_on_its_left_closed_interval():
    s = PiecewiseConstant((0.0, 1.0, 2.0), ("a", "b", "c"))
    assert [s(t) for t in (-1.0, 0.0, 0.999, 1.0, 1.5, 2.0, 9.0)] == ["a", "a", "a", "b", "b", "c", "c"]
    assert s.interval(1.5) == ("b", pytest.approx(1.0), pytest.approx(2.0))
    value, low, high = s.interval(5.0)
    assert value == "c" and high == math.inf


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
