"""What the Python reference pays for computing its own elementary functions
(traction_physics/elementary.py; docs/native.md): each function's cost a call against the C
library's (math.exp, cmath.sqrt, random.Random.gauss, x ** 2), in the same process, on the
arguments of the physics' size, medians of interleaved rounds.

    python bench/elementary_cost.py [--rounds 7] [--calls 20000]

prints, for each function, microseconds a call for both and their ratio.
"""
from __future__ import annotations

import argparse
import cmath
import math
import random
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "pythonfmu_src"))

from traction_physics import elementary  # noqa: E402
from traction_physics.sensor_noise import SensorNoise  # noqa: E402


def cases(calls: int):
    """(name, ours, the C library's, arguments): the physics' sizes (angles wrapped to pi,
    exponents of a decay, logs of creepages, the machine's complex eigenvalues times a step)."""
    rng = random.Random(1)
    angle = [rng.uniform(-math.pi, math.pi) for _ in range(calls)]
    decay = [rng.uniform(-5.0, 0.0) for _ in range(calls)]
    positive = [math.exp(rng.uniform(-12.0, 12.0)) for _ in range(calls)]
    slope = [rng.uniform(-50.0, 50.0) for _ in range(calls)]
    step = [complex(rng.uniform(-0.5, 0.0), rng.uniform(-0.3, 0.3)) for _ in range(calls)]
    ours_noise, their_noise = SensorNoise(3), random.Random(3)
    return [("exp", elementary.exp, math.exp, decay), ("log", elementary.log, math.log, positive),
            ("sin", elementary.sin, math.sin, angle), ("cos", elementary.cos, math.cos, angle),
            ("cos_sin", elementary.cos_sin, lambda x: (math.cos(x), math.sin(x)), angle),
            ("atan", elementary.atan, math.atan, slope), ("complex exp", elementary.complex_exp, cmath.exp, step),
            ("complex sqrt", elementary.complex_sqrt, cmath.sqrt, step),
            ("square", elementary.square, lambda x: x ** 2, slope),
            ("gauss", lambda _: ours_noise.gauss(0.0, 1.0), lambda _: their_noise.gauss(0.0, 1.0), slope)]


def per_call(function, arguments) -> float:
    start = time.perf_counter()
    for x in arguments:
        function(x)
    return (time.perf_counter() - start) / len(arguments)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--calls", type=int, default=20000)
    args = parser.parse_args(argv)
    print(f"{'function':14} {'ours [us]':>10} {'C library [us]':>15} {'ratio':>7}")
    for name, ours, theirs, arguments in cases(args.calls):
        times = {"ours": [], "theirs": []}
        for _ in range(args.rounds):  # interleaved: the machine is shared
            times["ours"].append(per_call(ours, arguments))
            times["theirs"].append(per_call(theirs, arguments))
        a, b = statistics.median(times["ours"]), statistics.median(times["theirs"])
        print(f"{name:14} {a * 1e6:10.3f} {b * 1e6:15.3f} {a / b:7.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
