"""The native (C) motor and rig: software-in-the-loop twins of the Python models.

Back-to-back with the Python FMUs on the paper scenario; the same model description;
no Python in the binary; in a plain C host, in libcosim and under the sanitizers; a
source FMU that fmpy rebuilds; the build's errors. The FMU-level tests of both
builds are the shared ones (``plant_fmus`` in conftest.py).
"""
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pandas as pd
import pytest
from fmpy import read_model_description

from cosim.errors import InputError
from cosim.fmu.native_build import NATIVE_BUILDS, NATIVE_FMU_NAMES, build_native, built_native_digest, native_source_dir
from cosim.master.run import run_scenario
from cosim.scenario.load import load_scenario
from fmu_util import LoadedFmu
from native_lib import BARE_ENV, SANITIZER_ENV, SANITIZERS, compile_host, needs_compiler, worst_column_difference
from scenario_util import HELPERS, PROJECT, plant_step_document, write_scenario

H = 1e-4
#: what a step of each model is driven with in the hosts below (the plant-step case's values)
DRIVE = {
    "TractionMotor": {"T_e_ref": 250.0, "omega_motor": 6.283185307179586},
    "RollerRig": {"T_e": 300.0, "T_e_mean": 300.0, "T_e_start": 300.0, "mu0": 0.06, "B": 0.2},
    "ReadhesionController": {"omega_ref": 6.283185307179586, "omega_motor": 6.28, "i_a": 13.85, "i_b": -6.9,
                             "i_c": -6.95, "u_a": 50.0, "u_b": -25.0, "u_c": -25.0},
    "OracleController": {"omega_ref": 6.283185307179586, "omega_motor": 6.28, "creepage": -0.08, "mu": 0.05},
}
OUTPUT = {"TractionMotor": "T_e", "RollerRig": "creepage", "ReadhesionController": "T_e_ref",
          "OracleController": "T_e_ref"}


def _cosim(*args, **kwargs):
    return subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True,
                          **kwargs)


@needs_compiler
def test_paper_scenario_on_the_native_plant_matches_the_python_plant_within_1e_9_of_range(paper_study):
    root = paper_study.parent
    result = _cosim("run", root / "scenarios" / "paper-with-controller.yaml", "--native-plant", "--quiet")
    assert result.returncode == 0, result.stderr
    python = pd.read_csv(paper_study / "paper-with-controller.csv")
    native = pd.read_csv(paper_study / "paper-with-controller-native-plant.csv")
    worst, column = worst_column_difference(python, native)
    # measured: every signal bit for bit since the C takes CPython's hypot (py_hypot); with
    # libm's it was 5.6e-13 of range in motor.psi_r (docs/native.md)
    assert worst <= 1e-9, (column, worst)
    identical = [c for c in python.columns if python[c].equals(native[c])]
    assert len(identical) >= len(python.columns) - 1, set(python.columns) - set(identical)
    assert native["rig.creepage"].abs().max() > 0.04  # the run went through the slip episodes


@pytest.mark.parametrize("name", NATIVE_FMU_NAMES)
def test_native_fmu_declares_the_python_fmus_variables(built_fmus, native_fmus, name):
    python, native = read_model_description(built_fmus[name]), read_model_description(native_fmus[name])

    def table(md):
        return [(v.name, v.valueReference, v.type, v.causality, v.variability, v.unit, v.description, v.start)
                for v in md.modelVariables]

    assert table(native) == table(python)
    assert native.coSimulation.modelIdentifier == python.coSimulation.modelIdentifier == name
    assert native.guid != python.guid
    assert [u.name for u in native.unitDefinitions] == [u.name for u in python.unitDefinitions]
    assert native.version.endswith(f"+native.{built_native_digest(native_fmus[name])}")
    sources = native.buildConfigurations[0].sourceFileSets[0].sourceFiles
    physics = {"RollerRig": "traction_physics/mechanics.c", "OracleController": "traction_physics/oracle.c"}.get(
        name, "traction_physics/machine.c")
    assert f"{name}.c" in sources and "fmu_shell.c" in sources and physics in sources
    with zipfile.ZipFile(native_fmus[name]) as archive:
        names = archive.namelist()
    assert all(f"sources/{f}" in names for f in sources) and f"binaries/linux64/{name}.so" in names


