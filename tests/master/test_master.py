"""The master on the real FMUs: convergence to the monolithic reference, multi-rate,
determinism, results on failure, cleanup."""
import json
import math

import numpy as np
import pandas as pd
import pytest
from fmpy.util import read_csv

from cosim.reference import ReferenceSetup, simulate_closed_loop
from cosim.analysis.csvio import metadata_path
from cosim.master.run import run_scenario
from cosim.scenario.schedules import PiecewiseConstant
from cosim.master.simulator import Simulator
from scenario_util import plant_step_document, write_scenario
from traction_physics.polach import TABLE1

STEPS = (4e-4, 2e-4, 1e-4, 5e-5)


@pytest.fixture(scope="module")
def reference():
    """The monolithic reference of scenarios/plant-step.yaml: a pi rad/s step at mu0 = 0.06."""
    return simulate_closed_loop(ReferenceSetup(
        friction=PiecewiseConstant.constant(TABLE1["low"]), t_stop=0.04,
        speed_command=PiecewiseConstant((0.0, 0.005), (2 * math.pi, 3 * math.pi))))


def run_plant(built_fmus, folder, algorithm, step, name="run", interval=4e-4, **changes):
    doc = plant_step_document(built_fmus, algorithm=algorithm)
    for spec in doc["fmus"].values():
        spec["step"] = step
    doc["output"].update(interval=interval, csv=str(folder / f"{name}.csv"))
    doc.update(changes)
    summary = run_scenario(write_scenario(folder, doc, f"{name}.yaml"), progress=False)
    assert summary.status.completed, summary.status.message
    return pd.read_csv(summary.csv)


