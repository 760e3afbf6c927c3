"""Progress where stderr is not a terminal (issue 27: a log or CI saw nothing until the end): a line
at every tenth of the simulated time, however the master's reports fall."""
import io
import re

import pytest

from cosim.master.progress import NoProgress, ProgressLines, progress_for


@pytest.mark.parametrize("reports", [1000, 7, 3], ids=["dense", "sparse", "coarse"])
def test_a_line_at_every_tenth_of_the_run_and_one_at_its_end(reports):
    stream = io.StringIO()
    lines = ProgressLines(1.0, 4.5, "run", stream)
    times = [1.0 + 3.5 * k / reports for k in range(1, reports + 1)]
    for t in times:
        lines.on_progress(t)
    shares = [int(m) for m in re.findall(r"^run: (\d+)% \(t=", stream.getvalue(), flags=re.M)]
    assert shares[-1] == 100 and shares == sorted(set(shares))
    # one line per tenth crossed: a report crossing several tenths gives one line
    tenths = {int(10 * (t - 1.0) / 3.5 + 1e-9) for t in times} - {0}
    assert len(shares) == len(tenths)
    if reports >= 10:
        assert shares == [10 * k for k in range(1, 11)]
    assert "(t=4.5 of 4.5 s, " in stream.getvalue()


def test_the_bar_on_a_terminal_lines_elsewhere_nothing_when_quiet(monkeypatch):
    monkeypatch.setattr("sys.stderr.isatty", lambda: False, raising=False)
    assert isinstance(progress_for(0.0, 1.0, "x"), ProgressLines)
    quiet = progress_for(0.0, 1.0, "x", enabled=False)
    assert isinstance(quiet, NoProgress) and "tqdm" not in type(quiet).__module__