@pytest.mark.parametrize("name", NATIVE_BUILDS)
def test_native_library_links_nothing_of_python(native_fmus, signal_sources, name, tmp_path):
    if shutil.which("readelf") is None:
        pytest.skip("needs readelf")
    with zipfile.ZipFile({**native_fmus, "SignalSource": signal_sources["native"]}[name]) as archive:
        library = Path(archive.extract(f"binaries/linux64/{name}.so", tmp_path))
    dynamic = subprocess.run(["readelf", "-d", str(library)], capture_output=True, text=True, check=True).stdout
    needed = [line.split("[")[1].rstrip("]") for line in dynamic.splitlines() if "(NEEDED)" in line]
    assert needed and all(lib.startswith(("libm.so", "libc.so")) for lib in needed), needed
    symbols = subprocess.run(["readelf", "--dyn-syms", "-W", str(library)], capture_output=True, text=True,
                             check=True).stdout
    exported = {line.split()[-1] for line in symbols.splitlines() if " GLOBAL " in line and " UND " not in line}
    assert "fmi2DoStep" in exported and "fmi2Instantiate" in exported
    assert not any(s.startswith("tp_") for s in exported), "the physics is internal to the library"
    assert not any("Py" in s for s in symbols.split())


# ---- in a host that is not Python ----------------------------------------------------

def _host_args(host, fmu_dir: Path, name: str, md, steps: int, output=None, inputs=None):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    output_vr = vr[OUTPUT[name]] if output is None else output
    drive = inputs or DRIVE[name]
    return [str(host), str(fmu_dir / "binaries" / "linux64" / f"{name}.so"), (fmu_dir / "resources").as_uri(),
            md.guid, str(steps), repr(H), str(output_vr), *(f"{vr[n]}={v!r}" for n, v in drive.items())]


@pytest.mark.parametrize("name", NATIVE_FMU_NAMES)
def test_a_c_program_runs_the_native_fmu_with_no_python_anywhere(native_fmus, name, tmp_path):
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    host = compile_host(tmp_path)
    md = read_model_description(native_fmus[name])
    with zipfile.ZipFile(native_fmus[name]) as archive:
        archive.extractall(tmp_path / "fmu")
    result = subprocess.run(_host_args(host, tmp_path / "fmu", name, md, 30), capture_output=True, text=True,
                            env=BARE_ENV)
    assert result.returncode == 0, result.stderr
    from_c = [float(line) for line in result.stdout.split()]
    loaded = LoadedFmu(native_fmus[name], inputs=DRIVE[name])
    from_fmpy = []
    for k in range(30):
        loaded.set(**DRIVE[name])
        loaded.time = k * H  # the communication points as the host computes them (not summed)
        assert loaded.step(H) == 0
        from_fmpy.append(loaded.get(OUTPUT[name])[0])
    loaded.close()
    assert from_c == from_fmpy and from_c[0] != from_c[-1]


@needs_compiler
def test_native_fmus_pass_their_c_host_runs_under_address_and_undefined_behaviour_sanitizers(tmp_path):
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    flags = SANITIZERS
    host = compile_host(tmp_path, flags)
    env = SANITIZER_ENV
    for name in NATIVE_FMU_NAMES:
        fmu, _ = build_native(name, tmp_path / "sanitized", extra_flags=flags)
        md = read_model_description(fmu)
        folder = tmp_path / f"{name}-fmu"
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(folder)
        runs = [  # a normal run; a non-finite input (the failure path); an unknown value reference
            (_host_args(host, folder, name, md, 200), 0),
            (_host_args(host, folder, name, md, 5, inputs={**DRIVE[name], next(iter(DRIVE[name])): float("nan")}), 1),
            (_host_args(host, folder, name, md, 5, output=9999), 1),
        ]
        for args, expected in runs:
            result = subprocess.run(args, capture_output=True, text=True, env=env)
            assert result.returncode == expected, (name, args[-3:], result.stderr)
            assert "Sanitizer" not in result.stderr and "runtime error" not in result.stderr, result.stderr


