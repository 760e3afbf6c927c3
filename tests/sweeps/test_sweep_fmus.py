"""Another FMU for an instance of a sweep's scenario: the sweep file's ``fmus`` and ``cosim sweep
--fmu INSTANCE=PATH``; the cases name that file and do not build it; one-line errors for an
unknown instance or a missing file. Nothing is simulated."""
import shutil
import subprocess
import sys

import pytest
import yaml

from scenario_util import plant_step_document, write_scenario


@pytest.fixture()
def sweep_file(tmp_path, built_fmus):
    """A sweep whose scenario builds its controller into a folder where none is built yet, and
    a copy of the built controller under another name: (sweep file, the scenario's FMU, the copy)."""
    document = plant_step_document(built_fmus, stop_time=0.02)
    document["fmus"]["controller"].update(path="fmus/ReadhesionController.fmu", build="ReadhesionController")
    scenario = write_scenario(tmp_path, document)
    other = tmp_path / "vendor" / "OtherController.fmu"
    other.parent.mkdir()
    shutil.copy(built_fmus["ReadhesionController"], other)
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump({"scenario": scenario.name, "grid": {"rig.mu0": [0.06, 0.3]}}))
    return path, tmp_path / "fmus" / "ReadhesionController.fmu", other


def _with(path, **changes):
    document = {**yaml.safe_load(path.read_text()), **changes}
    path.write_text(yaml.safe_dump(document))
    return path


def _uses(sweep, fmu) -> bool:
    """Whether every case of ``sweep`` runs ``fmu`` for the controller, and none builds it."""
    controllers = [case.document["fmus"]["controller"] for case in sweep.cases]
    return (sweep.scenario.fmus["controller"].path == fmu.resolve()
            and all(c["path"] == str(fmu.resolve()) and "build" not in c for c in controllers))


def test_the_fmu_option_replaces_the_instances_fmu_and_nothing_is_built(sweep_file, monkeypatch):
    from cosim.sweep.sweep_file import load_sweep

    path, built, other = sweep_file
    monkeypatch.chdir(other.parent)
    sweep = load_sweep(path, fmus={"controller": other.name})  # relative to the working directory
    assert _uses(sweep, other)
    assert not built.exists()


def test_the_sweep_files_fmus_key_does_the_same_relative_to_the_sweep_file(sweep_file):
    from cosim.sweep.sweep_file import load_sweep

    path, built, other = sweep_file
    sweep = load_sweep(_with(path, fmus={"controller": "vendor/OtherController.fmu"}))
    assert _uses(sweep, other) and not built.exists()


def test_the_option_wins_over_the_file_and_the_fmu_is_part_of_the_input_hash(sweep_file, built_fmus):
    from cosim.sweep.sweep_file import load_sweep

    path, built, other = sweep_file
    _with(path, fmus={"controller": "vendor/OtherController.fmu"})
    third = other.with_name("Third.fmu")
    third.write_bytes(other.read_bytes() + b"\0")  # the same FMU, another file hash (a zip allows trailing bytes)
    sweep, replaced = load_sweep(path), load_sweep(path, fmus={"controller": str(third)})
    assert _uses(replaced, third)
    assert [c.input_hash for c in sweep.cases] != [c.input_hash for c in replaced.cases]
    assert [c.id for c in sweep.cases] == [c.id for c in replaced.cases]  # the same cases, to run again


@pytest.mark.parametrize("where, fmus, key, fragment", [
    ("option", {"contoller": "x.fmu"}, "--fmu contoller=x.fmu",
     "unknown instance 'contoller' (did you mean 'controller'?); the scenario has controller, motor, rig"),
    ("option", {"controller": "missing.fmu"}, "--fmu controller=missing.fmu", "FMU file missing.fmu not found"),
    ("file", {"contoller": "x.fmu"}, "{path}: fmus.contoller", "unknown instance 'contoller'"),
    ("file", {"controller": "missing.fmu"}, "{path}: fmus.controller", "FMU file missing.fmu not found (looked for"),
], ids=["option-unknown-instance", "option-missing-file", "file-unknown-instance", "file-missing-file"])
def test_an_unknown_instance_or_a_missing_file_is_one_line_and_exit_2(sweep_file, where, fmus, key, fragment):
    path, built, _ = sweep_file
    args = [sys.executable, "-m", "cosim.cli", "sweep", str(path), "--out", str(path.parent / "out")]
    if where == "option":
        args += [f"--fmu={name}={file}" for name, file in fmus.items()]
    else:
        _with(path, fmus=fmus)
    result = subprocess.run(args, capture_output=True, text=True, cwd=path.parent)
    assert result.returncode == 2
    assert len(result.stderr.splitlines()) == 1, result.stderr
    assert result.stderr.startswith(f"cosim: error: {key.format(path=path)}: ") and fragment in result.stderr
    assert not built.exists() and not (path.parent / "out").exists()
