"""A 60 s simulated run, 600,000 steps at 1e-4 s: memory stays flat and the CSV is exact.

The rig alone, driven by a +-20 N.m square wave of torque (period 2 s) on dry rail, so the
run is cheap yet long: the native rig where a C compiler is found (the run then measures the
master, about 10 s), the Python one otherwise (about 30 s). Its CSV is checked row by row: the time
column is the output grid exactly, and the rig's angular momentum referred to the
motor shaft, L = J_eqv omega_motor + (R_wheel / (i R_roller)) J_roller omega_roller,
grows by exactly the torque impulse the CSV records, L_k - L_0 = h sum_{j<=k} T_e_j
(eq. 2-1 plus eq. 2-3 eliminate the creep force; the rig integrates the momentum
exactly, docs/numerics.md). A lost, duplicated or misplaced row breaks that sum.
"""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from traction_physics.parameters import RigParams

STOP, STEP = 60.0, 1e-4


def resident_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads the memory use from /proc")
def _cheapest_rig(request, built_fmus) -> Path:
    """The native RollerRig if it can be built here (the same model, proven equal in
    test_native.py), else the Python one."""
    try:
        return request.getfixturevalue("native_fmus")["RollerRig"]
    except pytest.skip.Exception:
        return built_fmus["RollerRig"]


def test_a_60_s_run_of_600000_steps_has_flat_memory_and_an_exact_csv(built_fmus, tmp_path, request):
    torque = [[float(t), 20.0 if t % 2 == 0 else -20.0] for t in range(int(STOP))]
    scenario = tmp_path / "long.yaml"
    scenario.write_text(yaml.safe_dump({
        "name": "long-run", "stop_time": STOP,
        "fmus": {"rig": {"path": str(_cheapest_rig(request, built_fmus)), "step": STEP}},
        "inputs": {"rig.T_e": {"steps": torque}, "rig.mu0": 0.3, "rig.T_e_mean": 0.0,
                   "rig.T_e_start": 0.0, "rig.k_A": 1.0, "rig.k_S": 0.4, "rig.A": 0.4, "rig.B": 0.6},
        "output": {"csv": "long.csv", "interval": STEP,
                   "variables": ["rig.T_e", "rig.omega_motor", "rig.omega_roller"]}}))
    process = subprocess.Popen([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(scenario)],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    samples = []  # (seconds since start, resident KiB, bytes of CSV written so far)
    started = time.monotonic()
    part = tmp_path / "long.csv.part"
    try:
        while process.poll() is None:
            written = part.stat().st_size if part.exists() else 0
            samples.append((time.monotonic() - started, resident_kib(process.pid), written))
            time.sleep(0.02)  # (the run takes a few seconds: the compiled loop)
    finally:
        process.kill()
    _, stderr = process.communicate()
    assert process.returncode == 0, stderr
    assert stderr == ""

    # memory: from a fifth of the CSV written to the end of the run, the process grows by less than
    # 20 MiB, where holding the rows would take over 40 MiB (600,000 x 4 floats, as Python floats);
    # (start-up, imports and loading, are before the first row)
    total = max(size for _, _, size in samples)
    running = [kib for _, kib, size in samples if 0.2 * total <= size and kib > 0]
    assert len(running) >= 10
    assert max(running) - running[0] < 20 * 1024

    frame = pd.read_csv(tmp_path / "long.csv")
    assert len(frame) == 600_001
    assert np.array_equal(frame["time"].to_numpy(), np.round(np.arange(600_001) * STEP, 4))
    rig = RigParams()
    momentum = (rig.J_eqv * frame["rig.omega_motor"]
                + rig.R_wheel / (rig.gear_ratio * rig.R_roller) * rig.J_roller * frame["rig.omega_roller"])
    impulse = STEP * np.concatenate([[0.0], np.cumsum(frame["rig.T_e"].to_numpy()[1:])])
    # 1e-9 N.m.s against a swing of 20 N.m.s: rounding of 600,000 additions, far below one
    # step's impulse (2e-3 N.m.s) that a lost or shifted row would leave
    assert np.max(np.abs(momentum - momentum[0] - impulse)) < 1e-9
    assert np.ptp(impulse) == pytest.approx(20.0, rel=1e-3)
