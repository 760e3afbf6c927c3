"""The native (C) code's test helpers, for every folder of tests that builds or runs it: some of
the C physics (native/traction_physics) compiled with a test's own wrapper into a shared library
for ctypes (the function-by-function back-to-back tests of the C twins against the Python
modules), the C parameter structs filled by name, the tests' C hosts (tests/c_host) built and run
with nothing of Python in their environment or under the sanitizers, and the worst difference of
two result tables (the FMU-level back-to-back tests)."""
from __future__ import annotations

import ctypes
import re
import shutil
import subprocess
from dataclasses import fields
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cosim.errors import InputError
from cosim.fmu.native_build import CFLAGS, native_source_dir
from traction_physics.parameters import (ContactParams, FieldWeakeningParams, FocParams, LoadParams, MachineParams,
                                         PolachCondition, RigParams, SpeedLoopParams)


#: The parameter structs the back-to-back tests' wrappers build from arrays of doubles
#: (parameters.h): the C constructor's name and the dataclass it mirrors (C type of the same name)
PARAMETER_STRUCTS = {"machine_of": MachineParams, "rig_of": RigParams, "contact_of": ContactParams,
                     "condition_of": PolachCondition, "load_of": LoadParams, "foc_of": FocParams,
                     "weakening_of": FieldWeakeningParams, "speed_loop_of": SpeedLoopParams}


def parameter_values(params) -> list[float]:
    """A parameter dataclass's values in its fields' order, the order PARAMETERS_OF reads them in."""
    return [float(getattr(params, f.name)) for f in fields(params)]


def _constructor(name: str, cls) -> str:
    """C99 designated initialisers by field name: a C field without a Python namesake does not
    compile, and a reordered dataclass reorders the array and the reading alike (``inline``: a
    wrapper that uses some of them compiles without unused-function warnings)."""
    cast = {"int": "(int)"}
    inits = ", ".join(f".{f.name} = {cast.get(str(f.type), '')}v[{i}]" for i, f in enumerate(fields(cls)))
    c_type = cls.__name__
    return f"static inline {c_type} {name}(const double* v) {{\n    {c_type} p = {{{inits}}};\n    return p;\n}}\n"


#: C constructors of the parameter structs from arrays of doubles (``parameter_values``)
PARAMETERS_OF = "\n" + "".join(_constructor(name, cls) for name, cls in PARAMETER_STRUCTS.items())


def c_structs(header: str) -> dict[str, list[tuple[str, str, int]]]:
    """Each ``typedef struct {...} Name;`` of a C header's text as (field, C type without
    ``const``, array length or 0), in order."""
    source = re.sub(r"/\*.*?\*/", "", header, flags=re.S)
    structs = {}
    for body, name in re.findall(r"typedef struct\s*\{(.*?)\}\s*(\w+)\s*;", source, re.S):
        found = []
        for declaration in filter(None, (d.strip() for d in body.split(";"))):
            base, declarators = re.match(r"(?:const\s+)?([\w ]+?)\s*((?:\*\s*)?\w+(?:\[\w+\])?(?:\s*,.*)?)$",
                                         " ".join(declaration.split())).groups()
            for declarator in (d.strip() for d in declarators.split(",")):
                field, length = re.match(r"\*?\s*(\w+)(?:\[(\w+)\])?$", declarator).groups()
                found.append((field, base + ("*" if declarator.startswith("*") else ""),
                              int(length) if length and length.isdigit() else (length or 0)))
        structs[name] = found
    return structs


def compile_physics(folder: Path, modules: tuple[str, ...], wrapper: str, name: str = "physics") -> ctypes.CDLL:
    """``wrapper`` (C source; may include "traction_physics/<module>.h") compiled with the given
    physics modules and the elementary functions they all call (elementary.c), with the flags of
    the FMU build, warnings as errors; skips without gcc."""
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    source = native_source_dir()
    (folder / f"{name}_wrapper.c").write_text(wrapper)
    library = folder / f"{name}.so"
    files = [str(source / "traction_physics" / f"{m}.c") for m in dict.fromkeys(("elementary", *modules))]
    flags = [f for f in CFLAGS if f != "-fvisibility=hidden"]
    subprocess.run(["gcc", *flags, "-Werror", f"-I{source}", str(folder / f"{name}_wrapper.c"), *files,
                    "-o", str(library), "-lm"], check=True)
    return ctypes.CDLL(str(library))


