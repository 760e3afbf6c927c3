import pytest

from cosim.fmu import pythonfmu_exit
from cosim.fmu.fmu_build import build_all
from cosim.fmu.native_build import NATIVE_FMU_NAMES

# FMUs are loaded into this process too (fmpy.simulate_fmu): release pythonfmu's
# global state before the C exit handlers free it twice (cosim/fmu/pythonfmu_exit.py)
pythonfmu_exit.register()


def pytest_addoption(parser):
    parser.addoption("--runslow", action="store_true", default=False,
                     help="also run studies marked slow")


def pytest_collection_modifyitems(config, items):
    if config.getoption("--runslow"):
        return
    skip = pytest.mark.skip(reason="slow study: run with --runslow")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def built_fmus(tmp_path_factory):
    """The three FMUs built from the working tree into a session folder: name -> path."""
    out = tmp_path_factory.mktemp("fmus")
    return {path.stem: path for path, _ in build_all(out)}


@pytest.fixture(scope="session")
def paper_study(tmp_path_factory):
    """scenarios/paper.yaml run once, in a scratch copy of the project: its results folder."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    project = Path(__file__).resolve().parent.parent
    root = tmp_path_factory.mktemp("paper")
    shutil.copytree(project / "scenarios", root / "scenarios")
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet",
                             str(root / "scenarios" / "paper.yaml")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return root / "results"


@pytest.fixture(scope="session")
def paper_study_native(paper_study, native_fmus):
    """scenarios/paper.yaml run with --native in paper_study's copy, beside its Python results:
    (results folder, its run's stdout, the Python results' bytes before it)."""
    import subprocess
    import sys

    before = {path: path.read_bytes() for path in paper_study.rglob("*") if path.is_file()}
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", "--native",
                             str(paper_study.parent / "scenarios" / "paper.yaml")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return paper_study, result.stdout, before


class PlantBuild(dict):
    """name -> FMU path of one build of the plant (``kind``: python or native); the
    controller is the Python one in both (its native build is issue 16's)."""

    def __init__(self, kind, paths):
        super().__init__(paths)
        self.kind = kind

    def __getitem__(self, name):
        if self.kind == "native" and name not in NATIVE_FMU_NAMES:
            pytest.skip(f"{name} has no native build")
        return super().__getitem__(name)


@pytest.fixture(scope="session")
def native_fmus(tmp_path_factory):
    """The native (C) motor and rig built from the working tree into a session folder."""
    from cosim.errors import InputError
    from cosim.fmu.native_build import build_all_native, find_compiler

    try:
        find_compiler()
    except InputError as exc:
        pytest.skip(str(exc))
    out = tmp_path_factory.mktemp("native")
    return {path.stem: path for path, _ in build_all_native(out, NATIVE_FMU_NAMES)}  # (not the signal source)


@pytest.fixture(scope="session")
def signal_sources(native_fmus, tmp_path_factory):
    """The SSP export's signal source (no scenario's model) built from the working tree, as
    pythonfmu_src/SignalSource.py and as its C twin native/SignalSource.c: build -> path."""
    from cosim.fmu.fmu_build import SIGNAL_SOURCE, build
    from cosim.fmu.native_build import build_native

    out = tmp_path_factory.mktemp("signal-source")
    return {"python": build(SIGNAL_SOURCE, out)[0], "native": build_native(SIGNAL_SOURCE, out / "native")[0]}


@pytest.fixture(scope="session")
def cross_fmus(native_fmus, tmp_path_factory):
    """The paper scenario's three native FMUs built with every platform's binary (the cross
    toolchain: tests/native/test_native_cross.py, tests/native/test_native_cross_loop.py)."""
    from cosim.fmu import cross_build
    from cosim.fmu.native_build import build_native

    if cross_build.zig() is None:
        pytest.skip("needs the cross toolchain: pip install '.[cross]'")
    out = tmp_path_factory.mktemp("cross")
    return {name: build_native(name, out, cross=True)[0]
            for name in ("ReadhesionController", "TractionMotor", "RollerRig")}


@pytest.fixture(scope="session", params=["python", "native"])
def plant_fmus(request, built_fmus):
    """The FMU-level tests run on both builds of the plant: the native one must pass them as the Python one does."""
    if request.param == "python":
        return PlantBuild("python", built_fmus)
    native = request.getfixturevalue("native_fmus")
    return PlantBuild("native", {**built_fmus, **native})
