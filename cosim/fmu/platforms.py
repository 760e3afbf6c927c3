"""The binaries folder of this machine in an FMU: FMI 2.0's name (linux64, win64, darwin64) and FMI 3.0's
platform tuple (x86_64-linux, ...), and its shared libraries' extension; without importing fmpy."""
from __future__ import annotations

import platform
import sys


def platform_folder() -> tuple[str, str]:
    """The FMI 2.0 binaries folder of this machine and its libraries' extension (FMI 2.0, 2.3;
    as fmpy names them: an ARM machine's 64-bit folder too)."""
    bits = "64" if sys.maxsize > 2 ** 32 or platform.machine().lower() in {"aarch64", "arm64"} else "32"
    system, extension = (("win", ".dll") if sys.platform.startswith("win") else
                         ("darwin", ".dylib") if sys.platform.startswith("darwin") else ("linux", ".so"))
    return f"{system}{bits}", extension


def platform_tuple() -> str:
    """The FMI 3.0 binaries folder of this machine (FMI 3.0, 2.5.1.1: architecture-system, as fmpy's
    ``platform_tuple``), without importing fmpy."""
    machine = platform.machine().lower()
    architecture = {"amd64": "x86_64", "arm64": "aarch64"}.get(machine, machine)
    if architecture in {"i386", "i686"}:
        architecture = "x86"
    system = ("windows" if sys.platform.startswith("win") else
              "darwin" if sys.platform.startswith("darwin") else "linux")
    return f"{architecture}-{system}"
