"""The project's elementary functions give the same bits on every platform: tests/c_host/elementary_host.c
with native/traction_physics/elementary.c, built by gcc for this machine, by the cross toolchain for
ARM64 Linux (run under qemu-aarch64) and for Windows (run under wine), writes the same bytes for
exp, log, sin, cos, atan and square of 300,000 arguments of every size and of any bits. (The C
libraries' own functions differ between these platforms in 3 to 14 % of arguments:
docs/native.md, "Our own elementary functions".)"""
import shutil
import subprocess

import numpy as np
import pytest

from cosim.fmu import cross_build
from cosim.fmu.c_flags import CFLAGS
from cosim.fmu.native_build import native_source_dir
from scenario_util import PROJECT
from test_native_cross import ARM64_ROOT, wine

FLAGS = [f for f in CFLAGS if f not in ("-shared", "-fPIC", "-fvisibility=hidden")] + [
    "-Werror", f"-I{native_source_dir()}", str(PROJECT / "tests" / "c_host" / "elementary_host.c"),
    str(native_source_dir() / "traction_physics" / "elementary.c")]


@pytest.fixture(scope="module")
def arguments(tmp_path_factory):
    rng = np.random.default_rng(2612)
    xs = np.concatenate([rng.uniform(-7.0, 7.0, 120000), rng.uniform(-800.0, 800.0, 60000),
                         np.exp(rng.uniform(-740.0, 700.0, 60000)), rng.uniform(-1.7e6, 1.7e6, 30000),
                         rng.integers(0, 2**64, 30000, dtype=np.uint64).view(np.float64)])
    path = tmp_path_factory.mktemp("elementary") / "in.bin"
    xs.astype("<f8").tofile(path)
    return path


def _outputs(command, arguments, env=None) -> bytes:
    out = arguments.parent / f"out-{len(list(arguments.parent.glob('out-*')))}.bin"
    result = subprocess.run([*command, str(arguments), str(out)], capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    return out.read_bytes()


def _build(command, output):
    result = subprocess.run([str(c) for c in command] + ["-o", str(output)], capture_output=True, text=True)
    assert result.returncode == 0 and not result.stderr.strip(), result.stderr  # and no warning
    return output


@pytest.fixture(scope="module")
def here(arguments):
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    host = _build(["gcc", *FLAGS, "-lm"], arguments.parent / "elementary_host")
    outputs = _outputs([str(host)], arguments)
    assert len(outputs) == 6 * 8 * 300000
    return outputs


def test_arm64_under_qemu_gives_this_machines_bits(arguments, here):
    if cross_build.zig() is None or shutil.which("qemu-aarch64") is None or not ARM64_ROOT.is_dir():
        pytest.skip("needs the cross toolchain, qemu-user and libc6-arm64-cross (README: cross builds)")
    host = _build([*cross_build.zig(), "cc", "-target", cross_build.LINUX_ARM, *FLAGS, "-lm"],
                  arguments.parent / "elementary_host_arm64")
    assert _outputs(["qemu-aarch64", "-L", str(ARM64_ROOT), str(host)], arguments) == here


def test_windows_under_wine_gives_this_machines_bits(arguments, here, tmp_path):
    if cross_build.zig() is None:
        pytest.skip("needs the cross toolchain: pip install '.[cross]'")
    command, env = wine(tmp_path)
    host = _build([*cross_build.zig(), "cc", "-target", cross_build.WINDOWS, *FLAGS],
                  arguments.parent / "elementary_host.exe")
    assert _outputs([command, str(host)], arguments, env) == here
