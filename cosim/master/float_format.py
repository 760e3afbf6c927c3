"""Doubles as CSV text exactly as ``repr`` writes them, by the compiled formatter
(``native/float_repr.c``: Ryu's shortest digits) when it is built, else by ``repr``.

A paper run's CSV holds 1.6 million doubles; ``repr`` writes one in about 0.6 us, so the
CSV writer took longer than an all-native run's loop. The compiled formatter writes the
same text about ten times faster (tests/master/test_float_format.py compares it with repr).
(Its tables of powers of five are computed where the library is built: ``native_library``.)
"""
from __future__ import annotations

import ctypes

def format_rows(values, n_columns: int) -> str:
    """Doubles (an ``array('d')``), row after row, as CSV lines, each value as ``repr`` writes it."""
    return format_rows_bytes(values, n_columns).decode("ascii")


def format_rows_bytes(values, n_columns: int) -> bytes:
    """``format_rows`` as ASCII bytes (the CSV writer writes them as they are)."""
    from cosim.master.native_library import library

    lib = library()
    n_rows = len(values) // n_columns
    if lib is None or not n_rows:
        row_format = ",".join(["%r"] * n_columns)
        return "".join(row_format % tuple(values[i:i + n_columns]) + "\n"
                       for i in range(0, len(values), n_columns)).encode("ascii")
    out = ctypes.create_string_buffer(len(values) * 25 + n_rows)
    address, _ = values.buffer_info()
    written = lib.cosim_format_rows(ctypes.c_void_p(address), n_rows, n_columns, out)
    return out.raw[:written]
