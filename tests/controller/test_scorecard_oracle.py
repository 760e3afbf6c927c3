"""The oracle in the scorecard (docs/robustness.md, "The oracle"): with ``scorecard.oracle`` every
case with control gets a third run, the OracleController in the controller's place, and criterion
(a)'s limit of that case is at least ``oracle_margin`` times the oracle's peak creepage there.
Synthetic result tables (tests/controller/test_scorecard.py's), no simulation."""
import math

import pytest

from test_scorecard import CONTROL, CRITERIA, _sweep, _write, result

ORACLE = {"criteria": {**CRITERIA, "low_adhesion_peak_creepage": {"limit": 0.06, "oracle_margin": 1.1}},
          "oracle": {"lag": 1},
          "cases": {"nominal": {"low_adhesion_peak_creepage": {"limit": 0.055, "oracle_margin": 0}}}}
CASES = {"nominal": {}, "bounded": {"controller.noise_seed": 2}, "worse": {"controller.noise_seed": 3},
         "no-oracle": {"controller.noise_seed": 4}}
#: (peak creepage with control, the oracle's) of each case
PEAKS = {"nominal": (0.052, 0.0535), "bounded": (0.08, 0.075), "worse": (0.10, 0.05), "no-oracle": (0.07, None)}


@pytest.fixture()
def sweep(tmp_path, built_fmus):
    return _sweep(tmp_path, built_fmus, ORACLE, CASES)


def _scored(sweep):
    from cosim.sweep.runner import Outcome
    from cosim.sweep.scorecard import score_sweep

    outcomes = {}
    for case in sweep.cases:
        ours, oracle = PEAKS[case.name]
        peak = oracle if case.oracle_lag is not None else ours if case.values[CONTROL] else 0.3
        failed = case.oracle_lag is not None and oracle is None
        _write(case, result(peak_creepage=0.01 if failed else peak))
        outcomes[case.id] = Outcome("failed" if failed else "completed", "the oracle raised" if failed else "", 1.0)
    return score_sweep(sweep, outcomes)


def test_every_case_with_control_gets_an_oracle_case_that_runs_the_oracle_fmu_with_its_lag(sweep):
    oracles = [case for case in sweep.cases if case.oracle_lag is not None]
    controlled = [case for case in sweep.cases if case.oracle_lag is None and case.values[CONTROL]]
    assert [c.name for c in oracles] == [c.name for c in controlled] == list(CASES)
    assert len({case.id for case in sweep.cases}) == len(sweep.cases) == 3 * len(CASES)
    for oracle, case in zip(oracles, controlled):
        controller = oracle.document["fmus"]["controller"]
        assert controller["path"].endswith("OracleController.fmu")
        assert controller["parameters"]["lag"] == 1 and controller["parameters"]["readhesion_enabled"] is True
        assert {"from": "rig.creepage", "to": "controller.creepage"} in oracle.document["connections"]
        assert {"from": "rig.mu", "to": "controller.mu"} in oracle.document["connections"]
        # same coupling, order and rates as the case it bounds
        for key in ("algorithm", "order", "stop_time"):
            assert oracle.document.get(key) == case.document.get(key)
        assert controller.get("step") == case.document["fmus"]["controller"].get("step")
        assert oracle.plan["oracle_lag"] == 1 and oracle.input_hash != case.input_hash


def test_the_oracle_case_drops_what_only_the_controller_under_test_has(sweep):
    oracle = next(case for case in sweep.cases if case.oracle_lag is not None and case.name == "bounded")
    parameters = oracle.document["fmus"]["controller"]["parameters"]
    assert "noise_seed" not in parameters  # the oracle sees the true creepage: no measurement to disturb


def test_the_limit_is_at_least_the_margin_times_the_oracles_peak_never_below_the_plain_limit(sweep):
    card = _scored(sweep)
    cells = {row.pair.name: row.cells["low_adhesion_peak_creepage"] for row in card.rows}
    assert cells["bounded"].bound == pytest.approx(0.075)
    assert cells["bounded"].limit == pytest.approx(1.1 * 0.075) and cells["bounded"].passed  # 8 % <= 8.25 %
    assert cells["worse"].limit == 0.06 and cells["worse"].passed is False  # 10 % against a 5 % bound
    assert cells["worse"].bound == pytest.approx(0.05)


