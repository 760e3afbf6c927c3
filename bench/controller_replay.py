"""The controller FMU's doStep, timed call by call: recorded inputs replayed through fmpy.

A closed-loop result CSV (from ``cosim run``) holds the controller's inputs and its
torque command at every exchange. This module instantiates the controller FMU alone
(through ``cosim.simulator``, so through fmpy and pythonfmu's C wrapper, as any host
calls it), sets the scenario's parameters, feeds row k + 1's inputs before the step
from t_k (the recorded inputs are those its step used) and times every ``fmi2DoStep``
with ``perf_counter``. It also checks that the replayed torque command reproduces the
recorded one, so the time is that of the same work.

    python bench/controller_replay.py SCENARIO RESULT.csv [--instance controller]

prints the median, mean and 90th percentile of doStep [us] and the largest torque
command difference [N.m].
"""
from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd


def replay(scenario_path: Path, csv: Path, instance: str = "controller") -> dict:
    """{"median_us", "mean_us", "p90_us", "steps", "max_torque_difference"} of one replay."""
    from fmpy import extract

    from cosim.scenario import load_scenario
    from cosim.simulator import Simulator

    scenario = load_scenario(scenario_path)
    fmu = scenario.fmus[instance]
    inputs = [v for v, var in fmu.variables.items() if var.causality == "input" and var.type == "Real"]
    frame = pd.read_csv(csv, usecols=["time", *(f"{instance}.{v}" for v in inputs), f"{instance}.T_e_ref"])
    columns = frame[[f"{instance}.{v}" for v in inputs]].to_numpy().tolist()
    step = fmu.step_ns / 1e9
    every = round(step / float(frame["time"].iloc[1] - frame["time"].iloc[0]))
    durations, commands = [], []
    with tempfile.TemporaryDirectory(prefix="cosim-replay-") as unzip:
        sim = Simulator(instance, fmu.model_description, extract(str(fmu.path), unzip))
        try:
            sim.setup(scenario.start_time)
            sim.set_values({**fmu.parameters, **dict(zip(inputs, columns[0]))})
            sim.exit_initialization()
            writer, reader = sim.batch(inputs, getter=False), sim.batch(["T_e_ref"], getter=True)
            clock = time.perf_counter
            for k in range(0, len(columns) - every, every):
                writer.write(columns[k + every])
                started = clock()
                sim.step(scenario.start_time + k // every * step, step)
                durations.append(clock() - started)
                commands.append(reader.read()[0])
        finally:
            sim.close()
    recorded = frame[f"{instance}.T_e_ref"].to_numpy()[every::every][:len(commands)]
    us = [d * 1e6 for d in durations]
    return {"median_us": statistics.median(us), "mean_us": statistics.fmean(us),
            "p90_us": float(np.percentile(us, 90)), "steps": len(us),
            "max_torque_difference": float(np.max(np.abs(np.array(commands) - recorded)))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("csv", type=Path, help="a closed-loop result of SCENARIO")
    parser.add_argument("--instance", default="controller")
    args = parser.parse_args()
    r = replay(args.scenario, args.csv, args.instance)
    print(f"doStep median {r['median_us']:.1f} us, mean {r['mean_us']:.1f} us, p90 {r['p90_us']:.1f} us "
          f"over {r['steps']} steps; largest |T_e_ref - recorded| {r['max_torque_difference']:.3g} N.m")


if __name__ == "__main__":
    sys.exit(main())
