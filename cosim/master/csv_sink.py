"""The process that turns a run's rows into CSV text, on the machine's other core.

Writing a float exactly (``repr``, the shortest string that reads back to the same
double) costs about half a microsecond; a paper-scenario row of 43 columns every
1e-4 s would cost the master a fifth of its time. So the master sends its rows as
raw doubles down a pipe, and this process formats and writes them:

    python -m cosim.master.csv_sink PART_FILE N_COLUMNS

stdin: the header line (UTF-8, ending in a newline), then rows of N_COLUMNS
native doubles. At end of input the file is complete; a partial last row (the
master was killed mid-write) is dropped. The process ignores SIGINT and SIGTERM:
it ends when its input ends, so that the master, which handles those signals,
decides when the file is complete (interrupts.py). It runs in its own session, so a
Ctrl-C in the terminal reaches only the master.
"""
from __future__ import annotations

import array
import signal
import sys

ROWS_PER_READ = 4096


def write_rows(source, target, n_columns: int) -> int:
    """Copy the header line, then format doubles from ``source`` as CSV rows into the binary file
    ``target``; returns the rows."""
    from cosim.master.float_format import format_rows_bytes

    target.write(source.readline())
    row_bytes = 8 * n_columns
    rows = 0
    while True:
        data = source.read(ROWS_PER_READ * row_bytes)
        if not data:
            return rows
        whole = len(data) - len(data) % row_bytes  # a partial row: only at a killed master's end
        target.write(format_rows_bytes(array.array("d", data[:whole]), n_columns))
        rows += whole // row_bytes


def main(argv: list[str]) -> int:
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, signal.SIG_IGN)
    part, n_columns = argv[1], int(argv[2])
    with open(part, "wb") as target:
        write_rows(sys.stdin.buffer, target, n_columns)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
