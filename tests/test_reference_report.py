"""Key figures of a result file: read in chunks, the same as of the whole table."""
from __future__ import annotations

import numpy as np
import pandas as pd

from cosim.analysis import reference_report


def test_key_figures_read_in_chunks_equal_those_of_the_whole_table(tmp_path, monkeypatch):
    rng = np.random.default_rng(3)
    n = 1000
    time = np.arange(n) * 1e-4
    mu0 = np.where(time < 0.03, 0.3, np.where(time < 0.07, 0.06, 0.3))  # 0.3 again: a separate phase
    frame = pd.DataFrame({"time": time, "rig.mu0": mu0, "rig.creepage": rng.normal(0, 0.01, n),
                          "rig.creep_force": rng.normal(0, 500, n), "motor.T_e": rng.normal(0, 300, n),
                          "rig.other": 1.0})
    csv = tmp_path / "r.csv"
    frame.to_csv(csv, index=False)
    monkeypatch.setattr(reference_report, "CHUNK_ROWS", 7)  # phases split across many chunks
    lines = reference_report.key_figures_of_file(csv)
    assert lines == reference_report.key_figures(pd.read_csv(csv))
    assert len(lines) == 3


def test_a_file_without_the_key_columns_has_no_key_figures(tmp_path):
    csv = tmp_path / "r.csv"
    pd.DataFrame({"time": [0.0, 1.0], "a.x": [1.0, 2.0]}).to_csv(csv, index=False)
    assert reference_report.key_figures_of_file(csv) == []
