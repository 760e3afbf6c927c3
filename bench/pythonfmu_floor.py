"""What a pythonfmu FMU costs per call when it does nothing: the floor under every step of ours.

Builds an empty pythonfmu FMU (8 Real inputs, 8 Real outputs, a ``do_step`` that
returns at once) and calls it through ``cosim.master.simulator`` as the master does:
``fmi2SetReal`` of the 8 inputs, ``fmi2DoStep``, ``fmi2GetReal`` of the 8 outputs,
timed call by call. Three FMUs exchanging at 1e-4 s pay this three times per step
before any physics, so it bounds the real-time factor that Python FMUs can reach.

    python bench/pythonfmu_floor.py [--calls 20000]
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EMPTY_FMU = '''
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class Empty(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        for k in range(8):
            setattr(self, f"u{k}", 0.0)
            setattr(self, f"y{k}", 0.0)
            self.register_variable(Real(f"u{k}", causality=Fmi2Causality.input))
            self.register_variable(Real(f"y{k}", causality=Fmi2Causality.output))

    def do_step(self, current_time, step_size):
        return True
'''


def build(folder: Path) -> Path:
    source = folder / "Empty.py"
    source.write_text(EMPTY_FMU)
    subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(source), "-d", str(folder),
                    "--no-external-tool"], check=True, capture_output=True)
    return folder / "Empty.fmu"


def floor(calls: int) -> dict:
    """Median [us] of set (8 reals), doStep and get (8 reals) of the empty FMU."""
    from fmpy import extract, read_model_description

    from cosim.master.simulator import Simulator

    with tempfile.TemporaryDirectory(prefix="cosim-floor-") as scratch:
        fmu = build(Path(scratch))
        sim = Simulator("empty", read_model_description(str(fmu)), extract(str(fmu), f"{scratch}/unzipped"))
        try:
            sim.setup(0.0)
            sim.exit_initialization()
            writer = sim.batch([f"u{k}" for k in range(8)], getter=False)
            reader = sim.batch([f"y{k}" for k in range(8)], getter=True)
            values, clock = [1.0] * 8, time.perf_counter
            times = {"set": [], "doStep": [], "get": []}
            for k in range(calls):
                t0 = clock()
                writer.write(values)
                t1 = clock()
                sim.step(k * 1e-4, 1e-4)
                t2 = clock()
                reader.read()
                t3 = clock()
                times["set"].append(t1 - t0), times["doStep"].append(t2 - t1), times["get"].append(t3 - t2)
        finally:
            sim.close()
    return {name: statistics.median(v) * 1e6 for name, v in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--calls", type=int, default=20000)
    args = parser.parse_args()
    medians = floor(args.calls)
    per_fmu = sum(medians.values())
    print("empty pythonfmu FMU, median per call: " + ", ".join(f"{k} {v:.1f} us" for k, v in medians.items()))
    print(f"per FMU and step {per_fmu:.1f} us; three FMUs at 1e-4 s: {3 * per_fmu / 100:.1%} of real time "
          f"before any physics")


if __name__ == "__main__":
    main()
