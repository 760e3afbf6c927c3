"""The FMU files a scenario names: where each is (a replacement, the native build), building
the project's own when they are out of date, and the archive checks (a zip, no entry escaping
its folder, FMI 2.0 or 3.0, co-simulation) before fmpy reads the model description (once a file:
``fmu_info.model_facts``)."""
from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Any, Callable, Optional

from cosim.fmu.fmu_info import model_facts
from cosim.fmu.native_build import NATIVE_FMU_NAMES, PLANT_FMU_NAMES
from cosim.problems import did_you_mean
from cosim.scenario.model import NATIVE_FOLDER, Overrides

SUPPORTED_VERSIONS = ("2.0", "3.0")
#: The folder of the FMI 3.0 native builds (``cosim build --native --fmi3``): a path into it chooses that build
NATIVE_FMI3_FOLDER = "native-fmi3"

def load_fmus(document: dict, path: Path, overrides: Overrides, build: bool, problem: Callable[[str, str], None],
              built: Optional[list] = None) -> dict[str, tuple[Path, Any]]:
    """{instance: (FMU file, model description)} of the FMUs that pass the checks; ``problem(where,
    message)`` hears of every other; ``built`` gets the path of every FMU (re)built now."""
    loaded = {}
    for name, spec in document["fmus"].items():
        where = f"fmus.{name}.path"
        replaced = overrides.fmus.get(name)
        fmu_path = Path(replaced).resolve() if replaced else (path.parent / spec["path"]).resolve()
        native_path = fmu_path.parent.name in (NATIVE_FOLDER, NATIVE_FMI3_FOLDER)  # (a native build named)
        if not replaced and not native_path and _native(overrides, spec.get("build")):
            fmu_path = fmu_path.parent / NATIVE_FOLDER / fmu_path.name
        if spec.get("build") and not replaced and build:
            made = _build(name, spec["build"], fmu_path, problem)
            if made is None:
                continue
            if made and built is not None and fmu_path not in built:
                built.append(fmu_path)
        md = _model_description(where, str(replaced or spec["path"]), fmu_path, problem)
        if md is not None:
            loaded[name] = (fmu_path, md)
    return loaded


def _native(overrides: Overrides, fmu_name) -> bool:
    """Whether a project FMU comes from fmus/native/: with --native if it has a native build, with
    --native-plant if it is the plant's (the motor or the rig)."""
    if fmu_name not in NATIVE_FMU_NAMES:
        return False
    return overrides.native or (overrides.native_plant and fmu_name in PLANT_FMU_NAMES)


def _build(name: str, fmu_name: str, path: Path, problem) -> Optional[bool]:
    """Build the project FMU at ``path`` if out of date: whether it was built, None if it cannot be."""
    from cosim.fmu.fmu_build import FMU_NAMES, build

    if fmu_name not in FMU_NAMES:
        problem(f"fmus.{name}.build", f"unknown project FMU {fmu_name!r}"
                f"{did_you_mean(fmu_name, FMU_NAMES)}; expected one of {', '.join(FMU_NAMES)}")
        return None
    if path.name != f"{fmu_name}.fmu":
        problem(f"fmus.{name}.path", f"a project FMU built from {fmu_name} must be named "
                f"{fmu_name}.fmu, got {path.name}")
        return None
    if path.parent.name in (NATIVE_FOLDER, NATIVE_FMI3_FOLDER):  # the path chooses the build: the C one
        from cosim.fmu.native_build import build_native

        if fmu_name not in NATIVE_FMU_NAMES:
            problem(f"fmus.{name}.path", f"{fmu_name} has no native build (native builds: "
                    f"{', '.join(NATIVE_FMU_NAMES)}); use ../fmus/{fmu_name}.fmu")
            return None
        return build_native(fmu_name, path.parent, fmi_version=3 if path.parent.name == NATIVE_FMI3_FOLDER else 2)[1]
    return build(fmu_name, path.parent)[1]


def _model_description(where: str, given: str, path: Path, problem):
    if not path.is_file():
        problem(where, f"FMU file {given} not found (looked for {path})")
        return None
    try:
        with zipfile.ZipFile(path) as archive:
            names = archive.namelist()
    except (zipfile.BadZipFile, OSError):
        problem(where, f"{given} is not an FMU (not a zip archive)")
        return None
    unsafe = [n for n in names if n.startswith(("/", "\\")) or ".." in Path(n).parts or ":" in n]
    if unsafe:
        problem(where, f"{given} has an archive entry that escapes its folder "
                f"({unsafe[0]!r}); refusing to extract it")
        return None
    if "modelDescription.xml" not in names:
        problem(where, f"{given} is not an FMU (no modelDescription.xml)")
        return None
    try:
        attributes = root_attributes(path)
    except Exception as exc:  # ElementTree.ParseError, or a damaged archive member
        problem(where, f"{given}: unreadable modelDescription.xml ({exc})")
        return None
    version = attributes.get("fmiVersion", "(unstated)")
    if version not in SUPPORTED_VERSIONS:
        problem(where, f"{given} is an FMI {version} FMU; only FMI 2.0 and 3.0 are supported")
        return None
    missing = _missing_pythonfmu_script(path, names, attributes.get("generationTool", ""))
    if missing:
        problem(where, f"{given} is a PythonFMU FMU without {missing}; pythonfmu 0.7 crashes the host "
                       f"on one (in fmi2Instantiate), so it is refused: rebuild it (cosim build)")
        return None
    try:
        md = model_facts(path)
    except Exception as exc:  # fmpy raises plain exceptions for malformed XML
        problem(where, f"{given}: unreadable modelDescription.xml ({exc})")
        return None
    if md.coSimulation is None:
        problem(where, f"{given} has no co-simulation interface (a model-exchange-only FMU); a co-simulation "
                       f"FMU is needed")
        return None
    return md


def _missing_pythonfmu_script(path: Path, names: list[str], generation_tool: str) -> str:
    """For an FMU made by PythonFMU: the resource its binary needs and the archive lacks
    (``resources/slavemodule.txt``, or the script it names), else ""."""
    if not generation_tool.startswith("PythonFMU"):
        return ""
    if "resources/slavemodule.txt" not in names:
        return "resources/slavemodule.txt"
    with zipfile.ZipFile(path) as archive:
        module = archive.read("resources/slavemodule.txt").decode("utf-8", errors="replace").strip()
    return "" if f"resources/{module}.py" in names else f"resources/{module}.py"


def root_attributes(fmu: Path) -> dict[str, str]:
    """The attributes of an FMU's modelDescription.xml root (fmiVersion, generationTool, ...), read
    before fmpy parses it (fmpy's FMI 2.0 reader fails on FMI 3.0 variables before it reports the
    version)."""
    from xml.etree import ElementTree

    with zipfile.ZipFile(fmu) as archive, archive.open("modelDescription.xml") as xml:
        for _, element in ElementTree.iterparse(xml, events=("start",)):
            return dict(element.attrib)
    return {}
