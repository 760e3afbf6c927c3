"""The project's elementary functions give the same bits on every platform: tests/c_host/elementary_host.c
with native/traction_physics/elementary.c, built by gcc for this machine, by the cross toolchain for
ARM64 Linux (run under qemu-aarch64) and for Windows (run under wine), writes the same bytes for
exp, log, sin, cos, atan and square of 300,000 arguments of every size and of any bits, and so do
gcc and clang without -ffp-contract=off for a CPU with fused multiply-add. (The C
libraries' own functions differ between these platforms in 3 to 14 % of arguments:
docs/native.md, "Our own elementary functions".)"""
import platform
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from cosim.fmu import cross_build
from cosim.fmu.c_flags import CFLAGS
from cosim.fmu.native_build import native_source_dir
from scenario_util import PROJECT
from test_native_cross import ARM64_ROOT, wine
from test_native_cross_loop import _compile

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
    """test_native_cross_loop's _compile (no warning allowed), and the program it wrote."""
    _compile(command, output)
    return output


@pytest.fixture(scope="module")
def here(arguments):
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    host = _build(["gcc", *FLAGS, "-lm"], arguments.parent / "elementary_host")
    outputs = _outputs([str(host)], arguments)
    assert len(outputs) == 6 * 8 * 300000
    return outputs


#: builds as a host might make them from the FMU's sources: no -ffp-contract=off, for a CPU with
#: fused multiply-add; unfused.h's pragma keeps a*b + c unfused (gcc's GNU modes and clang fuse
#: by default)
HOST_BUILDS = {"gcc -std=gnu99 -march=haswell": ["gcc", "-std=gnu99", "-O2", "-march=haswell"],
               "zig cc (clang) -mcpu=x86_64_v3": ["zig", "cc", "-O2", "-mcpu=x86_64_v3"]}


def _cpu_has_fma_and_avx2() -> bool:
    try:
        flags = Path("/proc/cpuinfo").read_text().split()
    except OSError:
        return False
    return platform.machine() == "x86_64" and "fma" in flags and "avx2" in flags


@pytest.mark.parametrize("build", HOST_BUILDS)
def test_a_build_without_the_flags_on_a_cpu_with_fma_gives_the_same_bits(arguments, here, build):
    if not _cpu_has_fma_and_avx2():
        pytest.skip("needs an x86-64 CPU with FMA and AVX2 (Haswell or later) to run its build")
    command = HOST_BUILDS[build]
    if command[0] == "zig":
        if cross_build.zig() is None:
            pytest.skip("needs the cross toolchain: pip install '.[cross]'")
        command = [*cross_build.zig(), *command[1:]]
    flags = ["-Wall", "-Wextra", "-Werror", f"-I{native_source_dir()}", *FLAGS[-2:]]
    host = _build([*command, *flags, "-lm"], arguments.parent / f"elementary_host_{list(HOST_BUILDS).index(build)}")
    assert _outputs([str(host)], arguments) == here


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
