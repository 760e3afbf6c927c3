"""The FMI 3.0 builds of the native FMUs (``cosim build --native --fmi3``, docs/native.md "FMI 3.0").

The same C model and shell as the FMI 2.0 build behind FMI 3.0's functions: fmpy validates
the model and build descriptions; the variables are the FMI 2.0 build's, typed as FMI 3.0
names them; the binary exports FMI 3.0's functions and nothing else; on the paper scenario's
recorded inputs fmpy's simulate_fmu gets the same outputs to the bit from both builds; and
misuse (a wrong token, a bad value reference or type, a call in the wrong state) is refused
with a message naming it, as in the FMI 2.0 build, also from a plain C host (33 cases, plain and
under ASan/UBSan).
"""
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pandas as pd
import pytest
import yaml
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.model_description import read_build_description
from fmpy.validation import validate_fmu

from cosim.fmu.native_build import NATIVE_FMU_NAMES, build_all_native, build_native, fmi_headers
from cosim.master.run import run_scenario
from scenario_util import PROJECT, write_scenario

PAPER = PROJECT / "scenarios" / "paper-with-controller.yaml"
PAPER_FMUS = ("ReadhesionController", "TractionMotor", "RollerRig")
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}


@pytest.fixture(scope="module")
def fmi3_fmus(native_fmus, tmp_path_factory):
    """The FMI 3.0 native FMUs, built from the working tree (after the FMI 2.0 ones: their compiler check)."""
    out = tmp_path_factory.mktemp("native-fmi3")
    return {path.stem: path for path, _ in build_all_native(out, fmi_version=3)}


