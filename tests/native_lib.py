"""Compile some of the C physics (native/traction_physics) with a test's own wrapper into a
shared library for ctypes: the function-by-function back-to-back tests of the C twins
against the Python modules use it."""
from __future__ import annotations

import ctypes
import shutil
import subprocess
from pathlib import Path

import pytest

from cosim.build.native_build import CFLAGS, native_source_dir


def compile_physics(folder: Path, modules: tuple[str, ...], wrapper: str, name: str = "physics") -> ctypes.CDLL:
    """``wrapper`` (C source; may include "traction_physics/<module>.h") compiled with the given
    physics modules, with the flags of the FMU build, warnings as errors; skips without gcc."""
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    source = native_source_dir()
    (folder / f"{name}_wrapper.c").write_text(wrapper)
    library = folder / f"{name}.so"
    files = [str(source / "traction_physics" / f"{m}.c") for m in modules]
    flags = [f for f in CFLAGS if f != "-fvisibility=hidden"]
    subprocess.run(["gcc", *flags, "-Werror", f"-I{source}", str(folder / f"{name}_wrapper.c"), *files,
                    "-o", str(library), "-lm"], check=True)
    return ctypes.CDLL(str(library))
