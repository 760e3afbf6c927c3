"""CoFmuPy's own virtual environment, ``bench/.venv-cofmupy``: created once, then reused.

CoFmuPy 1.0.0 pins fmpy 0.3.20 and pythonfmu 0.6.3, which conflict with this project's
fmpy and pythonfmu 0.7, so it cannot share the project's environment. The venv is made
from the interpreter running this module (so the FMUs' Python is the same version) with
``cofmupy==1.0.0`` and the numpy and scipy the FMUs import, pinned to the versions
installed here so that the FMUs' own work costs the same in both environments.
"""
from __future__ import annotations

import subprocess
import sys
from importlib import metadata
from pathlib import Path

from engines import EngineError, last_line

VENV = Path(__file__).resolve().parent / ".venv-cofmupy"
COFMUPY = "cofmupy==1.0.0"


def _requirements() -> list[str]:
    """CoFmuPy, and numpy and scipy at this environment's versions (unpinned if absent here)."""
    pins = []
    for name in ("numpy", "scipy"):
        try:
            pins.append(f"{name}=={metadata.version(name)}")
        except metadata.PackageNotFoundError:
            pins.append(name)
    return [COFMUPY, *pins]


def _interpreter(venv: Path) -> Path:
    return venv / "bin" / "python"


def _is_ready(python: Path) -> bool:
    """True if the venv's interpreter imports CoFmuPy 1.0.0, numpy and scipy."""
    if not python.exists():
        return False
    probe = ("import importlib.metadata as m, numpy, scipy, cofmupy; "
             f"assert m.version('cofmupy') == {COFMUPY.split('==')[1]!r}")
    return subprocess.run([str(python), "-c", probe], capture_output=True).returncode == 0


def _run(command: list[str], what: str) -> None:
    try:
        completed = subprocess.run(command, capture_output=True, text=True)
    except OSError as exc:
        raise EngineError(f"cannot {what}: {exc}") from None
    if completed.returncode != 0:
        raise EngineError(f"cannot {what}: {last_line(completed.stderr) or last_line(completed.stdout)}")


def ensure_venv(venv: Path = VENV) -> Path:
    """The interpreter of a venv holding CoFmuPy 1.0.0, creating or completing it if needed."""
    python = _interpreter(venv)
    if _is_ready(python):
        return python
    _run([sys.executable, "-m", "venv", str(venv)], f"create the CoFmuPy venv {venv}")
    _run([str(python), "-m", "pip", "install", "--quiet", *_requirements()],
         f"install {COFMUPY} into {venv}")
    if not _is_ready(python):
        raise EngineError(f"{venv} was set up but does not import {COFMUPY}, numpy and scipy")
    return python


if __name__ == "__main__":
    print(ensure_venv())