def test_libcosim_runs_the_native_plant_as_our_master_does(native_fmus, tmp_path):
    """The plant alone (motor, rig; torque command an input), exported and run by libcosim
    in a process whose environment has no LD_PRELOAD and no PYTHONPATH."""
    pytest.importorskip("libcosimpy")
    doc = plant_step_document(native_fmus | {"ReadhesionController": None}, algorithm="jacobi", stop_time=0.01)
    doc["fmus"] = {k: v for k, v in doc["fmus"].items() if k != "controller"}
    doc["order"] = ["motor", "rig"]
    doc["connections"] = [c for c in doc["connections"] if "controller" not in str(c)]
    doc["connections"][-1] = {"from": "rig.omega_motor", "to": "motor.omega_motor"}
    doc["inputs"] = {k: v for k, v in doc["inputs"].items() if not k.startswith("controller")}
    doc["inputs"]["motor.T_e_ref"] = {"steps": [[0.0, 0.0], [0.002, 400.0]]}
    doc["output"] = {"interval": H, "variables": ["rig.omega_*", "rig.creepage", "motor.T_e"]}
    path = write_scenario(tmp_path, doc)
    ours = run_scenario(path, progress=False).csv
    from cosim.interop.export import export_osp

    export_osp(load_scenario(path), tmp_path / "osp")
    script = (f"import sys; sys.path.insert(0, {str(HELPERS)!r}); "
              f"from third_party_hosts import run_osp_in_libcosim; from pathlib import Path; "
              f"run_osp_in_libcosim(Path({str(tmp_path / 'osp')!r}), 0.01).to_csv({str(tmp_path / 'lc.csv')!r}, "
              f"index=False)")
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH")}
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env)
    assert result.returncode == 0, result.stderr
    compared = _cosim("compare", ours, tmp_path / "lc.csv", "--rel-tolerance", "1e-4", "--abs-tolerance", "1e-5",
                      "--signals", "rig.*", "--signals", "motor.T_e")
    assert compared.returncode == 0, compared.stdout
    assert pd.read_csv(ours)["motor.T_e"].max() > 300.0  # the torque step went through


# ---- the source FMU and the build ------------------------------------------------------

def test_fmpy_rebuilds_the_binary_from_the_sources_inside_the_fmu(native_fmus, tmp_path):
    if shutil.which("cmake") is None:
        pytest.skip("needs cmake")
    from fmpy.build import build_platform_binary

    name = "RollerRig"
    folder = tmp_path / "unzipped"
    with zipfile.ZipFile(native_fmus[name]) as archive:
        archive.extractall(folder)
    shutil.rmtree(folder / "binaries")  # a source FMU: what a user on another platform starts from
    (tmp_path / "build").mkdir()
    build_platform_binary(folder, build_dir=tmp_path / "build")
    assert (folder / "binaries" / "linux64" / f"{name}.so").is_file()
    rebuilt = LoadedFmu(native_fmus[name], inputs=DRIVE[name], unzip_dir=str(folder))
    shipped = LoadedFmu(native_fmus[name], inputs=DRIVE[name])
    try:
        for _ in range(20):
            assert rebuilt.step(H) == 0 and shipped.step(H) == 0
        assert rebuilt.get(*rebuilt.outputs()) == shipped.get(*shipped.outputs())
    finally:
        rebuilt.close()
        shipped.close()


@needs_compiler
def test_native_build_skips_up_to_date_fmus_and_rebuilds_when_a_c_source_changes(tmp_path):
    native = tmp_path / "native"
    shutil.copytree(native_source_dir(), native, ignore=shutil.ignore_patterns("__pycache__"))
    first, built = build_native("RollerRig", tmp_path / "out", native_dir=native)
    assert built
    assert build_native("RollerRig", tmp_path / "out", native_dir=native) == (first, False)
    polach = native / "traction_physics" / "polach.c"
    polach.write_text(polach.read_text() + "\n/* changed */\n")
    _, rebuilt = build_native("RollerRig", tmp_path / "out", native_dir=native)
    assert rebuilt and built_native_digest(first) != ""


def test_no_c_compiler_is_a_one_line_error_naming_the_fix(tmp_path):
    env = {**os.environ, "PATH": str(tmp_path), "CC": ""}
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "build", "--native", "--out", str(tmp_path)],
                            capture_output=True, text=True, env=env)
    assert result.returncode != 0
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "no C compiler found" in lines[0] and "apt install gcc" in lines[0], result.stderr
    assert not list(tmp_path.glob("native/*.fmu"))


