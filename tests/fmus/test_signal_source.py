"""The signal-source FMU an SSP export carries (pythonfmu_src/SignalSource.py), in process: its
outputs follow their step tables so that a consumer stepping from t sees the value at t, already
in initialisation mode; a malformed table is refused naming the table and the row, without an
exception leaving an FMI call; its FMU state holds its time. (Its C twin: test_native_signal_source.py.)"""
import math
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


def _errors(source):
    return [m.msg for m in source.log_queue if m.status.name == "error"]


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


#: malformed tables and what they are refused with (the C twin's messages too: test_native_signal_source.py)
MALFORMED = [
    ("0.0 1.0; 0.1", "table_y3: table row '0.1': expected 'time value', two finite numbers"),
    ("0 1; 0.1 2 3", "table_y3: table row '0.1 2 3': expected 'time value', two finite numbers"),
    ("0 1; 0.1 x", "table_y3: table row '0.1 x': expected 'time value', two finite numbers"),
    ("0 1; 0.1 inf", "table_y3: table row '0.1 inf': expected 'time value', two finite numbers"),
    ("0 1; 1e999 2", "table_y3: table row '1e999 2': expected 'time value', two finite numbers"),
    ("0 1; 0x1 2", "table_y3: table row '0x1 2': expected 'time value', two finite numbers"),
    ("0.1 1.0; 0.1 2.0", "table_y3: table row '0.1 2.0': its time is not after the previous row's"),
    ("", "table_y3: the table has no rows (expected 't0 v0; t1 v1; ...')"),
    (" ; ;", "table_y3: the table has no rows (expected 't0 v0; t1 v1; ...')"),
    ("0 1; 0.5 \u00e9", "table_y3: character 9 of the table is not ASCII"),
    ("0 1;\t0.1 'x\\\x7f\x01", "table_y3: table row \"0.1 'x\\\\\\x7f\\x01\": expected 'time value', two finite numbers"),
    ("0 1; " + "9" * 70, f"table_y3: table row '{'9' * 60}': expected 'time value', two finite numbers"),
]


@pytest.mark.parametrize("table, message", MALFORMED)
def test_a_malformed_table_is_refused_naming_the_table_and_the_row(table, message):
    with pytest.raises(ValueError) as refused:
        parse_table(table, "table_y3")
    assert str(refused.value) == message


def test_python_float_syntax_is_what_a_table_holds():
    """Underscores between digits, a bare point, signs, exponents: float()'s own syntax, the C's too."""
    times, values = parse_table(" 0 -0.0;\t1_0.5 +.5;2_0.E+0_1 1e+1 ", "t")
    assert times == [0.0, 10.5, 200.0] and values[1:] == [0.5, 10.0] and math.copysign(1, values[0]) == -1
    with pytest.raises(ValueError):
        parse_table("0 1; 1e-3 2; 2.5e 3", "t")


def test_a_malformed_table_logs_and_reads_nan_in_initialisation_then_fails_every_step():
    source, vr = _source(table_y1="0 1; 0.5 2", table_y2="0 1; 0.5")
    assert source.get_real([vr["y1"]]) == [1.0]  # the other tables read as they are
    assert math.isnan(source.get_real([vr["y2"]])[0])
    assert _errors(source) == ["signals: fmi2GetReal: table_y2: table row '0.5': expected 'time value', "
                               "two finite numbers"]
    source.exit_initialization_mode()  # no exception: logged, latched
    failure = "initialisation failed: table_y2: table row '0.5': expected 'time value', two finite numbers"
    assert _errors(source)[-1] == f"signals: {failure}"
    assert all(math.isnan(v) for v in source.get_real([vr[f"y{k}"] for k in range(1, 9)]))
    assert source.do_step(0.0, H) is False
    assert _errors(source)[-1] == f"signals: refusing to step at t=0 s after an earlier failure: {failure}"


@pytest.mark.parametrize("eps", [math.nan, -1e-9, math.inf])
def test_eps_must_be_finite_and_not_negative(eps):
    source, vr = _source(table_y1="0 1")
    source.set_real([vr["eps"]], [eps])
    source.exit_initialization_mode()
    assert _errors(source)[-1] == f"signals: initialisation failed: eps must be a finite number >= 0 s, got {eps!r}"


def test_the_fmu_state_holds_the_time_and_the_tables():
    source, vr = _source(table_y1="0 1; 0.00025 2; 0.0005 3")
    source.exit_initialization_mode()
    source.do_step(0.0, H)
    state = source._fmu_state_from_bytes(source._fmu_state_to_bytes(source._get_fmu_state()))
    later = []
    for k in range(1, 5):
        source.do_step(k * H, H)
        later.append(source.get_real([vr["y1"]])[0])
    source._set_fmu_state(state)
    assert source.get_real([vr["y1"]]) == [1.0]  # its time is the saved one, 1e-4 s
    again = []
    for k in range(1, 5):
        source.do_step(k * H, H)
        again.append(source.get_real([vr["y1"]])[0])
    assert again == later == [2.0, 2.0, 2.0, 3.0]
