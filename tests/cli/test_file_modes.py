"""Files the tool writes take the mode the user's umask gives (issue 27: the metadata, summary.csv,
report.md and the container's scenario.yaml were 0600, written through tempfile.mkstemp, while
the CSVs and figures were 0644); and the install hint of an optional extra is a command that works
in the source checkout the README installs from."""
import os
import subprocess
import sys

import pandas as pd
import pytest

from cosim.analysis.csvio import write_atomically, write_csv_atomically, write_json_atomically
from cosim.errors import InputError
from scenario_util import plant_step_document, write_scenario


@pytest.fixture(params=[0o022, 0o027], ids=["umask-022", "umask-027"])
def umask(request):
    previous = os.umask(request.param)
    yield request.param
    os.umask(previous)


def mode(path) -> str:
    return oct(path.stat().st_mode & 0o777)


def test_atomic_writes_follow_the_umask(tmp_path, umask):
    written = [write_json_atomically({"status": "completed"}, tmp_path / "x.meta.json"),
               write_csv_atomically(pd.DataFrame({"case": [1]}), tmp_path / "summary.csv"),
               write_atomically(tmp_path / "report.md", lambda stream: stream.write("# report\n"))]
    assert [mode(path) for path in written] == [oct(0o666 & ~umask)] * 3


def test_a_run_writes_its_csv_metadata_and_figure_with_one_mode(built_fmus, tmp_path):
    document = plant_step_document(built_fmus)
    document["output"].update(csv="out.csv", figures=[{"file": "out.png", "y": "rig.creepage"}])
    path = write_scenario(tmp_path, document)
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path)],
                            capture_output=True, text=True, preexec_fn=lambda: os.umask(0o022))
    assert result.returncode == 0, result.stderr
    assert {name: mode(tmp_path / name) for name in ("out.csv", "out.meta.json", "out.png")} == {
        "out.csv": "0o644", "out.meta.json": "0o644", "out.png": "0o644"}


def test_the_container_extra_names_the_install_command_of_a_source_checkout(monkeypatch):
    from cosim.interop.container import build_container

    monkeypatch.setitem(sys.modules, "fmu_manipulation_toolbox.assembly", None)  # as if not installed
    with pytest.raises(InputError, match=r'python -m pip install "\.\[container\]" in the source checkout'):
        build_container(None, [], None)


def test_the_dask_extra_names_the_install_command_of_a_source_checkout(monkeypatch):
    from cosim.sweep.runner import DaskWorkers

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(InputError, match=r'python -m pip install "\.\[dask\]" in the source checkout'):
        DaskWorkers(None, 1)
