"""Building the FMI project's Reference FMUs (github.com/modelica/Reference-FMUs, BSD-2-Clause,
vendored in ``third_party/reference_fmus/``) as FMI 2.0 and FMI 3.0 co-simulation FMUs with the
system C compiler, as their CMakeLists.txt does without CMake: per model and FMI version one shared
library from ``<Model>/model.c``, ``src/fmi<N>Functions.c`` and ``src/cosimulation.c`` with
``FMI_VERSION=<N>`` and ``DISABLE_PREFIX`` defined, ``<Model>/FMI<N>.xml`` as its
modelDescription.xml, and the model's reference result (``<Model>_out.csv``, the output of its
default experiment) kept beside the FMU.

They are third-party FMUs for our master: ``tests/interop/test_reference_fmus.py`` runs each from a
one-FMU scenario and compares it with its reference result (docs/third-party.md).

    python -m cosim.fmu.reference_fmus OUT     # OUT/fmi2/<Model>.fmu, OUT/fmi3/<Model>.fmu
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from cosim.fmu.native_build import find_compiler
from cosim.errors import RunError
from cosim.fmu.platforms import platform_folder, platform_tuple

MODELS = ("BouncingBall", "Dahlquist", "Stair", "VanDerPol", "Feedthrough")
#: the flags of their CMakeLists.txt (-Werror included: the sources compile cleanly) and a shared library's
CFLAGS = ("-O2", "-fPIC", "-shared", "-fvisibility=hidden", "-Wall", "-Wextra", "-Wpedantic", "-Werror",
          "-DDISABLE_PREFIX")


def source_dir() -> Path:
    """The vendored sources (``third_party/reference_fmus`` of the repository)."""
    return Path(__file__).resolve().parents[2] / "third_party" / "reference_fmus"


def reference_result(model: str, sources: Path | None = None) -> Path:
    """The reference result the sources ship for ``model`` (the output of its default experiment)."""
    return (sources or source_dir()) / model / f"{model}_out.csv"


def build_reference_fmu(model: str, fmi_version: int, out_dir: Path, sources: Path | None = None,
                        compiler: str | None = None) -> Path:
    """Compile ``model`` as an FMI ``fmi_version`` (2 or 3) co-simulation FMU into ``out_dir/<model>.fmu``."""
    sources = sources or source_dir()
    if not (sources / model / "model.c").is_file():
        raise RunError(f"the Reference FMUs' sources are not in {sources} (no {model}/model.c): they are "
                       "third_party/reference_fmus of a source checkout, which an installed package does not carry")
    compiler = compiler or find_compiler()
    folder = platform_folder()[0] if fmi_version == 2 else platform_tuple()
    extension = platform_folder()[1]
    target = Path(out_dir) / f"{model}.fmu"
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f"reference-{model}-") as tmp:
        library = Path(tmp) / f"{model}{extension}"
        command = [compiler, *CFLAGS, f"-DFMI_VERSION={fmi_version}", f"-I{sources / 'include'}",
                   f"-I{sources / model}", str(sources / model / "model.c"),
                   str(sources / "src" / f"fmi{fmi_version}Functions.c"), str(sources / "src" / "cosimulation.c"),
                   "-o", str(library), "-lm"]
        result = subprocess.run(command, capture_output=True, text=True)
        if result.returncode != 0:
            raise RunError(f"compiling the Reference FMU {model} (FMI {fmi_version}.0) failed "
                           f"({' '.join(command)}):\n{result.stderr.strip()}")
        partial = target.with_name(f".{target.name}.{os.getpid()}.part")
        with zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.write(sources / model / f"FMI{fmi_version}.xml", "modelDescription.xml")
            archive.write(library, f"binaries/{folder}/{library.name}")
        os.replace(partial, target)
    return target


def build_all(out_dir: Path, models=MODELS, versions=(2, 3), sources: Path | None = None) -> dict:
    """{(model, FMI version): FMU} in ``out_dir/fmi<N>/``, compiled two at a time."""
    compiler = find_compiler()
    jobs = [(m, v) for v in versions for m in models]
    with ThreadPoolExecutor(max_workers=2) as pool:
        built = pool.map(lambda job: build_reference_fmu(job[0], job[1], Path(out_dir) / f"fmi{job[1]}", sources,
                                                         compiler), jobs)
        return dict(zip(jobs, built))


def main(argv: list[str]) -> int:
    try:
        built = build_all(Path(argv[0] if argv else "reference-fmus"))
    except RunError as error:
        print(f"reference_fmus: {error}", file=sys.stderr)
        return 1
    for (model, version), path in built.items():
        print(f"{path}  (FMI {version}.0, reference result {reference_result(model)})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
