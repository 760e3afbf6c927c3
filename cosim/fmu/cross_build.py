"""The native FMUs' binaries for other platforms, from this one: the Zig toolchain (``ziglang`` on
PyPI, the optional extra ``pip install ".[cross]"``) compiles the same C sources, with the same
flags, for Linux x86-64 against glibc 2.17, Windows x86-64, macOS x86-64 and arm64, and ARM64
Linux (docs/third-party.md, "Platforms and FMI versions"). Without it the build makes the host's
binary only, with the host's compiler and glibc, and says so in one line.

Each platform's binary goes into the folder FMI names it: FMI 2.0 ``win64`` and ``darwin64`` (one
universal Mach-O holding both macOS architectures, as FMI 2.0 has one folder for both); ARM64
Linux, which FMI 2.0 does not name, in FMI 3.0's ``aarch64-linux``; FMI 3.0 ``x86_64-windows``,
``x86_64-darwin``, ``aarch64-darwin`` and ``aarch64-linux``. The Linux ones are built against
glibc 2.17, so they load on any Linux of the last ten years.
"""
from __future__ import annotations

import importlib.util
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

from cosim.errors import RunError

#: Zig's targets: macOS 10.15 / 11.0 (arm64's first) and glibc 2.17 as the oldest that load them
LINUX_X86, WINDOWS, MACOS_X86, MACOS_ARM, LINUX_ARM = (
    "x86_64-linux-gnu.2.17", "x86_64-windows-gnu", "x86_64-macos.10.15", "aarch64-macos.11.0", "aarch64-linux-gnu.2.17")
#: FMI version -> {binaries folder: (Zig targets, library suffix)}; more than one target: a universal binary.
#: The x86-64 Linux one replaces the host compiler's (built first: the warnings check) by one for glibc 2.17.
TARGETS = {
    2: {"linux64": ((LINUX_X86,), "so"), "win64": ((WINDOWS,), "dll"), "darwin64": ((MACOS_X86, MACOS_ARM), "dylib"),
        "aarch64-linux": ((LINUX_ARM,), "so")},
    3: {"x86_64-linux": ((LINUX_X86,), "so"), "x86_64-windows": ((WINDOWS,), "dll"),
        "x86_64-darwin": ((MACOS_X86,), "dylib"), "aarch64-darwin": ((MACOS_ARM,), "dylib"),
        "aarch64-linux": ((LINUX_ARM,), "so")},
}
NOTE = ("cosim build: the cross toolchain is not installed, so the native FMUs hold this platform's binary only, "
        "for this glibc (for Windows, macOS, ARM64 Linux and glibc 2.17 too: pip install \".[cross]\")")


def zig() -> list[str] | None:
    """The command that runs the Zig toolchain, or None when the extra is not installed."""
    if importlib.util.find_spec("ziglang") is None:
        return None
    return [sys.executable, "-m", "ziglang"]


def cross_note() -> str | None:
    """The line ``cosim build --native`` says when it could not build for the other platforms."""
    return None if zig() else NOTE


def cross_binaries(name: str, fmi_version: int) -> list[str]:
    """The archive paths of the cross-built binaries an FMU of the model has."""
    return [f"binaries/{folder}/{name}.{suffix}" for folder, (_, suffix) in TARGETS[fmi_version].items()]


def cross_compile(flags: tuple, sources: Path, c_files: list[str], headers: Path, binaries: Path, name: str,
                  fmi_version: int) -> None:
    """Every platform's binary of one model into ``binaries/<platform>/``; RunError with Zig's output."""
    command = zig()
    for folder, (targets, suffix) in TARGETS[fmi_version].items():
        slices = []
        with tempfile.TemporaryDirectory(prefix="cosim-cross-") as tmp:
            for target in targets:
                library = Path(tmp) / target / f"{name}.{suffix}"  # zig leaves .lib and .pdb beside a DLL
                library.parent.mkdir()
                _zig_cc(command, target, flags, sources, c_files, headers, library)
                slices.append(library.read_bytes())
            (binaries / folder).mkdir(parents=True, exist_ok=True)
            (binaries / folder / f"{name}.{suffix}").write_bytes(slices[0] if len(slices) == 1 else universal(slices))


def _zig_cc(command, target, flags, sources, c_files, headers, library) -> None:
    flags = [f for f in flags if f != "-fPIC" or "windows" not in target]  # every Windows DLL is relocatable
    args = [*command, "cc", "-target", target, *flags, "-s", f"-I{sources}", f"-I{headers}",
            *(str(sources / f) for f in c_files), "-o", str(library)]
    if "windows" not in target:
        args.append("-lm")
    if "macos" in target:  # the library's own name, not the temporary folder it was linked in
        args.append(f"-Wl,-install_name,@rpath/{library.name}")
    result = subprocess.run(args, capture_output=True, text=True)
    if result.returncode != 0 or result.stderr.strip():
        raise RunError(f"cross-compiling {library.name} for {target} failed or warned ({' '.join(args)}):\n"
                       f"{result.stderr.strip()}")


# ---- a universal (fat) Mach-O: what lipo -create writes ------------------------------------------
_FAT_MAGIC = 0xCAFEBABE
_ALIGN = 14  # 2**14: the page size of arm64 macOS, and a multiple of x86-64's


def universal(slices: list[bytes]) -> bytes:
    """One fat Mach-O file holding the thin Mach-O ``slices`` (its header big-endian, each slice
    page-aligned, as in Apple's <mach-o/fat.h>)."""
    header = struct.pack(">II", _FAT_MAGIC, len(slices))
    offset = _aligned(len(header) + 20 * len(slices))
    entries, body = b"", b""
    for data in slices:
        if data[:4] != b"\xcf\xfa\xed\xfe":  # MH_MAGIC_64, little-endian
            raise RunError("a universal binary takes 64-bit Mach-O files only")
        cputype, cpusubtype = struct.unpack("<ii", data[4:12])  # the thin file's own, little-endian
        entries += struct.pack(">iiIII", cputype, cpusubtype, offset, len(data), _ALIGN)
        padding = offset - len(header) - 20 * len(slices) - len(body)
        body += b"\0" * padding + data
        offset = _aligned(offset + len(data))
    return header + entries + body


def _aligned(n: int) -> int:
    return (n + (1 << _ALIGN) - 1) & ~((1 << _ALIGN) - 1)
