"""Building the three FMUs from ``pythonfmu_src/`` with pythonfmu.

pythonfmu imports an FMU's script and bundled modules by name into the host's
one interpreter, so two FMUs that bundle a module of the same name share
whichever copy was imported first (pythonfmu issue #228). Every FMU therefore
bundles its code under names carrying the hash of its sources:
``TractionMotor_<h>.py``, ``fmu_support_<h>.py`` (and its helpers ``fmu_description_<h>.py``,
``sample_clock_<h>.py``) and ``traction_physics_<h>/``,
with the script's and support module's imports rewritten to match (the physics
package uses relative imports only). Two builds from different sources never
share a module; two instances of one build share one, as they should.

The hash covers every bundled file, this builder and the pythonfmu version; it
is written into the modelDescription (``version="<version>+src.<h>"``), which
is how ``build`` knows an FMU is up to date.
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from cosim.fmu.fmu_info import model_facts
from cosim.files import temporary_beside
from cosim.errors import InputError, RunError

FMU_NAMES = ("TractionMotor", "RollerRig", "ReadhesionController", "OracleController")
#: the SSP export's signal source (cosim.interop.ssp): built by name, no scenario's model
SIGNAL_SOURCE = "SignalSource"
SUPPORT_MODULE = "fmu_support"
#: the modules beside the scripts that every FMU bundles: the shell support and its helpers
SUPPORT_MODULES = (SUPPORT_MODULE, "fmu_description", "sample_clock")
PHYSICS_PACKAGE = "traction_physics"
HASH_LENGTH = 12

_IMPORT = re.compile(rf"^(\s*(?:from|import)\s+)({'|'.join(SUPPORT_MODULES)}|{PHYSICS_PACKAGE})\b", re.M)
_ABSOLUTE_PHYSICS_IMPORT = re.compile(rf"^\s*(?:from|import)\s+{PHYSICS_PACKAGE}\b", re.M)
_OPTIONS = dict(needsExecutionTool=False, canGetAndSetFMUstate=True, canSerializeFMUstate=True,
                canHandleVariableCommunicationStepSize=True, canBeInstantiatedOnlyOncePerProcess=False)


def default_source_dir() -> Path:
    """The folder holding the FMU scripts (``pythonfmu_src``, installed as ``fmu_sources``)."""
    import fmu_sources

    return Path(fmu_sources.__file__).parent


def physics_dir(source_dir: Path) -> Path:
    """The physics package beside the scripts (a source tree), else the installed one."""
    beside = Path(source_dir) / PHYSICS_PACKAGE
    if beside.is_dir():
        return beside
    import traction_physics

    return Path(traction_physics.__file__).parent


@dataclass(frozen=True)
class FmuSource:
    """The files one FMU is built from, and their hash."""

    name: str
    source_dir: Path

    @property
    def script(self) -> Path:
        return self.source_dir / f"{self.name}.py"

    def files(self) -> list[tuple[str, bytes]]:
        """(relative path, content) of every bundled source file, in a fixed order."""
        if not self.script.is_file():
            raise InputError(f"FMU source {self.script} does not exist (known FMUs: {', '.join(FMU_NAMES)})")
        physics = physics_dir(self.source_dir)
        entries = [(f"{self.name}.py", self.script)]
        entries += [(f"{module}.py", self.source_dir / f"{module}.py") for module in SUPPORT_MODULES]
        entries += [(f"{PHYSICS_PACKAGE}/{p.name}", p) for p in sorted(physics.glob("*.py"))]
        return [(rel, path.read_bytes()) for rel, path in entries]

    def digest(self) -> str:
        h = hashlib.sha256()
        for rel, content in self.files():
            h.update(rel.encode() + b"\0" + content + b"\0")
        h.update(Path(__file__).read_bytes())
        h.update(f"pythonfmu {pythonfmu_version()}".encode())
        return h.hexdigest()[:HASH_LENGTH]


def pythonfmu_version() -> str:
    """pythonfmu's ``__version__``, from its ``_version.py`` without importing the package (its
    builder and slave modules: a tenth of a short run's time, for a check that builds nothing)."""
    import importlib.util

    spec = importlib.util.find_spec("pythonfmu")
    if spec is not None and spec.origin:
        try:
            found = re.search(r'__version__\s*=\s*["\']([^"\']+)["\']',
                              (Path(spec.origin).parent / "_version.py").read_text(encoding="utf-8"))
        except OSError:
            found = None
        if found:
            return found.group(1)
    import pythonfmu

    return pythonfmu.__version__


