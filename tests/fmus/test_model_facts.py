"""What a run reads of an FMU's model description (``fmu_info.ModelFacts``), kept in the cache
folder by the file's SHA-256: the same variables and initial dependencies as fmpy's reading, read
once a file, read again when the entry is damaged; and the metadata's package versions, kept
likewise, the same as importlib.metadata's."""
import pytest
from fmpy import read_model_description

from cosim.fmu import fmu_info
from cosim.fmu.fmu_info import FACTS_KIND, ModelFacts, file_sha256, model_facts, variables_of
from cosim.master.execution import initial_dependencies

NAMES = ["TractionMotor", "RollerRig", "ReadhesionController"]


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("COSIM_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.mark.parametrize("build", ["python", "native"])
@pytest.mark.parametrize("name", NAMES)
def test_the_kept_facts_are_fmpys_reading(request, cache, build, name):
    fmu = request.getfixturevalue("built_fmus" if build == "python" else "native_fmus")[name]
    md = read_model_description(str(fmu), validate=False)
    facts = model_facts(fmu)
    assert (cache / FACTS_KIND / file_sha256(fmu)).is_file()
    kept = model_facts(fmu)  # from the cache folder
    assert kept == facts and kept is not facts
    assert variables_of(kept) == variables_of(md)
    assert initial_dependencies(kept) == initial_dependencies(md)
    assert (kept.guid, kept.version, kept.coSimulation.modelIdentifier) == (
        md.guid, md.version, md.coSimulation.modelIdentifier)


def test_a_file_read_before_is_not_read_by_fmpy_again_and_a_damaged_entry_is(native_fmus, cache, monkeypatch):
    fmu = native_fmus["RollerRig"]
    first = model_facts(fmu)
    import fmpy

    def refuse(*args, **kwargs):
        raise AssertionError("fmpy read the model description again")

    monkeypatch.setattr(fmpy, "read_model_description", refuse)
    assert model_facts(fmu) == first
    (cache / FACTS_KIND / file_sha256(fmu)).write_bytes(b'{"format": 1, "guid"')
    monkeypatch.undo()
    monkeypatch.setenv("COSIM_CACHE", str(cache))
    assert model_facts(fmu) == first  # read again, and kept again
    assert ModelFacts.from_json((cache / FACTS_KIND / file_sha256(fmu)).read_bytes()) == first


def test_the_kept_package_versions_are_importlib_metadatas(cache):
    from importlib import metadata

    from cosim.master.results import VERSIONED, VERSIONS_KIND, package_versions

    first = package_versions()
    assert len(list((cache / VERSIONS_KIND).iterdir())) == 1
    assert package_versions() == first
    for name in VERSIONED:
        try:
            assert first[name] == metadata.version(name)
        except metadata.PackageNotFoundError:
            assert first[name] == "not installed"


def test_file_sha256_is_read_again_when_the_file_changes(tmp_path):
    path = tmp_path / "a.bin"
    path.write_bytes(b"one")
    before = file_sha256(path)
    path.write_bytes(b"two!")  # (another size: seen even where the modification time does not move)
    assert file_sha256(path) != before
    assert fmu_info.file_sha256(path) == __import__("hashlib").sha256(b"two!").hexdigest()


def test_the_versions_are_asked_again_when_a_distribution_changes_not_when_a_file_is_written(tmp_path, monkeypatch):
    from cosim.master import results

    folder = tmp_path / "site"
    folder.mkdir()
    monkeypatch.syspath_prepend(str(folder))
    before = results._environment_key()
    (folder / "result.csv").write_text("time\n")  # a run's output beside the script: not a package
    assert results._environment_key() == before
    (folder / "numpy-9.9.9.dist-info").mkdir()  # a package installed there (or upgraded: a new name)
    assert results._environment_key() != before
