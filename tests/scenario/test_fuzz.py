"""Property-based tests: whatever text a user feeds the scenario loader or ``cosim compare``,
the answer is a result or an ``InputError`` (one line naming the file), never another exception.

Three generators for scenarios: arbitrary text (mostly YAML syntax errors), arbitrary
YAML documents (valid YAML, meaningless as a scenario), and a valid scenario with one
value replaced at a random key path by an arbitrary value (the realistic typo). For
compare, arbitrary CSV-like text and numeric tables with holes, duplicates and text.
"""
from __future__ import annotations

import copy
import os
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from cosim.analysis.compare import Tolerances, compare_files
from cosim.errors import InputError
from cosim.scenario.load import load_scenario
from scenario_util import plant_step_document

# 60 examples a test in the suite; COSIM_FUZZ_EXAMPLES=5000 for a deep search
FUZZ = settings(max_examples=int(os.environ.get("COSIM_FUZZ_EXAMPLES", 60)), deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

scalars = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)), max_leaves=12)
yaml_text = st.text(alphabet=st.sampled_from(list("abc:-[]{}#&*!|>'\"%@`,? \n\t0123456789.e")), max_size=200)


def assert_loads_or_input_error(text: str, folder: Path) -> None:
    path = folder / "fuzz.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    try:
        load_scenario(path, build=False)
    except InputError as exc:
        message = str(exc)
        assert message and all(line.startswith(str(path)) for line in message.splitlines()), message


LAUGHS = "a: &a [x, x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + k)}: &{chr(98 + k)} [{', '.join([f'*{chr(97 + k)}'] * 10)}]\n" for k in range(8))


@FUZZ
@given(text=yaml_text)
@example(text="?")  # a None key
@example(text="\"\\r\": 1")  # a key holding a line break
@example(text="stop_time: 2001-13-45")  # a timestamp PyYAML cannot construct
@example(text="stop_time: !!timestamp 5")
@example(text="fmus: &x [*x]")  # an alias inside itself
@example(text=LAUGHS)  # aliases expanding to 10^9 values
def test_arbitrary_text_gives_a_scenario_or_an_input_error(text, tmp_path):
    assert_loads_or_input_error(text, tmp_path)


@FUZZ
@given(document=values)
def test_arbitrary_yaml_documents_give_a_scenario_or_an_input_error(document, tmp_path):
    assert_loads_or_input_error(yaml.safe_dump(document, allow_unicode=True), tmp_path)


def key_paths(node, prefix=()):
    """Every key path into a nested document, the document itself first."""
    yield prefix
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else []
    for key, child in items:
        yield from key_paths(child, prefix + (key,))


@pytest.fixture(scope="module")
def valid_document(built_fmus):
    return plant_step_document(built_fmus)


@FUZZ
@given(data=st.data())
def test_one_value_replaced_anywhere_gives_a_scenario_or_an_input_error(data, valid_document, tmp_path):
    document = copy.deepcopy(valid_document)
    document["output"]["csv"] = str(tmp_path / "out.csv")
    path = data.draw(st.sampled_from(list(key_paths(document))[1:]))
    parent = document
    for key in path[:-1]:
        parent = parent[key]
    parent[path[-1]] = data.draw(values)
    assert_loads_or_input_error(yaml.safe_dump(document), tmp_path)


# ---- compare -----------------------------------------------------------------------------
csv_text = st.text(alphabet=st.sampled_from(list("time,abx0123456789.-e\n\"nan inf")), max_size=300)
numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32), st.just(""), st.text(max_size=3))
tables = st.integers(0, 3).flatmap(lambda n: st.lists(st.lists(numbers, min_size=n + 1, max_size=n + 1),
                                                      max_size=8).map(lambda rows: (n, rows)))


def table_text(n_and_rows, header) -> str:
    n, rows = n_and_rows
    lines = [",".join(header[: n + 1])] + [",".join(str(v) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def assert_compares_or_input_error(reference: str, test: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        ref_path, test_path = Path(tmp) / "reference.csv", Path(tmp) / "test.csv"
        ref_path.write_text(reference)
        test_path.write_text(test)
        try:
            results = compare_files(ref_path, test_path, Tolerances())
        except InputError as exc:
            assert str(exc).startswith(str(Path(tmp))), exc  # names one of the two files
            return
        assert all(isinstance(r.passed, bool) for r in results)


@FUZZ
@given(reference=csv_text, test=csv_text)
def test_compare_of_arbitrary_text_gives_results_or_an_input_error(reference, test):
    assert_compares_or_input_error(reference, test)


@FUZZ
@given(reference=tables, test=tables, header=st.sampled_from([["time", "a", "b", "c"], ["time", "a", "a", "b"],
                                                               ["t", "a", "b", "c"], ["time", "b", "a", "x"]]))
def test_compare_of_arbitrary_numeric_tables_gives_results_or_an_input_error(reference, test, header):
    assert_compares_or_input_error(table_text(reference, ["time", "a", "b", "c"]), table_text(test, header))


def test_a_signal_with_keys_that_are_not_names_is_an_input_error(valid_document, tmp_path):
    """Found by the search above (CI, 2026-12-16): a signal mapping whose keys are not strings
    ({'': None, 0.0: None}) made the problem's own wording fail (TypeError)."""
    document = copy.deepcopy(valid_document)
    document["output"]["csv"] = str(tmp_path / "out.csv")
    document["inputs"]["rig.mu0"] = {"": None, 0.0: None}
    with pytest.raises(InputError, match=r"inputs\.rig\.mu0: a signal has exactly one of value"):
        path = tmp_path / "keys.yaml"
        path.write_text(yaml.safe_dump(document))
        load_scenario(path, build=False)
