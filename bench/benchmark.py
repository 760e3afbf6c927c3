"""Benchmark: the paper scenario with and without the controller, on this master and on libcosim, CoFmuPy and the monolithic reference.

One invocation runs, side by side on the same FMUs (one ``cosim build``), steps and stop
time, each engine in its own process (so each has its own peak memory and none warms
another's caches):

- this master, Gauss-Seidel (the scenarios' algorithm), the same on the native (C) motor
  and rig with the Python controller (``native-plant``, docs/native.md), the same with all three
  FMUs native (``native``: the real-time factor of the whole ``cosim run`` process beside its
  loop's), Jacobi, and Gauss-Seidel with
  the controller in a process of its own (``parallel``: it steps while the master steps
  motor and rig, and its command reaches the motor one step later), with its CSV written
  as always: wall and CPU time of the loop, real-time factor, the share of wall time
  inside each FMU's doStep, inside the get/set calls, and in the master itself (the
  rest: the loop, events, rows, progress), peak memory;
- libcosim (``libcosim_runner``, Jacobi, no logging) and CoFmuPy (``cofmupy_runner``,
  its one global step, no logging);
- the monolithic reference (``reference_runner``) for the scenario without the
  controller (it has no estimator).

Then the controller FMU's doStep, call by call (``controller_replay``, the inputs of
this master's run replayed through fmpy), and the peak memory of a long run
(``--long-stop-time``, default 60 s) against the 3.5 s one.

Times are ratios against this master's Gauss-Seidel run of the same scenario in the
same round, CPU time beside wall time: the machines are shared, and CPU time moves
less with the load. ``--rounds N`` repeats the engines in turn and reports medians.

    python bench/benchmark.py [--stop-time 3.5] [--rounds 1] [--long-stop-time 60]
                              [--engines ours,native-plant,native,jacobi,parallel,libcosim,cofmupy,reference]
                              [--out DIR]

writes ``benchmark.json`` (every record) and ``benchmark.md`` (the tables) into DIR
(default ``results/bench``) and prints the tables.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Optional

import pandas as pd

from cosim.master.execution import time_shares
from cosim.analysis.metrics import peak_creepage
from engines import last_line
from scenario_copy import retarget

BENCH = Path(__file__).resolve().parent
PROJECT = BENCH.parent
SCENARIOS = {"with controller": PROJECT / "scenarios" / "paper-with-controller.yaml",
             "without controller": PROJECT / "scenarios" / "paper-without-controller.yaml"}
ENGINES = ("ours", "native-plant", "native", "jacobi", "parallel", "libcosim", "cofmupy", "reference")
OWN_PROCESS = ("controller",)  # the engine "parallel": these instances in processes of their own
TARGETS = {"real_time_factor": 1.0, "master_share": 0.15, "controller_median_us": 50.0,
           "long_run_memory_growth": 0.20, "native_plant_real_time_factor": 1.1, "native_plant_master_us": 10.0,
           "native_process_real_time_factor": 3.0, "native_process_real_time_factor_stretch": 8.0,
           "native_controller_median_us": 3.0}
NATIVE_OPTIONS = {"": [], "plant": ["--native-plant"], "all": ["--native"]}
BASE_STEP = 1e-4  # [s] the paper scenarios' communication step: a run's steps are its stop time over it


def _environment() -> dict:
    return {**os.environ, "PYTHONPATH": os.pathsep.join([str(PROJECT), str(BENCH),
                                                         os.environ.get("PYTHONPATH", "")])}


def measured(command: list[str], cwd: Path) -> tuple[str, float, str]:
    """Run ``command``; (its stdout, its peak resident memory [MiB], its stderr's last line).
    The peak is the process's own or its largest waited-for child's (``os.wait4``)."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        process = subprocess.Popen(command, cwd=cwd, env=_environment(), stdout=out, stderr=err, text=True)
        _, status, usage = os.wait4(process.pid, 0)
        process.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
        out.seek(0), err.seek(0)
        stdout, stderr = out.read(), err.read()
    if process.returncode != 0:
        raise RuntimeError(last_line(stderr) or f"exit code {process.returncode}")
    return stdout, usage.ru_maxrss / 1024, last_line(stderr)


def ours(scenario: Path, stop_time: float, fmu_dir: Path, work: Path, algorithm: Optional[str],
         own_process: tuple = (), native: str = "") -> dict:
    """This master (``cosim run``) on a copy of ``scenario``: the record, from its metadata, and
    the whole process's wall time (start-up, loading, the run, the summary).
    ``native``: "plant", the motor and the rig are their native (C) builds; "all", the
    controller too (docs/native.md)."""
    copy = retarget(scenario, work, fmu_dir, algorithm, own_process)
    csv = copy.with_suffix(".csv")
    started = time.perf_counter()
    _, peak, _ = measured([sys.executable, "-m", "cosim.cli", "run", str(copy), "--stop-time", repr(stop_time),
                           "--out", str(csv), "--quiet", *NATIVE_OPTIONS[native]], work)
    process_wall = time.perf_counter() - started
    meta = json.loads(csv.with_suffix(".meta.json").read_text())
    if meta["status"] != "completed":
        raise RuntimeError(f"run {meta['status']}: {meta.get('message', '')}")
    wall = meta["run_wall_time"]
    do_step, exchange, master = time_shares(wall, meta["fmu_seconds"])
    result = pd.read_csv(csv, usecols=["time", "rig.mu0", "rig.creepage"])
    engine = "this master, " + (algorithm or "gauss-seidel")
    if own_process:
        engine += f", {' and '.join(own_process)} in its own process"
    engine += {"": "", "plant": ", native motor and rig", "all": ", all three FMUs native"}[native]
    steps = round(stop_time / BASE_STEP)
    return {"engine": engine, "wall_time": wall, "master_us_per_step": wall * master / steps * 1e6,
            "controller_doStep_time": meta["fmu_seconds"].get("controller", {}).get("doStep", 0.0),
            "cpu_time": meta["run_cpu_time"], "simulated": stop_time, "real_time_factor": stop_time / wall,
            "setup_time": meta["wall_time"] - wall, "process_wall_time": process_wall,
            "process_real_time_factor": stop_time / process_wall, "peak_rss_mib": peak, "doStep_share": do_step,
            "exchange_share": exchange, "master_share": master,
            "peak_creepage": peak_creepage(result), "csv": str(csv)}


def engine_record(runner: str, scenario: Path, stop_time: float, fmu_dir: Path, work: Path) -> dict:
    out, peak, _ = measured([sys.executable, str(BENCH / f"{runner}.py"), str(scenario), "--stop-time",
                             repr(stop_time), "--out", str(work), "--fmu-dir", str(fmu_dir)], work)
    record = json.loads(last_line(out))
    record["peak_rss_mib"] = record.get("peak_rss_mib", peak)
    return record


def reference_record(stop_time: float, work: Path) -> dict:
    out, peak, _ = measured([sys.executable, str(BENCH / "reference_runner.py"), "--stop-time",
                             repr(stop_time), "--out", str(work)], work)
    return {**json.loads(last_line(out)), "peak_rss_mib": peak}


def one_run(engine: str, label: str, stop_time: float, fmu_dir: Path, work: Path) -> Optional[dict]:
    scenario = SCENARIOS[label]
    work.mkdir(parents=True, exist_ok=True)
    if engine == "ours":
        return ours(scenario, stop_time, fmu_dir, work, None)
    if engine == "native-plant":
        return ours(scenario, stop_time, fmu_dir, work, None, native="plant")
    if engine == "native":
        return ours(scenario, stop_time, fmu_dir, work, None, native="all")
    if engine == "jacobi":
        return ours(scenario, stop_time, fmu_dir, work, "jacobi")
    if engine == "parallel":
        return ours(scenario, stop_time, fmu_dir, work, None, OWN_PROCESS)
    if engine == "reference":
        return reference_record(stop_time, work) if label == "without controller" else None
    return engine_record(f"{engine}_runner", scenario, stop_time, fmu_dir, work)


def run_rounds(engines: list[str], rounds: int, stop_time: float, fmu_dir: Path, out: Path) -> list[dict]:
    records = []
    for r in range(1, rounds + 1):
        for label in SCENARIOS:
            for engine in engines:
                load = os.getloadavg()[0]
                print(f"round {r}, {label}: {engine} ...", end=" ", flush=True, file=sys.stderr)
                try:
                    record = one_run(engine, label, stop_time, fmu_dir, out / f"round-{r}" / label.replace(" ", "-") / engine)
                except Exception as exc:  # an engine that cannot run is reported, the others go on
                    record = {"engine": engine, "error": str(exc).splitlines()[0] if str(exc) else type(exc).__name__}
                if record is None:
                    print("n/a", file=sys.stderr)
                    continue
                record.update(round=r, scenario=label, key=engine, load_before=load)
                print(record.get("error") or f"{record['wall_time']:.1f} s", file=sys.stderr)
                records.append(record)
    return records


def _median(values: list[float]) -> float:
    return statistics.median(values) if values else float("nan")


def completed(records: list[dict], key: str, label: Optional[str] = None) -> list[dict]:
    """The records of engine ``key`` (of scenario ``label``, or of every one) that did not fail."""
    return [r for r in records if r["key"] == key and label in (None, r["scenario"]) and "error" not in r]


def ratios(records: list[dict], key: str, label: str, measure: str) -> list[float]:
    """``measure`` of each run of ``key`` over this master's Gauss-Seidel run of the same round."""
    base = {r["round"]: r for r in completed(records, "ours", label)}
    return [r[measure] / base[r["round"]][measure] for r in completed(records, key, label) if r["round"] in base]


def ratio_table(records: list[dict], engines: list[str]) -> list[str]:
    lines = ["| scenario | engine | wall [s] | CPU [s] | RTF | wall / ours | CPU / ours | peak memory [MiB] |",
             "|---|---|---|---|---|---|---|---|"]
    for label in SCENARIOS:
        for engine in engines:
            runs = [r for r in records if r["scenario"] == label and r["key"] == engine]
            if not runs:
                continue
            good = completed(runs, engine)
            if not good:
                lines.append(f"| {label} | {engine} | failed: {runs[0]['error']} | | | | | |")
                continue
            wall_ratio, cpu_ratio = (ratios(records, engine, label, m) for m in ("wall_time", "cpu_time"))
            lines.append(f"| {label} | {good[0]['engine']} | {_median([r['wall_time'] for r in good]):.2f} "
                         f"| {_median([r['cpu_time'] for r in good]):.2f} "
                         f"| {_median([r['real_time_factor'] for r in good]):.2f} "
                         f"| {_median(wall_ratio):.2f} | {_median(cpu_ratio):.2f} "
                         f"| {_median([r['peak_rss_mib'] for r in good]):.0f} |")
    return lines


def share_table(records: list[dict]) -> list[str]:
    ourselves = completed(records, "ours")
    if not ourselves:
        return []
    names = list(ourselves[0]["doStep_share"])
    lines = ["| scenario | " + " | ".join(f"{n} doStep" for n in names) + " | get/set | master |",
             "|---|" + "---|" * (len(names) + 2)]
    for label in SCENARIOS:
        runs = [r for r in ourselves if r["scenario"] == label]
        if runs:
            cells = [f"{_median([r['doStep_share'][n] for r in runs]):.1%}" for n in names]
            cells += [f"{_median([r['exchange_share'] for r in runs]):.1%}",
                      f"{_median([r['master_share'] for r in runs]):.1%}"]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def controller_steps(records: list[dict], native: bool = False) -> Optional[dict]:
    """The controller FMU's doStep replayed (``native``: its C build) on the inputs of the last run."""
    from controller_replay import replay

    runs = completed(records, "native" if native else "ours", "with controller")
    return replay(SCENARIOS["with controller"], Path(runs[-1]["csv"]), native=native) if runs else None


def long_run(stop_time: float, fmu_dir: Path, out: Path) -> dict:
    print(f"long run, with controller, {stop_time:g} s ...", end=" ", flush=True, file=sys.stderr)
    record = ours(SCENARIOS["with controller"], stop_time, fmu_dir, out / "long-run", None)
    print(f"{record['wall_time']:.1f} s", file=sys.stderr)
    Path(record["csv"]).unlink()  # hundreds of MB; its metadata stays
    return record


def native_plant_verdicts(records: list[dict]) -> list[str]:
    """The native plant with the Python controller: real-time factor, the master's own time
    per step, and the bound the controller's doStep alone sets on the real-time factor."""
    lines = []
    for label in SCENARIOS:
        runs = completed(records, "native-plant", label)
        if not runs:
            continue
        rtf = _median([r["real_time_factor"] for r in runs])
        master = _median([r["master_us_per_step"] for r in runs])
        python = completed(records, "ours", label)
        bound = _median([r["simulated"] / r["controller_doStep_time"] for r in runs if r["controller_doStep_time"]])
        lines.append(f"- native plant, Python controller, {label}: real-time factor {rtf:.2f} (target >= "
                     f"{TARGETS['native_plant_real_time_factor']:g}; all-Python "
                     f"{_median([r['real_time_factor'] for r in python]):.2f}); the controller's doStep alone "
                     f"allows at most {bound:.2f}")
        lines.append(f"- native plant, {label}: the master's own time per step {master:.1f} us (target <= "
                     f"{TARGETS['native_plant_master_us']:g} us; all-Python "
                     f"{_median([r['master_us_per_step'] for r in python]):.1f} us)")
    return lines


def native_verdicts(records: list[dict], native_steps: Optional[dict]) -> list[str]:
    """All three FMUs native: the real-time factor of the whole cosim run process and of its loop,
    against all-Python in the same rounds; the C controller's doStep through fmpy."""
    lines = []
    for label in SCENARIOS:
        runs, python = completed(records, "native", label), completed(records, "ours", label)
        if not runs:
            continue
        process = _median([r["process_real_time_factor"] for r in runs])
        lines.append(f"- all native, {label}: real-time factor of the whole cosim run process {process:.2f} "
                     f"(target >= {TARGETS['native_process_real_time_factor']:g}, stretch "
                     f"{TARGETS['native_process_real_time_factor_stretch']:g}), of its loop "
                     f"{_median([r['real_time_factor'] for r in runs]):.2f}; all-Python "
                     f"{_median([r['process_real_time_factor'] for r in python]):.2f} and "
                     f"{_median([r['real_time_factor'] for r in python]):.2f}; the master's own time per step "
                     f"{_median([r['master_us_per_step'] for r in runs]):.1f} us")
    if native_steps:
        lines.append(f"- native controller doStep through fmpy: median {native_steps['median_us']:.1f} us, p90 "
                     f"{native_steps['p90_us']:.1f} us (target median <= {TARGETS['native_controller_median_us']:g} "
                     f"us); replayed torque command within {native_steps['max_torque_difference']:.2g} N.m of "
                     f"the recorded one")
    return lines


def verdicts(records: list[dict], steps: Optional[dict], long: Optional[dict]) -> list[str]:
    with_ctrl = completed(records, "ours", "with controller")
    lines = []
    parallel = completed(records, "parallel", "with controller")
    if parallel and with_ctrl:
        low = [f"{r['peak_creepage'][-1][1]:.2%}" for r in (with_ctrl[0], parallel[0])]
        lines.append(f"- real-time factor, with controller, the controller in its own process: "
                     f"{_median([r['real_time_factor'] for r in parallel]):.2f}; not the same result: its "
                     f"command reaches the motor one step later (peak |creepage| in the last friction phase "
                     f"{low[1]} against {low[0]} in one process)")
    if with_ctrl:
        rtf = _median([r["real_time_factor"] for r in with_ctrl])
        master = _median([r["master_share"] for r in with_ctrl])
        lines.append(f"- real-time factor, with controller: {rtf:.2f} (target >= {TARGETS['real_time_factor']:g})")
        lines.append(f"- master's own share of wall time, with controller: {master:.1%} "
                     f"(target <= {TARGETS['master_share']:.0%}); with get/set: "
                     f"{master + _median([r['exchange_share'] for r in with_ctrl]):.1%}")
    lines += native_plant_verdicts(records)
    for engine in ("libcosim", "cofmupy"):
        for label in SCENARIOS:
            cpu_ratio = ratios(records, engine, label, "cpu_time")
            if cpu_ratio:
                lines.append(f"- {engine} / this master, CPU time, {label}: {_median(cpu_ratio):.2f} (target >= 1)")
    if steps:
        lines.append(f"- controller doStep: median {steps['median_us']:.1f} us, mean {steps['mean_us']:.1f} us, "
                     f"p90 {steps['p90_us']:.1f} us over {steps['steps']} calls (target median <= "
                     f"{TARGETS['controller_median_us']:g} us); replayed torque command within "
                     f"{steps['max_torque_difference']:.2g} N.m of the recorded one")
    if long and with_ctrl:
        short = with_ctrl[0]["peak_rss_mib"]
        growth = long["peak_rss_mib"] / short - 1
        lines.append(f"- peak memory: {long['peak_rss_mib']:.0f} MiB for {long['simulated']:g} s against "
                     f"{short:.0f} MiB for the short run: {growth:+.1%} (target <= "
                     f"{TARGETS['long_run_memory_growth']:+.0%})")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, default=3.5, help="[s] simulated per run")
    parser.add_argument("--rounds", type=int, default=1, help="times every engine runs, in turn")
    parser.add_argument("--long-stop-time", type=float, default=60.0,
                        help="[s] of the long run for the memory check; 0 leaves it out")
    parser.add_argument("--engines", default=",".join(ENGINES), help=f"comma-separated, of {', '.join(ENGINES)}")
    parser.add_argument("--out", type=Path, default=PROJECT / "results" / "bench")
    args = parser.parse_args()
    engines = [e.strip() for e in args.engines.split(",") if e.strip()]
    unknown = [e for e in engines if e not in ENGINES]
    if unknown or "ours" not in engines:
        parser.error(f"--engines: expected 'ours' and any of {', '.join(ENGINES)}, got {args.engines!r}")
    from cosim.scenario.load import load_scenario

    from cosim.scenario.model import Overrides

    for scenario in SCENARIOS.values():
        load_scenario(scenario)  # builds the FMUs into fmus/ if missing or stale: no run times a build
        if "native-plant" in engines or "native" in engines:
            load_scenario(scenario, Overrides(native=True))  # and the native ones into fmus/native/
    fmu_dir = PROJECT / "fmus"
    started = time.perf_counter()
    records = run_rounds(engines, args.rounds, args.stop_time, fmu_dir, args.out)
    steps = controller_steps(records)
    native_steps = controller_steps(records, native=True) if "native" in engines else None
    long = long_run(args.long_stop_time, fmu_dir, args.out) if args.long_stop_time > 0 else None
    report = [f"# Benchmark, {time.strftime('%Y-%m-%d %H:%M')}", "",
              f"{args.stop_time:g} s simulated, {args.rounds} round(s), {os.cpu_count()} CPUs, "
              f"Python {platform.python_version()}, load average {os.getloadavg()[0]:.2f} at the end, "
              f"{time.perf_counter() - started:.0f} s in all", "",
              *ratio_table(records, engines), "", "Share of wall time, this master (Gauss-Seidel):", "",
              *share_table(records), "", *verdicts(records, steps, long), *native_verdicts(records, native_steps)]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "benchmark.json").write_text(json.dumps(
        {"records": records, "controller_steps": steps, "native_controller_steps": native_steps, "long_run": long,
         "stop_time": args.stop_time}, indent=1))
    (args.out / "benchmark.md").write_text("\n".join(report) + "\n")
    print("\n".join(report))


if __name__ == "__main__":
    main()
