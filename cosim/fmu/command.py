"""``cosim build``: which build (the Python FMUs, the native ones as FMI 2.0 or FMI 3.0), into
which folder, and the line it says for each FMU (and for what it left out)."""
from __future__ import annotations

from pathlib import Path
from typing import Callable

from cosim.errors import InputError


def build_command(names, out: Path, source, force: bool, native: bool, fmi3: bool,
                  echo: Callable[..., None]) -> None:
    """Build the FMUs named (all when none), only what changed; ``fmi3`` implies ``native``."""
    extra = {}
    if native or fmi3:
        from cosim.fmu.cross_build import cross_note
        from cosim.fmu.native_build import NATIVE_FOLDERS, build_all_native as build_all, native_builds
        from cosim.fmu.native_build import built_native_digest as digest

        extra = {"fmi_version": 3 if fmi3 else 2, "cross": True}
        known = native_builds(extra["fmi_version"])
        refusal = "{!r} has no FMI 3.0 build" if fmi3 else "{!r} has no native build"
        out, kind = out / NATIVE_FOLDERS[extra["fmi_version"]], "native, "
    else:
        from cosim.fmu.fmu_build import FMU_NAMES as known, build_all, built_digest as digest

        kind, refusal = "", "unknown FMU {!r}"
    unknown = [n for n in names if n not in known]
    if unknown:
        raise InputError(f"{refusal.format(unknown[0])}: expected one of {', '.join(known)}")
    for path, rebuilt in build_all(out, names or known, source, force, **extra):
        echo(f"{path}  {'built' if rebuilt else 'up to date'}  ({kind}sources sha256:{digest(path)})")
    if extra and cross_note():
        echo(cross_note(), err=True)
