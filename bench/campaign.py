"""Benchmark of the robustness campaign's wall time against one all-native paper run, timed in the
same command (issue 25's targets, on the 2-core machine: the 29-row matrix, 87 runs with the
oracle, within 2 minutes with --workers 2; the 200-case envelope, 600 runs, within 10 minutes).

Not a test (a wall-clock ratio depends on the machine and on what else runs on it). First the
baseline: ``cosim run scenarios/paper-with-controller.yaml --native`` (the whole process, as a
user types it), then each campaign from scratch into a scratch folder, then the baseline again;
printed: each wall time, its ratio to the mean baseline, the target's ratio (the target over the
baseline), and the load average before each, since other work on the machine lengthens them.
The FMUs are built (or found up to date) first, so no time includes a build.

    python bench/campaign.py [--workers 2] [--envelope]   # the envelope: about 10 minutes more
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PROJECT = Path(__file__).resolve().parent.parent
MATRIX, ENVELOPE = PROJECT / "scenarios" / "robustness.yaml", PROJECT / "scenarios" / "robustness-envelope.yaml"
TARGETS = {MATRIX: 120.0, ENVELOPE: 600.0}  # [s] on 2 cores with --workers 2


def cosim(*args: str) -> float:
    """Wall time [s] of one cosim command (its exit code 1, a criterion failed, is not an error)."""
    started = time.perf_counter()
    result = subprocess.run([sys.executable, "-m", "cosim.cli", *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True)
    if result.returncode not in (0, 1):
        sys.exit(f"cosim {' '.join(args)} failed: {result.stderr.strip()}")
    return time.perf_counter() - started


def baseline(folder: Path) -> float:
    return cosim("run", str(PROJECT / "scenarios" / "paper-with-controller.yaml"), "--native", "--quiet",
                 "--out", str(folder / "paper.csv"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--envelope", action="store_true", help="also the 200-case envelope")
    args = parser.parse_args()
    cosim("build")
    cosim("build", "--native")
    campaigns = [MATRIX, *([ENVELOPE] if args.envelope else [])]
    with tempfile.TemporaryDirectory(prefix="cosim-bench-campaign-") as scratch:
        folder = Path(scratch)
        before = baseline(folder)
        times = {}
        for campaign in campaigns:
            load = os.getloadavg()[0]
            times[campaign] = cosim("sweep", str(campaign), "--workers", str(args.workers), "--out",
                                    str(folder / campaign.stem), "--quiet"), load
        after = baseline(folder)
    base = (before + after) / 2
    print(f"baseline: one all-native paper run, whole process: {before:.2f} s before, {after:.2f} s after")
    for campaign, (wall, load) in times.items():
        target = TARGETS[campaign]
        print(f"{campaign.name}: {wall:.1f} s = {wall / base:.0f} x the baseline (target {target:.0f} s = "
              f"{target / base:.0f} x; {'met' if wall <= target else 'NOT met'}; load average before {load:.1f})")


if __name__ == "__main__":
    main()