def test_a_zero_margin_keeps_the_cases_own_limit_and_still_shows_the_oracle(sweep):
    from cosim.analysis.criteria import CRITERIA as KNOWN
    from cosim.sweep.scorecard import cell_text

    nominal = next(row for row in _scored(sweep).rows if row.pair.name == "nominal").cells[
        "low_adhesion_peak_creepage"]
    assert nominal.limit == 0.055 and nominal.bound == pytest.approx(0.0535) and nominal.passed
    assert cell_text(KNOWN["low_adhesion_peak_creepage"], nominal, 0.06) == "pass 5.20 % (≤ 5.50 %; oracle 5.35 %)"


def test_a_failed_oracle_run_leaves_the_plain_limit_and_says_why(sweep):
    row = next(row for row in _scored(sweep).rows if row.pair.name == "no-oracle")
    cell = row.cells["low_adhesion_peak_creepage"]
    assert math.isnan(cell.bound) and cell.limit == 0.06 and cell.passed is False
    assert "no oracle bound (the run of the oracle is failed: the oracle raised)" in cell.note


def test_the_scorecard_table_and_markdown_carry_the_oracle(sweep, tmp_path):
    from cosim.sweep.scorecard import ORACLE_NOTE, markdown, scorecard_table

    card = _scored(sweep)
    table = scorecard_table(card)
    assert list(table["low_adhesion_peak_creepage_oracle"].round(4).fillna(-1)) == [0.0535, 0.075, 0.05, -1]
    assert all(table["oracle"].str.len() > 0)
    text = markdown(card, "cosim sweep x.yaml", None)
    assert ORACLE_NOTE in text and "pass 8.00 % (≤ 8.25 %; oracle 7.50 %)" in text


def test_an_unknown_oracle_setting_is_one_line_naming_the_key(tmp_path, built_fmus):
    from cosim.problems import ScenarioError

    with pytest.raises(ScenarioError) as error:
        _sweep(tmp_path, built_fmus, {**ORACLE, "oracle": {"lags": 1}}, CASES)
    assert "scorecard.oracle" in str(error.value) and "lags" in str(error.value)


def test_a_failing_cases_trace_draws_the_oracle_and_writes_the_value_limit_and_bound_on_it(sweep, tmp_path,
                                                                                          monkeypatch):
    import matplotlib.pyplot as plt

    from cosim.sweep import scorecard_traces

    worse = next(row for row in _scored(sweep).rows if row.pair.name == "worse")
    figures = []
    monkeypatch.setattr(plt, "close", figures.append)  # keep the figure drawn, to read it
    assert scorecard_traces.draw_case(worse, tmp_path / "worse.png").is_file()
    monkeypatch.undo()
    (figure,) = figures
    assert "(a) low-adhesion peak creepage 10.00 % (limit 6.00 %; oracle 5.00 %)" in figure._suptitle.get_text()
    creepage = figure.axes[0]
    labels = [line.get_label() for line in creepage.get_lines()]
    assert "rig.creepage oracle" in labels and "(a) limit" in labels
    limit = next(line for line in creepage.get_lines() if line.get_label() == "(a) limit")
    assert limit.get_ydata()[0] == pytest.approx(6.0)
    plt.close(figure)


def test_a_traces_line_keeps_every_rows_extreme_in_a_thousandth_of_the_points():
    import numpy as np

    from cosim.sweep.scorecard_traces import envelope_points

    time = np.arange(35_000) * 1e-4
    values = np.sin(time)
    values[12_345] = 9.0  # a one-row spike
    values[30_001] = -4.0
    t, v = envelope_points(time, values)
    assert len(v) <= 2000 and v.max() == 9.0 and v.min() == -4.0
    assert t[v.argmax()] == time[12_345] and np.all(np.diff(t) > 0)
    short = np.arange(10.0)
    assert envelope_points(short, short)[1] is not None and len(envelope_points(short, short)[1]) == 10
