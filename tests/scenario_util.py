"""Scenario documents for tests, pointing at the session's built FMUs."""
import copy
from pathlib import Path

import yaml

PROJECT = Path(__file__).resolve().parent.parent
#: the folder of the tests' shared helpers (this module's): a subprocess's sys.path entry to import them
HELPERS = Path(__file__).resolve().parent


def plant_step_document(built_fmus, **changes) -> dict:
    """scenarios/plant-step.yaml with its FMU paths pointed at ``built_fmus``."""
    doc = yaml.safe_load((PROJECT / "scenarios" / "plant-step.yaml").read_text())
    for name, spec in doc["fmus"].items():
        spec["path"] = str(built_fmus[Path(spec["path"]).stem])
        spec.pop("build", None)
    doc.update(changes)
    return copy.deepcopy(doc)


def paper_document(fmus, **changes) -> dict:
    """scenarios/paper-with-controller.yaml on the FMU files ``fmus`` (by name: built_fmus or native_fmus)."""
    doc = yaml.safe_load((PROJECT / "scenarios" / "paper-with-controller.yaml").read_text())
    for spec in doc["fmus"].values():
        spec["path"] = str(fmus[spec.pop("build")])
    doc.update(changes)
    return doc


def write_scenario(folder: Path, doc: dict, name="scenario.yaml") -> Path:
    path = Path(folder) / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def copy_fmu_sources(dest: Path) -> Path:
    """A complete, editable FMU source tree (scripts, support module, physics) at ``dest``."""
    import shutil

    from cosim.fmu.fmu_build import PHYSICS_PACKAGE, default_source_dir, physics_dir

    source = default_source_dir()
    shutil.copytree(source, dest, ignore=shutil.ignore_patterns("__pycache__", PHYSICS_PACKAGE))
    shutil.copytree(physics_dir(source), Path(dest) / PHYSICS_PACKAGE,
                    ignore=shutil.ignore_patterns("__pycache__"))
    return Path(dest)
