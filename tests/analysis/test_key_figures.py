"""Key figures of a result file: read in chunks, the same as of the whole table; read through
instance roles, the same whatever the instances are called."""
from __future__ import annotations

import numpy as np
import pandas as pd

from cosim.analysis import key_figures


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
    monkeypatch.setattr(key_figures, "CHUNK_ROWS", 7)  # phases split across many chunks
    lines = key_figures.phase_lines_of_file(csv)
    assert lines == key_figures.phase_lines(pd.read_csv(csv))
    assert len(lines) == 3


def test_a_file_without_the_key_columns_has_no_key_figures(tmp_path):
    csv = tmp_path / "r.csv"
    pd.DataFrame({"time": [0.0, 1.0], "a.x": [1.0, 2.0]}).to_csv(csv, index=False)
    assert key_figures.phase_lines_of_file(csv) == []


def test_key_figures_read_through_roles_whatever_the_instances_are_called(tmp_path):
    """Renaming the instances (my_rig, m, c) changes no key figure and loses no summary line;
    the roles come from the run's metadata, else from the columns."""
    import json

    rng = np.random.default_rng(5)
    n = 400
    time = np.arange(n) * 1e-4
    values = {"time": time, "rig.mu0": np.where(time < 0.02, 0.3, 0.06), "rig.creepage": rng.normal(0, 0.01, n),
              "rig.creep_force": rng.normal(0, 500, n), "rig.omega_roller": np.zeros(n), "motor.T_e": rng.normal(0, 300, n),
              "controller.T_e_ref": np.zeros(n), "controller.mu0_est": np.zeros(n)}
    plain = tmp_path / "plain.csv"
    pd.DataFrame(values).to_csv(plain, index=False)
    names = {"rig": "my_rig", "motor": "m", "controller": "c"}
    renamed = {(f"{names[k.split('.')[0]]}.{k.split('.')[1]}" if "." in k else k): v for k, v in values.items()}
    inferred = tmp_path / "inferred.csv"
    pd.DataFrame(renamed).to_csv(inferred, index=False)
    recorded = tmp_path / "recorded.csv"
    pd.DataFrame(renamed).to_csv(recorded, index=False)
    recorded.with_suffix(".meta.json").write_text(json.dumps({"roles": names}))
    expected = key_figures.phase_lines_of_file(plain)
    assert len(expected) == 2
    assert key_figures.phase_lines_of_file(inferred) == expected
    assert key_figures.phase_lines_of_file(recorded) == expected
    assert key_figures.key_figures(inferred) == key_figures.key_figures(plain) != {}


def test_roles_are_inferred_from_outputs_and_ambiguity_leaves_a_role_out():
    from cosim.analysis.roles import infer_roles

    assert infer_roles({"a": ["creepage", "creep_force", "omega_roller", "T_e"], "b": ["T_e", "psi_r"],
                        "c": ["T_e_ref", "mu0_est", "T_e_est"]}) == {"rig": "a", "controller": "c", "motor": "b"}
    two_motors = infer_roles({"m1": ["T_e"], "m2": ["T_e"]})
    assert "motor" not in two_motors


def test_a_friction_ramp_is_summarised_in_one_line_not_one_per_sample(tmp_path):
    n = 300
    time = np.arange(n) * 1e-4
    mu0 = np.clip(0.3 - (time - 0.01) * 15.0, 0.06, 0.3)  # a ramp: a new value every sample, then 0.06
    frame = pd.DataFrame({"time": time, "rig.mu0": mu0, "rig.creepage": np.linspace(0, 0.05, n),
                          "rig.creep_force": np.full(n, 100.0), "motor.T_e": np.full(n, 50.0)})
    csv = tmp_path / "ramp.csv"
    frame.to_csv(csv, index=False)
    lines = key_figures.phase_lines_of_file(csv)
    assert len(lines) == 1 and lines[0].startswith("mu0 varying, ")
    assert "from 0.06 to 0.3" in lines[0] and "peak |creepage| 5.00 %" in lines[0]
    assert lines == key_figures.phase_lines(frame)
    assert not any(name.startswith("peak_creepage_phase") for name in key_figures.key_figures(csv))


def test_a_role_is_left_to_the_user_where_two_instances_could_play_it():
    from cosim.analysis.roles import role_candidates

    candidates = role_candidates({"front": ["creepage", "creep_force", "omega_roller"],
                                  "rear": ["creepage", "creep_force", "omega_roller"], "m": ["T_e"]})
    assert candidates["rig"] == ["front", "rear"] and candidates["motor"] == ["m"]
