"""Regenerate the reference results the regression test compares fresh runs against.

    python tests/controller/reference_data/regenerate.py

Each reference is a scenario's result, decimated to ``interval`` and rounded to 7
significant digits so that it stays small under version control. Rerun this only when
a change of behaviour is intended, and say so in the commit.
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pandas as pd

HERE = Path(__file__).resolve().parent
PROJECT = HERE.parents[2]
COLUMNS = ["rig.omega_motor", "rig.omega_roller", "rig.creepage", "rig.creep_force", "motor.T_e",
           "controller.T_e_ref", "controller.creepage_est", "controller.creep_force_est",
           "controller.mu0_est"]
#: reference file -> (scenario, decimation interval [s])
REFERENCES = {
    "plant-step.csv": ("plant-step.yaml", 1e-4),
    "paper-without-controller.csv": ("paper-without-controller.yaml", 2e-3),
    "paper-with-controller.csv": ("paper-with-controller.yaml", 2e-3),
    "paper-method.csv": ("paper-method.yaml", 2e-3),
}


def decimate(frame: pd.DataFrame, interval: float) -> pd.DataFrame:
    step = max(1, round(interval / (frame["time"].iloc[1] - frame["time"].iloc[0])))
    return frame.iloc[::step][["time", *[c for c in COLUMNS if c in frame]]].reset_index(drop=True)


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        shutil.copytree(PROJECT / "scenarios", Path(tmp) / "scenarios")
        for name, (scenario, interval) in REFERENCES.items():
            out = Path(tmp) / name
            subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", "--out", str(out),
                            str(Path(tmp) / "scenarios" / scenario)], check=True)
            decimate(pd.read_csv(out), interval).to_csv(HERE / name, index=False, float_format="%.7g")
            print(f"wrote {HERE / name}")


if __name__ == "__main__":
    main()
