"""The controller FMU's doStep, timed call by call: recorded inputs replayed through fmpy.

A closed-loop result CSV (from ``cosim run``) holds the controller's inputs and its
torque command at every exchange. This module instantiates the controller FMU alone
(through ``cosim.master.simulator``, so through fmpy and pythonfmu's C wrapper, as any host
calls it), sets the scenario's parameters, feeds row k + 1's inputs before the step
from t_k (the recorded inputs are those its step used) and times every ``fmi2DoStep``
with ``perf_counter``. It also checks that the replayed torque command reproduces the
recorded one, so the time is that of the same work.

    python bench/controller_replay.py SCENARIO RESULT.csv [--instance controller] [--native]

prints the median, mean and 90th percentile of doStep [us] and the largest torque
command difference [N.m]. With ``--baseline SCENARIO2 RESULT2.csv`` it replays both,
alternately for ``--rounds`` rounds in the same process, and prints the ratio of their
medians (the cost of one controller against the other, on the same machine at the same
time), e.g. the native (C) controller against the Python one
(``--native``, ``--baseline-native`` choose the builds), or the robust controller against
the paper's published algorithm:

    python bench/controller_replay.py scenarios/paper-with-controller.yaml RESULT.csv \
        --baseline scenarios/paper-method.yaml RESULT_OF_PAPER_METHOD.csv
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


def replay(scenario_path: Path, csv: Path, instance: str = "controller", native: bool = False) -> dict:
    """{"median_us", "mean_us", "p90_us", "steps", "max_torque_difference"} of one replay;
    ``native``: the controller's native (C) build, fmus/native/ (docs/native.md)."""
    from fmpy import extract

    from cosim.scenario.load import load_scenario
    from cosim.scenario.model import Overrides
    from cosim.master.simulator import Simulator

    scenario = load_scenario(scenario_path, Overrides(native=native))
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


def _line(r: dict) -> str:
    return (f"doStep median {r['median_us']:.1f} us, mean {r['mean_us']:.1f} us, p90 {r['p90_us']:.1f} us "
            f"over {r['steps']} steps; largest |T_e_ref - recorded| {r['max_torque_difference']:.3g} N.m")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("csv", type=Path, help="a closed-loop result of SCENARIO")
    parser.add_argument("--instance", default="controller")
    parser.add_argument("--native", action="store_true", help="replay the native (C) build of the FMU")
    parser.add_argument("--baseline-native", action="store_true", help="the baseline on the native build")
    parser.add_argument("--baseline", nargs=2, type=Path, metavar=("SCENARIO", "CSV"),
                        help="replay this too and print the ratio of the medians")
    parser.add_argument("--rounds", type=int, default=3, help="alternate replays per scenario (with --baseline)")
    args = parser.parse_args()
    if args.baseline is None:
        print(_line(replay(args.scenario, args.csv, args.instance, args.native)))
        return
    subject, baseline = [], []
    for _ in range(args.rounds):  # alternately, so that both see the machine's same load
        baseline.append(replay(*args.baseline, args.instance, args.baseline_native))
        subject.append(replay(args.scenario, args.csv, args.instance, args.native))
    for name, runs in (("baseline", baseline), ("subject", subject)):
        best = min(runs, key=lambda r: r["median_us"])
        print(f"{name:8s} ({runs[0]['steps']} steps, best of {len(runs)}): {_line(best)}")
    ratio = min(r["median_us"] for r in subject) / min(r["median_us"] for r in baseline)
    print(f"subject / baseline doStep median: {ratio:.2f}")


if __name__ == "__main__":
    sys.exit(main())
