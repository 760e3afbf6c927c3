import pytest

from cosim import pythonfmu_exit
from cosim.fmu_build import FMU_NAMES, build_all

# FMUs are loaded into this process too (fmpy.simulate_fmu): release pythonfmu's
# global state before the C exit handlers free it twice (cosim/pythonfmu_exit.py)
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
