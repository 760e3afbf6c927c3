"""The signal-source FMU an SSP export carries (pythonfmu_src/SignalSource.py), in process: its
outputs follow their step tables so that a consumer stepping from t sees the value at t, already
in initialisation mode; a malformed table is refused naming the row."""
import sys
from pathlib import Path

import pytest

SRC = str(Path(__file__).resolve().parents[2] / "pythonfmu_src")
sys.path.insert(0, SRC)
try:
    from SignalSource import SignalSource, parse_table
finally:
    sys.path.remove(SRC)

H = 1e-4


def _source(**tables):
    source = SignalSource(instance_name="signals")
    source.setup_experiment(0.0, None, None)
    source.enter_initialization_mode()
    vr = {v.name: v.value_reference for v in source.vars.values()}
    source.set_string([vr[k] for k in tables], list(tables.values()))
    source.set_real([vr["eps"]], [H / 2])
    return source, vr


def test_an_output_holds_its_start_value_in_initialisation_and_steps_with_its_table():
    source, vr = _source(table_y1="0.0 6.28; 0.0003 9.42", table_y2="0.0 0.55")
    assert source.get_real([vr["y1"], vr["y2"]]) == [6.28, 0.55]  # before exit: hosts propagate it
    source.exit_initialization_mode()
    seen = []
    for k in range(5):  # after doStep(t, h) the value at t + h: the consumer's step from t + h sees it
        source.do_step(k * H, H)
        seen.append(source.get_real([vr["y1"]])[0])
    assert seen == [6.28, 6.28, 9.42, 9.42, 9.42]


def test_a_time_within_eps_of_a_change_counts_as_the_change():
    source, vr = _source(table_y1="0.0 1.0; 0.0003 2.0")
    source.exit_initialization_mode()
    source.do_step(3 * H - 1e-12, H - 1e-12)  # accumulated float time, just short of 3e-4
    source.do_step(0.0003 - 1e-12, 0.0)
    assert source.get_real([vr["y1"]]) == [2.0]


@pytest.mark.parametrize("table, fragment", [("0.0 1.0; 0.1", "table row '0.1'"),
                                             ("0.1 1.0; 0.1 2.0", "strictly increasing"),
                                             ("", "at least one row")])
def test_a_malformed_table_is_refused_naming_it(table, fragment):
    with pytest.raises(ValueError, match=fragment):
        parse_table(table)
