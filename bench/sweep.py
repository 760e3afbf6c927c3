"""Benchmark of cosim sweep: the example sweep serially and with 2 workers, in one invocation.

Not a test (a wall-clock ratio depends on the machine and on what else runs on it).
The target (issue 9): on 2 cores, 2 workers take at most 0.65 of the serial wall
time for scenarios/sweep-mu0.yaml. Both sweeps write into scratch folders; the
FMUs are built (or found up to date) first, so neither time includes a build.
Also printed: the CPU time of each sweep's processes (about equal: the same
work) and the load average before each, since other processes on the machine
lengthen wall times.

    python bench/sweep.py [--sweep scenarios/sweep-mu0.yaml] [--workers 2]
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PROJECT = Path(__file__).resolve().parent.parent
TARGET = 0.65


def cosim(*args: str) -> None:
    subprocess.run([sys.executable, "-m", "cosim.cli", *args], check=True, stdout=subprocess.DEVNULL)


def children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed_sweep(sweep: Path, workers: int, out: Path) -> tuple[float, float]:
    """(wall time, CPU time of all its processes) of one sweep run from scratch [s]."""
    cpu, started = children_cpu(), time.perf_counter()
    cosim("sweep", str(sweep), "--workers", str(workers), "--out", str(out), "--quiet")
    return time.perf_counter() - started, children_cpu() - cpu


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sweep", type=Path, default=PROJECT / "scenarios" / "sweep-mu0.yaml")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    from cosim.sweep.sweep_file import load_sweep

    load_sweep(args.sweep)  # builds the FMUs if they are missing or out of date; writes nothing else
    with tempfile.TemporaryDirectory(prefix="cosim-bench-sweep-") as scratch:
        times = {}
        for workers in (1, args.workers):
            load = os.getloadavg()[0]
            times[workers] = timed_sweep(args.sweep, workers, Path(scratch) / f"workers-{workers}")
            print(f"{workers} worker{'s' if workers > 1 else ' '}: wall {times[workers][0]:6.1f} s, "
                  f"CPU {times[workers][1]:6.1f} s (load average before: {load:.2f})")
    ratio = times[args.workers][0] / times[1][0]
    verdict = "meets" if ratio <= TARGET else "misses"
    print(f"ratio {args.workers} workers / serial: {ratio:.2f} ({verdict} the target {TARGET}; "
          f"{os.cpu_count()} CPUs)")


if __name__ == "__main__":
    main()
