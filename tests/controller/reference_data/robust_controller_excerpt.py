"""Regenerate robust-controller-inputs.csv.gz, the recorded controller inputs that
tests/controller/test_native_robust_controller.py feeds to the Python and the C robust controller.

    cosim run scenarios/paper-with-controller.yaml
    python tests/controller/reference_data/robust_controller_excerpt.py

The excerpt is the re-adhesion controller's own inputs (omega_ref, omega_motor, i_a..c,
u_a..c, the ``controller.`` columns; every sample of 1e-4 s) from 2.47 s to 3.03 s of
that run, at full precision: a quiet spell on the low-adhesion rail (mu0 = 0.06 from
2.2 s), the speed step at 2.5 s with its slip episode (creepage to 5 %, the creepage
feedback, the window refit of the friction) and the recovery, the quiet spell after it,
and the step down at 3.0 s (the first manoeuvre's inertia learnt, a braking slip).
"""
from __future__ import annotations

from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
PROJECT = HERE.parents[2]
COLUMNS = ["omega_ref", "omega_motor", "i_a", "i_b", "i_c", "u_a", "u_b", "u_c"]
START, STOP = 2.47, 3.03


def main() -> None:
    frame = pd.read_csv(PROJECT / "results" / "paper-with-controller.csv")
    rows = frame[(frame["time"] >= START - 1e-9) & (frame["time"] < STOP - 1e-9)]
    out = rows[["time", *(f"controller.{c}" for c in COLUMNS)]]
    out.columns = ["time", *COLUMNS]
    out.to_csv(HERE / "robust-controller-inputs.csv.gz", index=False)  # floats by repr: exact
    print(f"wrote {len(out)} samples to {HERE / 'robust-controller-inputs.csv.gz'}")


if __name__ == "__main__":
    main()
