"""Replay a closed-loop run's recorded controller inputs into a controller FMU through
fmpy, one step at a time, and give every output at every step: the back-to-back test of
the native (C) controller against the Python one feeds both the same inputs."""
from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np
import pandas as pd


def replay_outputs(fmu: Path, scenario_path: Path, csv: Path, parameters: dict | None = None,
                   instance: str = "controller", stop_step: int | None = None) -> dict[str, np.ndarray]:
    """{output: values after each step}: row k + 1's inputs set before the step from t_k (the
    inputs the closed loop's step used), the scenario's parameters and ``parameters`` set first."""
    from fmpy import extract, read_model_description

    from cosim.master.simulator import Simulator
    from cosim.scenario.load import load_scenario

    scenario = load_scenario(scenario_path)
    spec = scenario.fmus[instance]
    md = read_model_description(str(fmu))
    inputs = [v.name for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    frame = pd.read_csv(csv, usecols=["time", *(f"{instance}.{v}" for v in inputs)])
    rows = frame[[f"{instance}.{v}" for v in inputs]].to_numpy().tolist()
    step = spec.step_ns / 1e9
    every = round(step / float(frame["time"].iloc[1] - frame["time"].iloc[0]))
    last = len(rows) - every if stop_step is None else min(len(rows) - every, stop_step * every)
    values = []
    with tempfile.TemporaryDirectory(prefix="cosim-b2b-") as unzip:
        sim = Simulator(instance, md, extract(str(fmu), unzip))
        try:
            sim.setup(scenario.start_time)
            sim.set_values({**spec.parameters, **(parameters or {}), **dict(zip(inputs, rows[0]))})
            sim.exit_initialization()
            writer, reader = sim.batch(inputs, getter=False), sim.batch(outputs, getter=True)
            values.append(reader.read())
            for k in range(0, last, every):
                writer.write(rows[k + every])
                sim.step(scenario.start_time + k // every * step, step)
                values.append(reader.read())
        finally:
            sim.close()
    table = np.array(values)
    return {name: table[:, j] for j, name in enumerate(outputs)}


def worst_relative_difference(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> tuple[str, float, int]:
    """(output, largest |a - b| over the output's range in a (1 where the range is 0), step) of the worst output."""
    worst = ("", 0.0, 0)
    for name, x in a.items():
        y = b[name]
        span = float(np.ptp(x)) or 1.0
        diff = np.abs(x - y) / span
        k = int(np.nanargmax(diff)) if np.isfinite(diff).any() else 0
        if not np.isfinite(diff).all():
            return name, float("inf"), int(np.flatnonzero(~np.isfinite(diff))[0])
        if diff[k] > worst[1]:
            worst = (name, float(diff[k]), k)
    return worst
