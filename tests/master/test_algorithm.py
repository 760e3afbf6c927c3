"""The co-simulation algorithms against mock simulators: exchange, hold, multi-rate, time grid."""
from pathlib import Path

import pytest

from cosim.master.algorithm import FromOutput, FromSignal, GaussSeidel, Jacobi, Node
from cosim.master.slave import Adapter


class Recorder(Adapter):
    """A mock FMU as the algorithm sees it: remembers (time, step, inputs) per step; output = a function of them."""

    concurrent = False

    def __init__(self, name, output=lambda t, h, inputs: [t + h]):
        self.name = name
        self.output = output
        self.calls = []
        self._inputs = []

    def write_inputs(self, values):
        self._inputs = list(values)

    def step(self, time, step_size):
        self.calls.append((time, step_size, self._inputs))
        self._last = self.output(time, step_size, self._inputs)

    def read_outputs(self):
        return list(self._last)


def chain(algorithm, ticks_a=1, ticks_b=1):
    """A feeds B; A's output is the time at the end of its step."""
    a, b = Recorder("a"), Recorder("b")
    na, nb = Node(a, ticks_a), Node(b, ticks_b)
    nb.sources.append(FromOutput(na, 0))
    for node in (na, nb):
        node.start([0.0], [0.0] * len(node.sources))
    return algorithm([na, nb], base_ns=100_000), a, b  # base step 1e-4 s


def test_gauss_seidel_takes_the_output_computed_earlier_in_the_same_step():
    alg, a, b = chain(GaussSeidel)
    for k in range(3):
        alg.step(k)
    # B's input over [t, t + h] is A's output at t + h, just computed
    assert [inputs for _, _, inputs in b.calls] == [[1e-4], [2e-4], [pytest.approx(3e-4)]]


def test_jacobi_takes_the_outputs_of_the_previous_exchange():
    alg, a, b = chain(Jacobi)
    for k in range(3):
        alg.step(k)
    assert [inputs for _, _, inputs in b.calls] == [[0.0], [1e-4], [2e-4]]


def test_multi_rate_steps_each_node_at_its_own_period_on_an_exact_grid():
    alg, a, b = chain(Jacobi, ticks_a=1, ticks_b=5)
    for k in range(10):
        alg.step(k)
    # correctly rounded k / 10000, not the accumulating k * 1e-4 (0.00030000000000000003)
    assert [t for t, _, _ in a.calls] == [k / 10000 for k in range(10)]
    assert [(t, h) for t, h, _ in b.calls] == [(0.0, 5e-4), (5e-4, 5e-4)]
    # computed from integer ticks, not accumulated: 0.5 s is exactly 0.5 after 5000 ticks
    assert alg.time(5000) == 0.5


def test_slow_producer_is_held_from_the_start_of_its_step_under_jacobi():
    # B is slow (5 ticks) and feeds fast A
    a, b = Recorder("a"), Recorder("b", output=lambda t, h, i: [100.0 + t + h])
    na, nb = Node(a, 1), Node(b, 5)
    na.sources.append(FromOutput(nb, 0))
    for node in (na, nb):
        node.start([0.0], [0.0] * len(node.sources))
    alg = Jacobi([nb, na], base_ns=100_000)
    for k in range(7):
        alg.step(k)
    # ticks 1..4: B is mid-step, A sees B's value from the start of B's step (0.0)
    assert [inputs[0] for _, _, inputs in a.calls] == [0.0, 0.0, 0.0, 0.0, 0.0,
                                                       pytest.approx(100.0005), pytest.approx(100.0005)]


def test_gauss_seidel_multi_rate_gives_the_newest_value_of_a_slow_producer():
    a, b = Recorder("a"), Recorder("b", output=lambda t, h, i: [100.0 + t + h])
    na, nb = Node(a, 1), Node(b, 5)
    na.sources.append(FromOutput(nb, 0))
    for node in (na, nb):
        node.start([0.0], [0.0] * len(node.sources))
    alg = GaussSeidel([nb, na], base_ns=100_000)
    for k in range(3):
        alg.step(k)
    assert [inputs[0] for _, _, inputs in a.calls] == [pytest.approx(100.0005)] * 3
    # while the recorded value is time-consistent: held from the start of B's step
    assert nb.outputs_as_of(2)[0] == 0.0 and nb.outputs_as_of(5)[0] == pytest.approx(100.0005)


def test_signal_is_evaluated_at_the_start_of_the_step_and_held():
    a = Recorder("a")
    na = Node(a, 2)
    na.sources.append(FromSignal(lambda t: 10 * t))
    na.start([0.0], [0.0])
    alg = GaussSeidel([na], base_ns=100_000)
    for k in range(4):
        alg.step(k)
    assert [(t, inputs) for t, _, inputs in a.calls] == [(0.0, [0.0]), (2e-4, [pytest.approx(2e-3)])]


def test_override_replaces_and_bias_adds():
    alg, a, b = chain(GaussSeidel)
    nb = alg.nodes[1]
    nb.bias[0] = 5.0
    alg.step(0)
    nb.override[0] = -1.0
    alg.step(1)
    assert [inputs for _, _, inputs in b.calls] == [[5.0 + 1e-4], [4.0]]


def test_each_kind_of_signal_reaches_the_input_at_its_time():
    """The input plan bakes a constant in once, holds steps over their intervals and evaluates
    a ramp every step: each input as its signal gives it at the step's start."""
    from cosim.scenario.signals import Constant, Ramp, Steps

    sink = Recorder("sink")
    node = Node(sink, 1)
    signals = [Constant(2.5), Steps((0.0, 3e-4), (1.0, 7.0)), Ramp(1e-4, 4e-4, 0.0, 4.0)]
    node.sources += [FromSignal(s) for s in signals]
    node.start([0.0], [0.0] * 3)
    algorithm = GaussSeidel([node], base_ns=100_000)
    for k in range(7):
        algorithm.step(k)
    for time, _, inputs in sink.calls:
        assert inputs == [s(time) for s in signals], time
    assert [inputs[1] for _, _, inputs in sink.calls] == [1.0, 1.0, 1.0, 7.0, 7.0, 7.0, 7.0]
    assert len({inputs[2] for _, _, inputs in sink.calls}) == 5  # 0 until 1e-4 s, then up every step to 4


def test_the_algorithm_names_have_one_source():
    """``master.algorithm.ALGORITHMS`` names the algorithms; ``cosim run --algorithm`` offers its
    keys and the scenario schema's enum must list the same, and a sweep's couplings name only them."""
    import json

    from cosim.cli import run
    from cosim.master.algorithm import ALGORITHMS
    from cosim.scenario.document import schema as scenario_schema
    from cosim.sweep import envelope

    schema = scenario_schema()
    assert schema["properties"]["algorithm"]["enum"] == list(ALGORITHMS)
    assert schema["properties"]["algorithm"]["default"] in ALGORITHMS
    option = next(p for p in run.params if p.name == "algorithm")
    assert list(option.type.choices) == list(ALGORITHMS)
    sweep = json.loads((Path(envelope.__file__).parent / "sweep.schema.json").read_text())
    assert sweep["properties"]["envelope"]["properties"]["ranges"]["properties"]["couplings"]["items"]["enum"] \
        == list(envelope.COUPLINGS)
    assert {c.split(" ")[0] for c in envelope.COUPLINGS} - {"own-process"} <= set(ALGORITHMS)