def test_a_name_without_a_native_build_is_refused(tmp_path):
    result = _cosim("build", "--native", "Dahlquist", "--out", tmp_path)  # (a Reference FMU, built otherwise)
    assert result.returncode != 0 and "'Dahlquist' has no native build" in result.stderr
    with pytest.raises(InputError, match="has no native build"):
        build_native("Dahlquist", tmp_path)
    result = _cosim("build", "--native", "--fmi3", "SignalSource", "--out", tmp_path)  # its tables are Strings
    assert result.returncode != 0 and "'SignalSource' has no FMI 3.0 build" in result.stderr
    with pytest.raises(InputError, match="SignalSource has no FMI 3.0 build"):
        build_native("SignalSource", tmp_path, fmi_version=3)


@needs_compiler
@pytest.mark.parametrize("option, overrides, native, suffix", [
    ("--native", {"native": True}, {"motor", "rig", "controller"}, "native"),
    ("--native-plant", {"native_plant": True}, {"motor", "rig"}, "native-plant"),
])
def test_a_native_option_takes_its_native_builds_and_names_its_results_and_a_studys(tmp_path, option, overrides,
                                                                                    native, suffix):
    from cosim.scenario.model import Overrides
    from cosim.sweep.study import _for_builds, _load

    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")
    loaded = load_scenario(tmp_path / "scenarios" / "plant-step.yaml", Overrides(**overrides))
    assert {name for name, fmu in loaded.fmus.items() if fmu.path.parent.name == "native"} == native
    assert {fmu.path.parent.name for fmu in loaded.fmus.values()} <= {"native", "fmus"}
    assert loaded.output.csv.name == f"plant-step-{suffix}.csv"
    # a study's every file (issue 27: --native was refused for a study): a run's own csv, figures, report
    study = _for_builds(_load(tmp_path / "scenarios" / "line-speed-study.yaml"), Overrides(**overrides).build_suffix)
    assert study["runs"]["without control"]["csv"] == f"../results/line-speed-without-control-{suffix}.csv"
    assert [f["file"] for f in study["figures"]] == [f"../results/line-speed/train-speed-{suffix}.png",
                                                    f"../results/line-speed/creepage-{suffix}.png"]
    assert study["report"]["folder"] == f"../results/line-speed-{suffix}"


@needs_compiler
def test_a_study_runs_on_the_native_builds_beside_its_python_results(paper_study_native):
    """Issue 27: `cosim run STUDY --native` was refused, so a study's report took the Python runs' time."""
    results, stdout, before = paper_study_native
    assert all(path.read_bytes() == data for path, data in before.items())  # the Python study's, as they were
    ran = [line for line in stdout.splitlines() if line.startswith("  ran: ")]
    assert len(ran) == 3 and all("controller native (C), motor native (C), rig native (C);" in r for r in ran), ran
    for name in ("paper-without-controller", "paper-method", "paper-with-controller"):
        assert pd.read_csv(results / f"{name}-native.csv")["time"].iloc[-1] == pytest.approx(3.5)
    # the robust controller and the plant are bit for bit (docs/native.md): the same CSV to the byte
    assert (results / "paper-with-controller-native.csv").read_bytes() == \
        (results / "paper-with-controller.csv").read_bytes()
    assert (results / "paper" / "fig12-creepage-native.png").exists()
    report = (results / "paper-native" / "report.md").read_text()
    assert "Computed from `../paper-without-controller-native.csv` and `../paper-with-controller-native.csv`" in report


@needs_compiler
@pytest.mark.slow  # 11 s: the line-speed runs of tests/line_speed stay
def test_the_line_speed_study_runs_on_the_native_builds_alone_with_its_report(tmp_path):
    """Only fmus/native/ built (no Python rig to read the report's parameters from): the report
    takes the rig's parameters from the FMU the run loaded."""
    shutil.copytree(PROJECT / "scenarios", tmp_path / "scenarios")
    result = _cosim("run", "--quiet", "--native", tmp_path / "scenarios" / "line-speed-study.yaml")
    assert result.returncode == 0, result.stderr
    assert not list((tmp_path / "fmus").glob("*.fmu"))  # (nothing of Python built)
    results = tmp_path / "results"
    assert {p.name for p in results.glob("*.csv")} == {"line-speed-native.csv",
                                                       "line-speed-without-control-native.csv"}
    assert "adhesion" in (results / "line-speed-native" / "report.md").read_text()
    assert (results / "line-speed" / "creepage-native.png").exists()