def built_digest(fmu: Path, marker: str = "+src.") -> str | None:
    """The source hash recorded in a built FMU's modelDescription (its version after
    ``marker``), or None. Read through ``fmu_info.model_facts``: the run that checks it reads
    the same file's facts next, so a file read before is read from the cache folder."""
    try:
        version = model_facts(fmu).version
    except Exception:  # not a file, not a zip, no or a malformed description: fmpy raises many kinds
        return None
    _, _, digest = (version or "").partition(marker)
    return digest or None


def _stage(source: FmuSource, digest: str, stage: Path) -> Path:
    """Copy the sources into ``stage`` under hash-suffixed names; return the script path."""
    def rename(text: str) -> str:
        return _IMPORT.sub(lambda m: f"{m.group(1)}{m.group(2)}_{digest}", text)

    physics_out = stage / f"{PHYSICS_PACKAGE}_{digest}"
    physics_out.mkdir()
    for rel, content in source.files():
        text = content.decode("utf-8")
        if rel.startswith(PHYSICS_PACKAGE + "/"):
            if _ABSOLUTE_PHYSICS_IMPORT.search(text):
                raise RunError(f"{rel} imports {PHYSICS_PACKAGE} absolutely; the bundled package "
                               f"is renamed, so it must use relative imports")
            (physics_out / Path(rel).name).write_text(text)
        elif rel[:-len(".py")] in SUPPORT_MODULES:
            (stage / f"{rel[:-len('.py')]}_{digest}.py").write_text(rename(text))
        else:
            script = stage / f"{source.name}_{digest}.py"
            script.write_text(rename(text))
    return script


def build(name: str, out_dir: Path, source_dir: Path | None = None,
          force: bool = False) -> tuple[Path, bool]:
    """Build one FMU into ``out_dir/<name>.fmu`` unless it is up to date.

    Returns (path, rebuilt). The FMU is written to a temporary file and moved
    into place, so ``out_dir`` never holds a half-written FMU.
    """
    from pythonfmu import FmuBuilder

    source = FmuSource(name, Path(source_dir) if source_dir else default_source_dir())
    digest = source.digest()
    target = Path(out_dir) / f"{name}.fmu"
    if not force and target.exists() and built_digest(target) == digest:
        return target, False
    target.parent.mkdir(parents=True, exist_ok=True)
    saved_path, saved_modules = list(sys.path), set(sys.modules)
    try:
        with tempfile.TemporaryDirectory(prefix="cosim-build-") as tmp:
            stage = Path(tmp) / "stage"
            stage.mkdir()
            script = _stage(source, digest, stage)
            project_files = [stage / f"{PHYSICS_PACKAGE}_{digest}",
                             *(stage / f"{module}_{digest}.py" for module in SUPPORT_MODULES)]
            try:
                built = FmuBuilder.build_FMU(script, dest=Path(tmp) / f"{name}.fmu",
                                             project_files=project_files, **_OPTIONS)
            except Exception as exc:  # the builder runs the FMU's own code: anything can fail
                raise RunError(f"building {name} from {source.script} failed: "
                               f"{type(exc).__name__}: {exc}") from exc
            fd, partial = temporary_beside(target)
            os.close(fd)
            shutil.copyfile(built, partial)
            os.replace(partial, target)
    finally:
        # the builder imports the staged modules and leaves the stage on sys.path
        sys.path[:] = saved_path
        for module in set(sys.modules) - saved_modules:
            if module.endswith(digest) or f"_{digest}." in module:
                del sys.modules[module]
    return target, True


def build_all(out_dir: Path, names=FMU_NAMES, source_dir: Path | None = None,
              force: bool = False) -> list[tuple[Path, bool]]:
    """Build every named FMU that changed."""
    return [build(name, out_dir, source_dir, force) for name in names]
