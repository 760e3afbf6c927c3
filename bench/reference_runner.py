"""The monolithic reference (``cosim.reference``) as a benchmark engine.

The paper's closed loop of motor, field-oriented control, rig and speed loop as one
system, integrated by LSODA at rtol 1e-9 (the ground truth of the convergence tests),
with the discrete controllers held between their samples. It has no estimator, so it
is the counterpart of ``paper-without-controller`` (re-adhesion off, where the
controller FMU's EKF still runs but does not act). ``run`` returns the record of
``engines.result`` for the loop alone, like the other runners.

    python bench/reference_runner.py --stop-time T --out DIR [--log] [--rtol R]
"""
from __future__ import annotations

import argparse
import json
import resource
from pathlib import Path

from engines import Stopwatch, package_versions, result


def run(stop_time: float, work_dir: Path, log: bool = False, rtol: float = 1e-9) -> dict:
    from cosim.analysis.csvio import write_csv_atomically
    from cosim.reference import ReferenceSetup, simulate_closed_loop

    setup = ReferenceSetup(t_stop=stop_time, rtol=rtol, atol=rtol / 10)
    watch = Stopwatch()
    frame = simulate_closed_loop(setup)
    wall, cpu = watch.lap()
    csv = None
    if log:
        csv = Path(work_dir) / "reference.csv"
        csv.parent.mkdir(parents=True, exist_ok=True)
        write_csv_atomically(frame, csv)
    return result("reference", wall, cpu, 0.0, stop_time, csv,
                  package_versions("readhesion-cosim", "numpy", "scipy"),
                  algorithm=f"{setup.method}, rtol {rtol:g}", step=setup.foc.sample_time,
                  peak_rss_mib=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--stop-time", type=float, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--log", action="store_true")
    parser.add_argument("--rtol", type=float, default=1e-9)
    args = parser.parse_args()
    print(json.dumps(run(args.stop_time, args.out, args.log, args.rtol)))


if __name__ == "__main__":
    main()
