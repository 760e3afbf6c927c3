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


#: C constructors of the parameter structs from arrays of doubles in the dataclasses' field order,
#: for the wrappers of the back-to-back tests (parameters.h)
PARAMETERS_OF = r"""
static MachineParams machine_of(const double* v) {
    MachineParams p = {v[0], v[1], v[2], v[3], v[4], (int)v[5]};
    return p;
}
static RigParams rig_of(const double* v) {
    RigParams p = {v[0], v[1], v[2], v[3], v[4], v[5], v[6]};
    return p;
}
static ContactParams contact_of(const double* v) {
    ContactParams p = {v[0], v[1], v[2], v[3], v[4]};
    return p;
}
"""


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
