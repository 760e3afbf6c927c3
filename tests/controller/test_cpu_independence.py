"""The Python reference gives the same bits whatever the CPU: its physics calls no elementary
function of the C library (traction_physics/elementary.py), so x86-64 glibc's variants for a CPU
without fused multiply-add, which round cos, sin, exp and pow otherwise in the last bit, change
nothing. A run with noisy sensors (the sensors' gauss() on the same functions) twice, once with
those variants forced, gives the same CSV to the byte."""
import os
import platform
import subprocess
import sys

import pytest

from scenario_util import PROJECT

NO_FMA = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}


@pytest.mark.skipif(platform.machine() != "x86_64" or platform.libc_ver()[0] != "glibc",
                    reason="glibc's FMA variants are x86-64 glibc's")
def test_the_python_fmus_give_the_same_bytes_with_glibcs_variants_for_a_cpu_without_fma(tmp_path):
    runs = {}
    for name, extra in (("here", {}), ("no-fma", NO_FMA)):
        out = tmp_path / f"{name}.csv"
        done = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(PROJECT / "scenarios" / "paper-with-controller.yaml"),
                               "--stop-time", "0.25", "--set", "controller.noise_speed=0.01", "--set",
                               "controller.noise_current=0.5", "--out", str(out), "--quiet"],
                              capture_output=True, text=True, cwd=tmp_path, env={**os.environ, **extra}, timeout=600)
        assert done.returncode == 0, done.stderr
        runs[name] = out.read_bytes()
    assert runs["here"] == runs["no-fma"] and len(runs["here"].splitlines()) > 2000
