"""Building the native (C) FMUs: ``native/`` compiled into ``fmus/native/TractionMotor.fmu``,
``RollerRig.fmu``, ``ReadhesionController.fmu``, ``OracleController.fmu`` and ``SignalSource.fmu``
(the SSP export's signal source, cosim.interop.ssp).

The C models are software-in-the-loop twins of the Python ones (docs/native.md):
one declaration, the Python shell's ``_declare`` calls, gives both. The Python FMU
is built first and its modelDescription is the native FMU's, with the native
binary's identity (GUID, version, generation tool) and ``<SourceFiles>``; the C
model's variable table, ``<Model>_variables.h``, is generated from the same XML.
So the two builds have the same names, value references, units, descriptions and
start values by construction.

The FMU carries its C sources, so fmpy's ``build_platform_binary`` (or a user's
compiler) builds it for another platform. The hash of the C sources, the Python
declaration and this builder is written into the version (``+native.<h>``): that
is how ``build_native`` knows an FMU is up to date.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.etree import ElementTree

from cosim.files import temporary_beside
from cosim.errors import InputError, RunError
from cosim.fmu.fmu_info import NATIVE_GENERATION_TOOL
from cosim.fmu import cross_build, fmi3_description
from cosim.fmu.c_flags import CFLAGS
from cosim.fmu.fmu_build import HASH_LENGTH, SIGNAL_SOURCE, FmuSource, build, built_digest, default_source_dir

#: the scenarios' models with a native build (what --native takes; FMI 2.0 and 3.0)
NATIVE_FMU_NAMES = ("TractionMotor", "RollerRig", "ReadhesionController", "OracleController")
PLANT_FMU_NAMES = ("TractionMotor", "RollerRig")  # --native-plant: these native, the controller Python
#: what ``cosim build --native`` builds (FMI 2.0): the models and the SSP export's signal source,
#: whose step tables are String parameters, which the FMI 3.0 translation does not carry
NATIVE_BUILDS = NATIVE_FMU_NAMES + (SIGNAL_SOURCE,)
#: the shell every model compiles, and its FMI 2.0 or FMI 3.0 functions (fmu_shell.h)
SHARED_SOURCES = {2: ("fmu_shell.c", "fmu_shell.h", "fmu_texts.c", "fmi2_functions.c"),
                  3: ("fmu_shell.c", "fmu_shell.h", "fmu_texts.c", "fmi3_functions.c", "fmi3_refusals.c")}
#: where each FMI version's build goes under ``cosim build``'s folder, and its binaries' folder
NATIVE_FOLDERS = {2: "native", 3: "native-fmi3"}
#: The physics modules each model compiles (native/traction_physics/<module>.c)
MODEL_PHYSICS = {
    "TractionMotor": ("errors", "elementary", "parameters", "clarke", "machine", "foc"),
    "RollerRig": ("errors", "elementary", "parameters", "polach", "mechanics"),
    "ReadhesionController": ("errors", "elementary", "parameters", "polach", "machine", "clarke", "random", "speed_control",
                             "optimum", "estimator", "readhesion", "flux_observer", "rigid_body", "slip_observer",
                             "adhesion_limit", "robust_controller"),
    "OracleController": ("errors", "elementary", "parameters", "speed_control", "oracle"),
    SIGNAL_SOURCE: ("errors",),
}
_TYPES = {"Real": "TP_REAL", "Integer": "TP_INTEGER", "Boolean": "TP_BOOLEAN", "String": "TP_STRING"}
_CAUSALITIES = {"input": "TP_INPUT", "output": "TP_OUTPUT", "parameter": "TP_PARAMETER"}
_VARIABILITIES = {"continuous": "TP_CONTINUOUS", "discrete": "TP_DISCRETE", "fixed": "TP_FIXED",
                  "tunable": "TP_TUNABLE"}


def native_source_dir() -> Path:
    """The C sources (``native/``, installed as the package ``fmu_native``)."""
    import fmu_native

    return Path(fmu_native.__file__).parent


def fmi_headers() -> Path:
    """The FMI 2.0 and FMI 3.0 headers fmpy ships."""
    import fmpy

    return Path(fmpy.__file__).parent / "c-code"


def find_compiler() -> str:
    """$CC, else cc, gcc or clang on the PATH; InputError with the fix when there is none."""
    candidates = [os.environ["CC"]] if os.environ.get("CC") else ["cc", "gcc", "clang"]
    for name in candidates:
        found = shutil.which(name)
        if found:
            return found
    raise InputError(f"no C compiler found (looked for {', '.join(candidates)}): install one (Debian, Ubuntu: "
                     f"apt install gcc) or set CC; the Python FMUs (cosim build) need none")


def model_sources(name: str, native_dir: Path, fmi_version: int = 2) -> list[tuple[str, Path]]:
    """(path inside the FMU's sources/, file) of every C source of one model, in a fixed order."""
    model = native_dir / f"{name}.c"
    if name not in MODEL_PHYSICS or not model.is_file():
        raise InputError(f"{name} has no native build (native builds: {', '.join(NATIVE_BUILDS)})")
    if fmi_version == 3 and name not in NATIVE_FMU_NAMES:
        raise InputError(f"{name} has no FMI 3.0 build (FMI 3.0 builds: {', '.join(NATIVE_FMU_NAMES)}): build it "
                         f"as FMI 2.0 (cosim build --native {name})")
    files = [(f"{name}.c", model)] + [(s, native_dir / s) for s in SHARED_SOURCES[fmi_version]]
    physics = native_dir / "traction_physics"
    files += [(f"traction_physics/{p.name}", p) for p in sorted(physics.glob("*.h"))]
    files += [(f"traction_physics/{m}.c", physics / f"{m}.c") for m in MODEL_PHYSICS[name]]
    return files


def native_digest(name: str, native_dir: Path, source_dir: Path, fmi_version: int = 2) -> str:
    h = hashlib.sha256()
    for rel, path in model_sources(name, native_dir, fmi_version):
        h.update(rel.encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(FmuSource(name, source_dir).digest().encode())  # the declaration
    h.update(Path(__file__).read_bytes())
    h.update(" ".join(CFLAGS).encode())
    if fmi_version == 3:
        h.update(Path(fmi3_description.__file__).read_bytes())
    return h.hexdigest()[:HASH_LENGTH]


def built_native_digest(fmu: Path) -> str | None:
    """The source hash recorded in a native FMU's modelDescription, or None."""
    return built_digest(fmu, "+native.")


# ---- the declaration, twice: the model description and the C variable table --------

def variables_header(root: ElementTree.Element, guid: str) -> str:
    """``<Model>_variables.h``: identifier, GUID, an enum of value references, the table."""
    name = root.find("CoSimulation").get("modelIdentifier")
    lines = [f"/* Generated by cosim build --native from the modelDescription of {name} (the Python",
             " * shell's declaration): do not edit. */",
             f"#ifndef {name.upper()}_VARIABLES_H", f"#define {name.upper()}_VARIABLES_H", "",
             '#include "fmu_shell.h"', "",
             f'#define TP_MODEL_IDENTIFIER "{name}"', f'#define TP_MODEL_GUID "{guid}"', "", "enum {"]
    rows = []
    for expected, node in enumerate(root.find("ModelVariables").findall("ScalarVariable")):
        vr = int(node.get("valueReference"))
        if vr != expected:
            raise RunError(f"{name}: value references must be 0, 1, 2, ... in order; "
                           f"{node.get('name')} has {vr}, expected {expected}")
        kind = next(child for child in node if child.tag in _TYPES)
        start = kind.get("start", "" if kind.tag == "String" else "0")
        value = 0.0 if kind.tag == "String" else float({"true": "1.0", "false": "0.0"}.get(start, start))
        text = _c_string(start) if kind.tag == "String" else "NULL"
        lines.append(f"    VR_{node.get('name')} = {vr},")
        rows.append(f'    {{"{node.get("name")}", {_TYPES[kind.tag]}, {_CAUSALITIES[node.get("causality")]}, '
                    f'{_VARIABILITIES[node.get("variability")]}, {value!r}, {text}}},')
    lines += [f"    TP_N_VARIABLES = {len(rows)}", "};", "",
              "static const tp_variable TP_VARIABLES[TP_N_VARIABLES] = {", *rows, "};", "", "#endif", ""]
    return "\n".join(lines)


def _c_string(text: str) -> str:
    """A C string literal of ``text`` (UTF-8; what is not printable ASCII as octal escapes)."""
    escaped = "".join(chr(b) if 32 <= b < 127 and chr(b) not in '"\\?' else f"\\{b:03o}"
                      for b in text.encode("utf-8"))
    return f'"{escaped}"'


def native_model_description(root: ElementTree.Element, digest: str, guid: str,
                             source_files: list[str], fmi_version: int = 2) -> bytes:
    """The Python FMU's modelDescription with the native build's identity and sources (FMI 3.0:
    translated, the sources listed in sources/buildDescription.xml instead)."""
    root.set("guid", guid)
    option = " --fmi3" if fmi_version == 3 else ""
    root.set("generationTool", NATIVE_GENERATION_TOOL + option)
    version = root.get("version", "").partition("+src.")[0]
    root.set("version", f"{version}+native.{digest}")
    description = root.get("description", "").split(" (built from sources")[0]
    root.set("description", f"{description} (native C build, sources sha256:{digest})")
    cosim = root.find("CoSimulation")
    for old in cosim.findall("SourceFiles"):
        cosim.remove(old)
    if fmi_version == 3:
        return fmi3_description.fmi3_model_description(root)
    files = ElementTree.SubElement(cosim, "SourceFiles")
    for rel in source_files:
        if rel.endswith(".c"):
            ElementTree.SubElement(files, "File", {"name": rel})
    ElementTree.indent(root, "\t")
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ElementTree.tostring(root, encoding="utf-8")


# ---- compiling and packing ---------------------------------------------------------

def compile_library(compiler: str, sources: Path, c_files: list[str], library: Path,
                    extra_flags: tuple = ()) -> None:
    """Compile the FMU's sources/ into one shared library; RunError with the compiler's output."""
    command = [compiler, *CFLAGS, *extra_flags, f"-I{sources}", f"-I{fmi_headers()}",
               *(str(sources / f) for f in c_files), "-o", str(library), "-lm"]
    result = subprocess.run(command, capture_output=True, text=True)
    if result.returncode != 0:
        raise RunError(f"compiling {library.name} failed ({' '.join(command)}):\n{result.stderr.strip()}")
    if result.stderr.strip():  # the sources compile without warnings under -Wall -Wextra
        raise RunError(f"compiling {library.name} gave warnings:\n{result.stderr.strip()}")


def build_native(name: str, out_dir: Path, source_dir: Path | None = None, native_dir: Path | None = None,
                 force: bool = False, extra_flags: tuple = (), fmi_version: int = 2,
                 cross: bool = False) -> tuple[Path, bool]:
    """Build ``out_dir/<name>.fmu`` from the C sources unless it is up to date: (path, rebuilt).

    Written to a temporary file and moved into place: ``out_dir`` never holds a
    half-written FMU. ``extra_flags``: more compiler flags (tests: the sanitizers).
    ``fmi_version`` 3: the FMI 3.0 co-simulation FMU of the same model (fmi3_description.py).
    ``cross``: also the other platforms' binaries when the cross toolchain is installed (cross_build.py).
    """
    source_dir = Path(source_dir) if source_dir else default_source_dir()
    native_dir = Path(native_dir) if native_dir else native_source_dir()
    digest = native_digest(name, native_dir, source_dir, fmi_version)
    target = Path(out_dir) / f"{name}.fmu"
    cross = cross and not extra_flags and cross_build.zig() is not None
    wanted = cross_build.cross_binaries(name, fmi_version) if cross else []
    if not force and not extra_flags and _up_to_date(target, digest, wanted):
        return target, False
    compiler = find_compiler()
    target.parent.mkdir(parents=True, exist_ok=True)
    guid = str(uuid.uuid5(uuid.NAMESPACE_URL, f"readhesion-cosim/native/{name}/{digest}"))
    with tempfile.TemporaryDirectory(prefix="cosim-native-") as tmp:
        python_fmu, _ = build(name, Path(tmp) / "python", source_dir)
        with zipfile.ZipFile(python_fmu) as archive:
            root = ElementTree.fromstring(archive.read("modelDescription.xml"))
        stage = Path(tmp) / "fmu"
        sources = stage / "sources"
        (sources / "traction_physics").mkdir(parents=True)
        files = model_sources(name, native_dir, fmi_version)
        for rel, path in files:
            shutil.copyfile(path, sources / rel)
        header = f"{name}_variables.h"
        (sources / header).write_text(variables_header(root, guid))
        rels = [rel for rel, _ in files] + [header]
        c_files = [r for r in rels if r.endswith(".c")]
        (stage / "modelDescription.xml").write_bytes(native_model_description(root, digest, guid, rels, fmi_version))
        if fmi_version == 3:
            (sources / "buildDescription.xml").write_bytes(fmi3_description.build_description(name, c_files))
        binaries = stage / "binaries" / ("linux64" if fmi_version == 2 else fmi3_description.PLATFORM)
        binaries.mkdir(parents=True)
        compile_library(compiler, sources, c_files, binaries / f"{name}.so", tuple(extra_flags))
        if cross:
            cross_build.cross_compile(CFLAGS, sources, c_files, fmi_headers(), binaries.parent, name, fmi_version)
        fd, partial = temporary_beside(target)
        os.close(fd)
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            for path in sorted(stage.rglob("*")):
                if path.is_file():
                    archive.write(path, path.relative_to(stage).as_posix())
        os.replace(partial, target)
    return target, True


def _up_to_date(fmu: Path, digest: str, binaries: list[str]) -> bool:
    """Built from these sources, and holding the cross-built ``binaries`` asked for."""
    if not fmu.exists() or built_native_digest(fmu) != digest:
        return False
    with zipfile.ZipFile(fmu) as archive:
        return set(binaries) <= set(archive.namelist())


def build_all_native(out_dir: Path, names=None, source_dir: Path | None = None,
                     force: bool = False, fmi_version: int = 2, cross: bool = False) -> list[tuple[Path, bool]]:
    """``names``: by default every native build of the FMI version (``native_builds``). ``cross``: with
    the other platforms' binaries, when the toolchain is installed (else ``cross_build.cross_note``
    says what is left out)."""
    return [build_native(name, out_dir, source_dir, force=force, fmi_version=fmi_version, cross=cross)
            for name in names or native_builds(fmi_version)]


def native_builds(fmi_version: int = 2) -> tuple[str, ...]:
    """The FMUs with a native build of this FMI version."""
    return NATIVE_BUILDS if fmi_version == 2 else NATIVE_FMU_NAMES