def roller_error(frame, reference):
    ref = reference.set_index(np.round(reference["time"], 9)).loc[np.round(frame["time"], 9)]
    return np.max(np.abs(frame["rig.omega_roller"].to_numpy() - ref["rig.omega_roller"].to_numpy()))


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_cosimulation_converges_to_the_monolithic_reference(built_fmus, tmp_path, reference, algorithm):
    errors = [roller_error(run_plant(built_fmus, tmp_path, algorithm, h, f"{algorithm}-{h}"), reference)
              for h in STEPS]
    assert all(a > b for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < errors[0] / 5
    # the runs slip as the reference does: the comparison is of the hard case
    assert reference["rig.creepage"].min() < -0.3


def test_gauss_seidel_at_1e_4_s_is_within_0_1_percent_of_the_roller_speed_range(built_fmus, tmp_path,
                                                                               reference):
    error = roller_error(run_plant(built_fmus, tmp_path, "gauss-seidel", 1e-4), reference)
    assert error < 1e-3 * np.ptp(reference["rig.omega_roller"])  # measured: 0.026 %


def test_multi_rate_controller_stays_close_to_the_single_rate_run(built_fmus, tmp_path):
    single = run_plant(built_fmus, tmp_path, "gauss-seidel", 1e-4, "single", interval=1e-4)
    doc_multi = plant_step_document(built_fmus)
    doc_multi["fmus"]["controller"]["step"] = 5e-4
    doc_multi["output"].update(interval=5e-4, csv=str(tmp_path / "multi.csv"))
    summary = run_scenario(write_scenario(tmp_path, doc_multi, "multi.yaml"), progress=False)
    multi = pd.read_csv(summary.csv)
    assert list(np.diff(multi["time"]).round(12)) == [5e-4] * (len(multi) - 1)
    single = single.set_index(np.round(single["time"], 9)).loc[np.round(multi["time"], 9)]
    difference = np.abs(multi["rig.omega_roller"].to_numpy() - single["rig.omega_roller"].to_numpy())
    # a 5x slower speed-loop exchange changes the slip transient by at most 1 % of the
    # roller speed range (measured 0.6 %) and nothing once the rig has settled
    assert difference.max() < 0.01 * np.ptp(single["rig.omega_roller"])
    assert difference[-1] < 1e-5


def test_same_scenario_twice_gives_byte_identical_csv(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    paths = []
    for k in range(2):
        doc["output"]["csv"] = str(tmp_path / f"run{k}.csv")
        summary = run_scenario(write_scenario(tmp_path, doc, f"run{k}.yaml"), progress=False)
        paths.append(summary.csv)
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_result_csv_is_read_by_pandas_and_fmpy_and_metadata_describes_the_run(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    doc["output"]["csv"] = str(tmp_path / "r.csv")
    summary = run_scenario(write_scenario(tmp_path, doc), progress=False)
    frame = pd.read_csv(summary.csv)
    traj = read_csv(summary.csv)
    assert frame.columns[0] == "time" and traj.dtype.names[0] == "time"
    assert np.array_equal(traj["rig.omega_roller"], frame["rig.omega_roller"].to_numpy())
    assert all(c == "time" or c.split(".")[0] in ("rig", "motor", "controller") for c in frame.columns)
    meta = json.loads(metadata_path(summary.csv).read_text())
    assert meta["status"] == "completed" and meta["completed"] is True
    assert meta["rows"] == len(frame) == 401
    assert {"controller", "motor", "rig"} == set(meta["fmus"])
    assert all(len(f["source_hash"]) == 12 and len(f["sha256"]) == 64 for f in meta["fmus"].values())
    assert meta["fmus"]["motor"]["step"] == 1e-4 and meta["base_step"] == 1e-4
    assert {"fmpy", "pythonfmu", "numpy", "python"} <= set(meta["versions"])
    assert meta["wall_time"] > 0


def test_initial_outputs_reach_connected_inputs_before_the_first_step(built_fmus, tmp_path):
    doc = plant_step_document(built_fmus)
    doc["output"].update(csv=str(tmp_path / "init.csv"),
                         variables=["rig.omega_motor", "motor.omega_motor", "controller.omega_motor"])
    frame = pd.read_csv(run_scenario(write_scenario(tmp_path, doc), progress=False).csv)
    first = frame.iloc[0]
    assert first["motor.omega_motor"] == first["rig.omega_motor"] == pytest.approx(2 * math.pi)
    assert first["controller.omega_motor"] == first["rig.omega_motor"]


def test_fmu_error_at_a_known_time_keeps_every_row_and_marks_the_run_incomplete(built_fmus, tmp_path,
                                                                            monkeypatch):
    closed = []
    original_close = Simulator.close
    monkeypatch.setattr(Simulator, "close", lambda self: (closed.append(self.name), original_close(self)))
    doc = plant_step_document(built_fmus)
    doc["output"]["csv"] = str(tmp_path / "failed.csv")
    doc["events"] = [{"time": 0.0105, "variable": "rig.T_e", "action": "override", "value": float("nan")}]
    summary = run_scenario(write_scenario(tmp_path, doc), progress=False)
    assert not summary.status.completed and summary.status.status == "failed"
    assert "rig: fmi2DoStep at t=0.0105 s returned discard: rig: input T_e is nan at t=0.0105 s" \
        in summary.status.message
    frame = pd.read_csv(summary.csv)
    assert frame["time"].iloc[-1] == pytest.approx(0.0105)
    assert np.allclose(np.diff(frame["time"]), 1e-4) and len(frame) == 106
    meta = json.loads(metadata_path(summary.csv).read_text())
    assert meta["status"] == "failed" and meta["completed"] is False
    assert meta["time_reached"] == pytest.approx(0.0105) and meta["rows"] == 106
    assert summary.csv == tmp_path / "failed.partial.csv" and not (tmp_path / "failed.csv").exists()
    assert not (tmp_path / "failed.csv.part").exists()
    assert sorted(closed) == ["controller", "motor", "rig"]  # every FMU freed on the error path


def test_the_master_uses_no_private_fmpy_name():
    """fmpy's private attributes change between releases (``_functions`` is not in fmpy 0.3.20,
    the declared minimum): the per-step calls are bound from the FMU's library itself."""
    import re
    from pathlib import Path

    sources = Path(__file__).resolve().parents[2] / "cosim"
    private = re.compile(r"\b(?:_fmu|fmu)\._(?!fmu\b)[a-z]\w*")
    found = [f"{p.name}: {m.group(0)}" for p in sources.rglob("*.py") for m in private.finditer(p.read_text())]
    assert found == []