def test_the_command_builds_fmi3_fmus_into_their_own_folder(tmp_path):
    command = [sys.executable, "-m", "cosim.cli", "build", "--native", "--fmi3", "TractionMotor", "--out", tmp_path]
    first = subprocess.run(command, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    fmu = tmp_path / "native-fmi3" / "TractionMotor.fmu"
    assert f"{fmu}  built" in first.stdout
    assert read_model_description(fmu).fmiVersion == "3.0"
    with zipfile.ZipFile(fmu) as archive:
        assert "binaries/x86_64-linux/TractionMotor.so" in archive.namelist()
    assert not (tmp_path / "native").exists()  # the FMI 2.0 build's folder is left alone
    again = subprocess.run(command, capture_output=True, text=True)
    assert f"{fmu}  up to date" in again.stdout


@pytest.mark.parametrize("name", NATIVE_FMU_NAMES)
def test_fmpy_validates_the_model_and_build_descriptions(fmi3_fmus, name):
    assert validate_fmu(str(fmi3_fmus[name])) == []
    (configuration,) = read_build_description(str(fmi3_fmus[name]), validate=True)
    assert configuration.modelIdentifier == name
    with zipfile.ZipFile(fmi3_fmus[name]) as archive:
        files = set(archive.namelist())
    sources = [f for s in configuration.sourceFileSets for f in s.sourceFiles]
    assert f"{name}.c" in sources and "fmi3_functions.c" in sources and "fmi2_functions.c" not in sources
    assert all(f"sources/{f}" in files for f in sources)


@pytest.mark.parametrize("name", PAPER_FMUS)
def test_the_fmu_manipulation_toolboxs_checker_finds_them_fmi3_compliant(fmi3_fmus, name):
    fmutool = shutil.which("fmutool") or shutil.which("fmutool", path=str(Path(sys.executable).parent))
    if fmutool is None:
        pytest.skip("needs fmu-manipulation-toolbox (the test extra)")
    result = subprocess.run([fmutool, "-input", str(fmi3_fmus[name]), "-check"], capture_output=True, text=True)
    text = result.stdout + result.stderr
    assert result.returncode == 0, text
    assert "compliant with FMI-3.0" in text and "No semantic error against the FMI-3 standard" in text


def _variables(md, fmi3: bool):
    return [(v.name, v.valueReference, FMI3_TYPES[v.type] if not fmi3 else v.type, v.causality, v.variability,
             v.description, v.unit, v.start) for v in md.modelVariables if v.causality != "independent"]


@pytest.mark.parametrize("name", NATIVE_FMU_NAMES)
def test_the_fmi3_fmu_declares_the_fmi2_builds_variables(native_fmus, fmi3_fmus, name):
    md2, md3 = read_model_description(native_fmus[name]), read_model_description(fmi3_fmus[name])
    assert _variables(md3, True) == _variables(md2, False)
    (time,) = [v for v in md3.modelVariables if v.causality == "independent"]
    assert time.name == "time" and time.valueReference == len(md2.modelVariables)
    assert [u.variable.name for u in md3.outputs] == [u.variable.name for u in md2.outputs]
    with zipfile.ZipFile(fmi3_fmus[name]) as archive:
        cosim = ElementTree.fromstring(archive.read("modelDescription.xml")).find("CoSimulation").attrib
    assert md3.instantiationToken not in ("", md2.guid)  # its own build: a state of one is refused by the other
    assert {k: cosim.get(k) for k in ("canGetAndSetFMUState", "canSerializeFMUState", "hasEventMode",
                                      "canHandleVariableCommunicationStepSize")} == {
        "canGetAndSetFMUState": "true", "canSerializeFMUState": "true", "hasEventMode": "false",
        "canHandleVariableCommunicationStepSize": "true"}
    assert md3.defaultExperiment.stepSize == md2.defaultExperiment.stepSize


def _exports(library) -> set[str]:
    listing = subprocess.run(["nm", "-D", "--defined-only", str(library)], capture_output=True, text=True)
    assert listing.returncode == 0, listing.stderr
    return {line.split()[-1] for line in listing.stdout.splitlines() if line.strip()}


@pytest.mark.parametrize("name", PAPER_FMUS)
def test_the_binary_exports_every_fmi3_function_and_nothing_else(fmi3_fmus, name, tmp_path):
    header = (fmi_headers() / "fmi3Functions.h").read_text()
    declared = set(re.findall(r"^FMI3_Export fmi3\w+TYPE\s+(fmi3\w+);", header, re.MULTILINE))
    assert len(declared) > 70  # the header as FMI 3.0 has it (75 functions)
    with zipfile.ZipFile(fmi3_fmus[name]) as archive:
        archive.extract(f"binaries/x86_64-linux/{name}.so", tmp_path)
    assert _exports(tmp_path / "binaries" / "x86_64-linux" / f"{name}.so") == declared


def test_fmpy_rebuilds_the_binary_from_the_build_description(fmi3_fmus, tmp_path):
    if shutil.which("cmake") is None:
        pytest.skip("needs cmake")
    from fmpy.build import build_platform_binary

    folder = tmp_path / "unzipped"
    with zipfile.ZipFile(fmi3_fmus["RollerRig"]) as archive:
        archive.extractall(folder)
    shutil.rmtree(folder / "binaries")  # a source FMU: what a user on another platform starts from
    (tmp_path / "build").mkdir()
    build_platform_binary(folder, build_dir=tmp_path / "build")
    assert (folder / "binaries" / "x86_64-linux" / "RollerRig.so").is_file()
    drive = {"T_e": 300.0, "T_e_mean": 300.0, "T_e_start": 300.0}
    runs = [simulate_fmu(str(fmu), stop_time=2e-3, step_size=1e-4, start_values=drive)
            for fmu in (fmi3_fmus["RollerRig"], folder)]  # the shipped binary, the rebuilt one
    assert all(np.array_equal(runs[0][n], runs[1][n]) for n in runs[0].dtype.names)
    assert len(np.unique(runs[0]["omega_motor"])) > 1


# ---- the paper scenario: the same outputs to the bit ------------------------------------

@pytest.fixture(scope="module")
def paper_inputs(native_fmus, tmp_path_factory):
    """paper-with-controller.yaml run by our master on the FMI 2.0 native FMUs, every variable of
    every FMU recorded at every step: (the result, the scenario's document)."""
    folder = tmp_path_factory.mktemp("paper-fmi3")
    doc = yaml.safe_load(PAPER.read_text())
    for spec in doc["fmus"].values():
        spec["path"] = str(native_fmus[spec.pop("build")])
    doc["output"] = {"csv": str(folder / "paper.csv"), "interval": doc["fmus"]["controller"]["step"],
                     "variables": [f"{instance}.*" for instance in doc["fmus"]]}
    summary = run_scenario(write_scenario(folder, doc))
    assert summary.status.completed
    return pd.read_csv(folder / "paper.csv"), doc


def _replay(fmu, instance: str, result: pd.DataFrame, doc: dict):
    """simulate_fmu on one FMU with the inputs its instance had in the closed loop."""
    md = read_model_description(fmu)
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    signals = np.zeros(len(result), dtype=[("time", float)] + [(n, float) for n in inputs])
    signals["time"] = result["time"]
    for name in inputs:
        signals[name] = result[f"{instance}.{name}"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    spec = doc["fmus"][instance]
    return simulate_fmu(str(fmu), stop_time=doc["stop_time"], step_size=spec["step"], output_interval=spec["step"],
                        start_values=spec.get("parameters", {}), input=signals, output=outputs), outputs


@pytest.mark.parametrize("name", PAPER_FMUS)
def test_simulate_fmu_gives_the_fmi2_builds_outputs_to_the_bit_on_the_paper_scenario(native_fmus, fmi3_fmus,
                                                                                   paper_inputs, name):
    result, doc = paper_inputs
    instance = next(i for i, spec in doc["fmus"].items() if spec["path"] == str(native_fmus[name]))
    fmi2, outputs = _replay(native_fmus[name], instance, result, doc)
    fmi3, _ = _replay(fmi3_fmus[name], instance, result, doc)
    assert len(fmi2) == len(result)
    for output in outputs:
        assert np.array_equal(fmi2[output], fmi3[output], equal_nan=True), output
        # and the replay is the closed loop's trajectory, not a flat line
        assert len(np.unique(fmi3[output])) > 1 or result[f"{instance}.{output}"].nunique() == 1, output
    if name == "RollerRig":
        assert np.abs(fmi3["creepage"]).max() > 0.04  # through the slip episodes


# ---- misuse: refused with a message, as in the FMI 2.0 build ------------------------------

class Fmi3Instance:
    """An FMI 3.0 co-simulation instance through fmpy, its log captured."""

    def __init__(self, path, token=None):
        self.md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.fmu = FMU3Slave(guid=token or self.md.instantiationToken, unzipDirectory=extract(path),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="dut")
        self.fmu.instantiate(loggingOn=True, logMessage=self._log)

    def _log(self, env, status, category, message):
        self.messages.append((status, message.decode(errors="replace")))

    def errors(self):
        return [text for status, text in self.messages if status >= 3]

    def close(self):
        self.fmu.freeInstance()
        self.fmu.freeLibrary()


def test_a_wrong_instantiation_token_is_refused_with_a_message(fmi3_fmus):
    with pytest.raises(Exception):
        Fmi3Instance(fmi3_fmus["TractionMotor"], token="{not-this-build}")
    md = read_model_description(fmi3_fmus["TractionMotor"])
    messages = []
    fmu = FMU3Slave(guid="{not-this-build}", unzipDirectory=extract(fmi3_fmus["TractionMotor"]),
                    modelIdentifier="TractionMotor", instanceName="dut")
    with pytest.raises(Exception):
        fmu.instantiate(logMessage=lambda env, status, category, message: messages.append(message.decode()))
    assert any(f"instantiation token {{not-this-build}} does not match this binary's {md.instantiationToken}" in m
               for m in messages), messages
    fmu.freeLibrary()


def test_bad_references_types_counts_and_states_are_refused_and_named(fmi3_fmus):
    dut = Fmi3Instance(fmi3_fmus["RollerRig"])
    try:
        with pytest.raises(FMICallException):  # before initialisation
            dut.fmu.getFloat64([dut.vr["creepage"]])
        assert "fmi3GetFloat64 is not allowed in instantiated" in dut.errors()[-1]
        dut.fmu.enterInitializationMode(startTime=0.0)
        dut.fmu.exitInitializationMode()
        with pytest.raises(FMICallException):
            dut.fmu.getFloat64([9999])
        assert "no variable has value reference 9999" in dut.errors()[-1]
        integer = next(v for v in dut.md.modelVariables if v.type == "Int32")
        with pytest.raises(FMICallException):
            dut.fmu.getFloat64([integer.valueReference])
        assert f"variable {integer.name}" in dut.errors()[-1] and "not Float64" in dut.errors()[-1]
        with pytest.raises(FMICallException):
            dut.fmu.getFloat64([dut.vr["creepage"]], nValues=2)
        assert "2 values for 1 value references" in dut.errors()[-1]
        with pytest.raises(FMICallException):
            dut.fmu.setFloat64([dut.vr["F_N"]], [1.0])
        assert "parameter F_N is fixed; it cannot be set after initialisation" in dut.errors()[-1]
        with pytest.raises(FMICallException):
            dut.fmu.setFloat64([dut.vr["creepage"]], [0.5])
        assert "creepage is an output" in dut.errors()[-1]
        with pytest.raises(FMICallException):
            dut.fmu.enterEventMode()
        assert "hasEventMode is false" in dut.errors()[-1]
        dut.fmu.setFloat64([dut.vr["mu0"]], [0.3])  # an input may be set in step mode
        dut.fmu.doStep(0.0, 1e-4)
        assert dut.fmu.getFloat64([dut.vr["time"]]) == [1e-4]  # the independent variable
        dut.fmu.terminate()
        with pytest.raises(FMICallException):
            dut.fmu.doStep(1e-4, 1e-4)
        assert "fmi3DoStep is not allowed in terminated" in dut.errors()[-1]
    finally:
        dut.close()


def test_a_failed_step_is_discarded_names_the_input_and_asks_to_terminate(fmi3_fmus):
    from ctypes import byref

    from fmpy.fmi3 import fmi3Boolean, fmi3Float64

    dut = Fmi3Instance(fmi3_fmus["TractionMotor"])
    try:
        dut.fmu.enterInitializationMode(startTime=0.0)
        dut.fmu.exitInitializationMode()
        dut.fmu.setFloat64([dut.vr["T_e_ref"]], [float("nan")])
        event, terminate, early, last = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64(-1.0)
        status = dut.fmu.dll.fmi3DoStep(dut.fmu.component, fmi3Float64(0.0), fmi3Float64(1e-4), fmi3Boolean(True),
                                        byref(event), byref(terminate), byref(early), byref(last))
        assert status == 2 and terminate.value and not early.value and last.value == 0.0  # fmi3Discard
        assert "input T_e_ref is nan at t=0 s" in dut.errors()[-1] and dut.errors()[-1].startswith("dut: ")
    finally:
        dut.close()


# ---- the same misuse from a plain C host (tests/c_host/misuse3.c, misuse.c's FMI 3.0 twin) --------

def _misuse3(host, fmu, folder, env) -> dict[str, tuple[int, int, int]]:
    md = read_model_description(fmu)
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)

    from native_lib import misuse_references

    name = md.coSimulation.modelIdentifier
    (time,) = [v.valueReference for v in md.modelVariables if v.causality == "independent"]
    references = [*misuse_references(md, "Float64", ("Int32", "Boolean")), time]
    run = subprocess.run([str(host), str(folder / "binaries" / "x86_64-linux" / f"{name}.so"),
                          f"{folder / 'resources'}/", md.instantiationToken, *map(str, references)],
                         capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0, run.stderr
    assert "Sanitizer" not in run.stderr and "runtime error" not in run.stderr, run.stderr
    return {case: (int(status), int(logged), int(unchanged))
            for case, status, logged, unchanged in (line.split("\t") for line in run.stdout.splitlines())}


@pytest.mark.parametrize("sanitized", [False, True], ids=["plain", "asan-ubsan"])
def test_a_plain_c_host_gets_fmi3error_and_a_message_for_every_misuse(fmi3_fmus, tmp_path, sanitized):
    from native_lib import SANITIZER_ENV, SANITIZERS

    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    flags = SANITIZERS if sanitized else ()
    host = tmp_path / "misuse3"
    subprocess.run(["gcc", "-std=c11", "-Wall", "-Wextra", "-Werror", *flags, "-o", str(host),
                    str(PROJECT / "tests" / "c_host" / "misuse3.c"), f"-I{fmi_headers()}", "-ldl", "-lm"], check=True)
    for name in PAPER_FMUS:
        fmu = fmi3_fmus[name]
        if sanitized:
            fmu, _ = build_native(name, tmp_path / "sanitized", extra_flags=flags, fmi_version=3)
        results = _misuse3(host, fmu, tmp_path / name, SANITIZER_ENV)
        assert len(results) >= 30
        assert {case: r for case, r in results.items() if r != (3, 1, 1)} == {}, name  # fmi3Error, one message