C_HOSTS = Path(__file__).parent / "c_host"
#: a host's environment with nothing of Python: no LD_PRELOAD, no PYTHONPATH, no Python on the PATH
BARE_ENV = {"PATH": "/nonexistent", "LANG": "C"}
#: the sanitizers the native code's tests run once under, and the environment of their runs (no Python)
SANITIZERS = ("-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=undefined")
SANITIZER_ENV = {**BARE_ENV, "ASAN_OPTIONS": "detect_leaks=1", "UBSAN_OPTIONS": "print_stacktrace=1"}


def has_compiler() -> bool:
    """Does the native build find a C compiler (``native_build.find_compiler``)?"""
    from cosim.fmu.native_build import find_compiler

    try:
        return bool(find_compiler())
    except InputError:
        return False


needs_compiler = pytest.mark.skipif(not has_compiler(), reason="needs a C compiler")


def compile_host(folder: Path, flags=()) -> Path:
    """tests/c_host/host.c (an FMI 2.0 FMU loaded, stepped with constant inputs, an output printed
    after every step) built with gcc into ``folder``."""
    import fmpy

    host = folder / "host"
    subprocess.run(["gcc", "-std=c11", "-Wall", "-Werror", *flags, "-o", str(host), str(C_HOSTS / "host.c"),
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-ldl"], check=True)
    return host


def worst_column_difference(a: pd.DataFrame, b: pd.DataFrame) -> tuple[float, str]:
    """The largest |a - b| of any column over that column's range in a, and its name."""
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    worst = (0.0, "")
    for column in a.columns:
        x, y = a[column].to_numpy(float), b[column].to_numpy(float)
        span = np.ptp(x) or max(abs(x).max(), 1.0)
        worst = max(worst, (float(np.max(np.abs(x - y)) / span), column))
    return worst


def sanitized_fmu_host(folder: Path, name: str):
    """The native FMU ``name`` and tests/c_host/init_params_host.c (parameters at initialisation,
    Real inputs before every step), both built under SANITIZERS in ``folder``: the host's command
    up to its STEPS argument (host, library, resource URI, GUID) and the FMU's variables by name."""
    import fmpy
    from fmpy import read_model_description

    from cosim.fmu.native_build import build_native

    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    source = C_HOSTS / "init_params_host.c"
    host = folder / "host"
    subprocess.run(["gcc", "-std=c11", "-Wall", "-Wextra", "-Werror", *SANITIZERS, "-o", str(host), str(source),
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-ldl"], check=True)
    fmu, _ = build_native(name, folder / "sanitized", extra_flags=SANITIZERS)
    md = read_model_description(fmu)
    shutil.unpack_archive(fmu, folder / "fmu", "zip")
    command = [str(host), str(folder / "fmu" / "binaries" / "linux64" / f"{name}.so"),
               (folder / "fmu" / "resources").as_uri(), md.guid]
    return command, {v.name: v for v in md.modelVariables}


def host_argument(variable, value, slope=None) -> str:
    """One of init_params_host's settings: a parameter (p Real, b Boolean, i Integer) or a Real input
    (r), its value, and for an input the slope of its ramp (VALUE + SLOPE t)."""
    kind = {"Boolean": "b", "Integer": "i"}.get(variable.type, "r" if variable.causality == "input" else "p")
    text = f"{kind}:{variable.valueReference}={int(value) if kind in 'bi' else repr(float(value))}"
    return text if slope is None else f"{text}:{slope!r}"


def assert_sanitizer_clean(result) -> None:
    assert result.returncode == 0, result.stderr
    assert "Sanitizer" not in result.stderr and "runtime error" not in result.stderr, result.stderr


def misuse_references(md, real: str, integer: tuple[str, ...]) -> list[int]:
    """The value references the misuse hosts (tests/c_host/misuse.c, misuse3.c) take: the first
    input, output and fixed parameter of the type named ``real`` (FMI 2.0 Real, FMI 3.0 Float64)
    and the first variable of a type in ``integer``."""
    def first(causality, variability=None):
        return next(v.valueReference for v in md.modelVariables if v.causality == causality and v.type == real
                    and (variability is None or v.variability == variability))

    return [first("input"), first("output"), first("parameter", "fixed"),
            next(v.valueReference for v in md.modelVariables if v.type in integer)]
