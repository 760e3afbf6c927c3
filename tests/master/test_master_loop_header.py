"""The compiled loop's two sides kept alike: ``native/master_loop.h``'s structures and enums
against their ctypes mirror in ``cosim/master/compiled_loop.py``. A field added, removed,
reordered or retyped on one side only would make the C loop read the wrong bytes with no error;
here it fails, naming the field."""
import ctypes
import re
from ctypes import POINTER, c_double, c_int, c_longlong, c_size_t, c_uint, c_void_p

import pytest

from cosim.fmu.native_build import native_source_dir
from cosim.master import compiled_loop
from native_lib import c_structs

HEADER = native_source_dir() / "master_loop.h"
#: the header's C types in ctypes (function pointers are passed as void*)
C_TYPES = {"int": c_int, "double": c_double, "size_t": c_size_t, "long long": c_longlong, "void*": c_void_p,
           "do_step_fn": c_void_p, "int*": POINTER(c_int), "double*": POINTER(c_double),
           "unsigned int*": POINTER(c_uint)}
MIRRORS = {"Batch": compiled_loop._Batch, "LoopNode": compiled_loop._Node, "Columns": compiled_loop._Columns,
           "Failure": compiled_loop._Failure}


def _source() -> str:
    return re.sub(r"/\*.*?\*/", "", HEADER.read_text(), flags=re.S)


def header_structs() -> dict[str, list[tuple[str, str, int]]]:
    return c_structs(HEADER.read_text())


def header_enums() -> dict[str, int]:
    values = {}
    for body in re.findall(r"enum\s*\{(.*?)\}\s*;", _source(), re.S):
        for name, value in re.findall(r"(\w+)\s*=\s*(\d+)", body):
            values[name] = int(value)
    return values


def test_the_header_parses_into_the_four_structures():
    assert set(header_structs()) == set(MIRRORS)
    assert ("in_batches", "Batch", 3) in header_structs()["LoopNode"]


@pytest.mark.parametrize("struct", sorted(MIRRORS))
def test_each_ctypes_mirror_has_the_headers_fields_in_order_and_type(struct):
    expected = []
    for name, c_type, length in header_structs()[struct]:
        kind = MIRRORS[c_type] if c_type in MIRRORS else C_TYPES[c_type]
        expected.append((name, kind * length if length else kind))
    actual = list(MIRRORS[struct]._fields_)
    assert [n for n, _ in actual] == [n for n, _ in expected]
    for (name, mine), (_, theirs) in zip(actual, expected):
        assert mine == theirs or (issubclass(mine, ctypes.Array) and mine._type_ == theirs._type_
                                  and mine._length_ == theirs._length_), f"{struct}.{name}: {mine} != {theirs}"
    assert ctypes.sizeof(MIRRORS[struct]) > 0


def test_the_failure_codes_batch_types_and_column_kinds_are_the_headers():
    enums = header_enums()
    assert {name: enums[name] for name in enums if name.startswith("FAILED_")} == {
        "FAILED_NOTHING": compiled_loop.FAILED_NOTHING,
        "FAILED_SETTING_INPUTS": compiled_loop.FAILED_SETTING_INPUTS,
        "FAILED_DO_STEP": compiled_loop.FAILED_DO_STEP,
        "FAILED_GETTING_OUTPUTS": compiled_loop.FAILED_GETTING_OUTPUTS,
        "FAILED_NON_FINITE_OUTPUT": compiled_loop.FAILED_NON_FINITE_OUTPUT}
    assert (enums["LOOP_REAL"], enums["LOOP_INT"]) == (compiled_loop.LOOP_REAL, compiled_loop.LOOP_INT)
    assert {k: enums[f"COLUMN_{k.upper()}"] for k in compiled_loop.COLUMN_KINDS} == compiled_loop.COLUMN_KINDS
