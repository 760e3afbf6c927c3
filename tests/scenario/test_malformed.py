"""The corpus of malformed scenarios (tests/scenario/malformed/*.yaml): each is refused with one line.

Every file starts with ``# expect: <fragment>``, the text its error line must contain
(`` * `` in a fragment stands for any text, such as a path that depends on the folder).
Each is run through ``cosim run`` in a scratch project whose ``fmus/`` holds the built
FMUs plus broken ones made here, and whose ``results/`` already holds a finished
result that the refused run must leave byte for byte as it was.
"""
from __future__ import annotations

import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

CORPUS = Path(__file__).parent / "malformed"
CASES = sorted(CORPUS.glob("*.yaml"))


def expected_fragment(path: Path) -> str:
    match = re.match(r"# expect: (.*)\n", path.read_text())
    assert match, f"{path.name}: first line must be '# expect: <fragment>'"
    return match.group(1)


def rewrite_model_description(source: Path, target: Path, edit) -> None:
    """Copy an FMU, passing its modelDescription.xml through ``edit``."""
    with zipfile.ZipFile(source) as old, zipfile.ZipFile(target, "w") as new:
        for item in old.infolist():
            data = old.read(item)
            if item.filename == "modelDescription.xml":
                data = edit(data.decode()).encode()
            new.writestr(item, data)


def make_broken_fmus(folder: Path, motor: Path) -> None:
    (folder / "NotAZip.fmu").write_text("this is not a zip archive\n")
    with zipfile.ZipFile(folder / "ZipNoModel.fmu", "w") as archive:
        archive.writestr("readme.txt", "a zip, but no modelDescription.xml")
    rewrite_model_description(motor, folder / "Fmi1.fmu",
                              lambda xml: xml.replace('fmiVersion="2.0"', 'fmiVersion="1.0"'))
    rewrite_model_description(motor, folder / "ModelExchange.fmu", lambda xml: re.sub(
        r"<CoSimulation\b", "<ModelExchange", xml))
    shutil.copy(motor, folder / "Escapes.fmu")
    with zipfile.ZipFile(folder / "Escapes.fmu", "a") as archive:
        archive.writestr("../evil.txt", "written outside the extraction folder")


@pytest.fixture(scope="module")
def project(tmp_path_factory, built_fmus):
    root = tmp_path_factory.mktemp("malformed")
    fmus = root / "fmus"
    fmus.mkdir()
    for name, path in built_fmus.items():
        shutil.copy(path, fmus / path.name)
    make_broken_fmus(fmus, built_fmus["TractionMotor"])
    (root / "scenarios").mkdir()
    shutil.copy(CORPUS / "friction.csv", root / "scenarios" / "friction.csv")
    results = root / "results"
    results.mkdir()
    (results / "out.csv").write_text("time,rig.omega_roller\n0,0\n")
    (results / "out.meta.json").write_text('{"status": "completed"}\n')
    return root


def test_the_corpus_covers_at_least_30_cases():
    assert len(CASES) >= 30


@pytest.mark.parametrize("case", CASES, ids=[c.stem for c in CASES])
def test_malformed_scenario_is_one_line_exit_2_and_results_untouched(case, project):
    scenario = project / "scenarios" / case.name
    shutil.copy(case, scenario)
    before = {p.name: p.read_bytes() for p in (project / "results").iterdir()}
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(scenario)],
                            capture_output=True, text=True, cwd=project)
    lines = result.stderr.strip().splitlines()
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith(f"cosim: error: {scenario}:"), lines[0]
    assert re.search(".*".join(map(re.escape, expected_fragment(case).split(" * "))), lines[0])
    after = {p.name: p.read_bytes() for p in (project / "results").iterdir()}
    assert after == before


def test_a_python_tag_in_a_scenario_is_not_executed(project, tmp_path):
    marker = Path("/tmp/cosim-pwned")
    marker.unlink(missing_ok=True)
    scenario = project / "scenarios" / "python-tag.yaml"
    shutil.copy(CORPUS / "python-tag.yaml", scenario)
    subprocess.run([sys.executable, "-m", "cosim.cli", "validate", str(scenario)],
                   capture_output=True, text=True, cwd=project)
    assert not marker.exists()


def test_an_escaping_archive_is_refused_before_anything_is_extracted(project):
    scenario = project / "scenarios" / "archive-escapes.yaml"
    shutil.copy(CORPUS / "archive-escapes.yaml", scenario)
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(scenario)],
                            capture_output=True, text=True, cwd=project)
    assert result.returncode == 2
    assert not list(project.rglob("evil.txt"))
    assert not (Path(sys.prefix).parent / "evil.txt").exists()
