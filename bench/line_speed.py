"""Benchmark: a 20 s line-speed run (scenarios/line-speed.yaml, docs/line-speed.md) with the Python
FMUs and with the native ones, in one invocation.

Each run is a whole ``cosim run`` process in a scratch copy of the project (so no run finds another's
results): its wall time and CPU time, and the loop's wall time from the run's metadata. The
builds alternate round by round; the table gives medians and the ratio of each to the Python
run of the same round (the machines are shared: ratios, not absolute times).

    python bench/line_speed.py [--rounds 1] [--stop-time 20] [--out results/bench]

writes ``line-speed.json`` and ``line-speed.md`` into --out and prints the table.
"""
from __future__ import annotations

import argparse
import json
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PROJECT = Path(__file__).resolve().parent.parent
BUILDS = {"python": [], "native": ["--native"]}


def run_once(root: Path, build: str, stop_time: float) -> dict:
    """One ``cosim run`` of the line-speed scenario in ``root`` with one build of the FMUs."""
    out = root / "results" / f"line-speed-{build}.csv"
    command = [sys.executable, "-m", "cosim.cli", "run", "--quiet", "--force", "--stop-time", str(stop_time),
               "--out", str(out), str(root / "scenarios" / "line-speed.yaml"), *BUILDS[build]]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    result = subprocess.run(command, capture_output=True, text=True, cwd=root)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if result.returncode != 0:
        raise SystemExit(f"line-speed run with the {build} FMUs failed: {result.stderr.strip()}")
    meta = json.loads(out.with_suffix(".meta.json").read_text())
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"build": build, "process_wall": wall, "process_cpu": cpu, "loop_wall": meta["run_wall_time"],
            "loop": meta["loop"], "simulated": meta["time_reached"]}


def _scratch_project(folder: Path) -> Path:
    """The scenarios and FMU sources in a scratch folder: each run builds there what it needs."""
    for name in ("scenarios", "pythonfmu_src", "native", "fmus"):
        if (PROJECT / name).exists():
            shutil.copytree(PROJECT / name, folder / name, ignore=shutil.ignore_patterns("__pycache__"))
    return folder


def table(records: list[dict]) -> str:
    rows = ["| FMUs | whole process [s] | CPU [s] | loop [s] | real-time factor (process) | "
            "process time / Python's |", "|---|---|---|---|---|---|"]
    python = {r["round"]: r for r in records if r["build"] == "python"}
    for build in BUILDS:
        mine = [r for r in records if r["build"] == build]
        wall = statistics.median(r["process_wall"] for r in mine)
        ratio = statistics.median(r["process_wall"] / python[r["round"]]["process_wall"] for r in mine)
        rows.append(f"| {build} | {wall:.2f} | {statistics.median(r['process_cpu'] for r in mine):.2f} | "
                    f"{statistics.median(r['loop_wall'] for r in mine):.2f} | "
                    f"{mine[0]['simulated'] / wall:.2f} | {ratio:.3f} |")
    return "\n".join(rows) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=1, help="times each build runs, in turn")
    parser.add_argument("--stop-time", type=float, default=20.0, help="[s] simulated per run")
    parser.add_argument("--out", type=Path, default=PROJECT / "results" / "bench")
    args = parser.parse_args()
    records = []
    with tempfile.TemporaryDirectory(prefix="bench-line-speed-") as scratch:
        root = _scratch_project(Path(scratch))
        for build in BUILDS:  # build every FMU once, outside the timed runs
            run_once(root, build, 0.01)
        for k in range(args.rounds):
            for build in BUILDS:
                records.append({"round": k, **run_once(root, build, args.stop_time)})
                print(f"round {k + 1}: {build} {records[-1]['process_wall']:.2f} s", file=sys.stderr)
    text = f"A {args.stop_time:g} s line-speed run, {args.rounds} round(s), medians:\n\n" + table(records)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "line-speed.json").write_text(json.dumps(records, indent=2))
    (args.out / "line-speed.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
