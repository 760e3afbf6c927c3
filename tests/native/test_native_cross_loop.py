"""The paper scenario's three native FMUs on other platforms, on the paper scenario's own inputs
(docs/third-party.md, "Platforms and FMI versions"). tests/c_host/closed_loop.c, a small C master,
runs them together in closed loop (the scenario's connections, Gauss-Seidel controller, motor, rig
at its 1e-4 s step, its input step tables: tests/native/closed_loop_spec.py) and each alone on the inputs
our master gave it in its run (replayed from our master's CSV). Built with gcc it gives on this
machine our master's outputs to the bit; built by the cross toolchain for ARM64 Linux (run under
qemu-aarch64) and for Windows (under wine) it gives linux64's to the bit, as do Zig's linux64
binaries, and so does gcc's build with glibc's variants for a CPU without fused multiply-add: the
FMUs compute their elementary functions themselves (traction_physics/elementary.py). The whole scenario, 3.5 s: the three friction phases and the slips the
controller handles at 2.0 s and 2.5 s.
"""
import os
import shutil
import subprocess
import zipfile

import pytest

from closed_loop_spec import as_written, loop_spec, read_csv, replay_spec
from cosim.fmu import cross_build
from cosim.fmu.c_flags import CFLAGS
from cosim.fmu.native_build import fmi_headers
from cosim.master.run import run_scenario
from cosim.scenario.load import load_scenario
from scenario_util import PROJECT, paper_document, write_scenario
from test_native_cross import ARM64_ROOT, wine

TICKS = 35_000  # the whole scenario: 3.5 s at 1e-4 s
INSTANCES = ("controller", "motor", "rig")
SPECS = ("loop", *INSTANCES)  # the closed loop, and each FMU alone on its recorded inputs
#: the C flags of an executable: c_flags.CFLAGS but those of a shared library
MASTER_FLAGS = [f for f in CFLAGS if f not in ("-shared", "-fPIC", "-fvisibility=hidden")] + [
    "-Werror", f"-I{fmi_headers()}", str(PROJECT / "tests" / "c_host" / "closed_loop.c")]


class Paper:
    """Our master's run of the paper scenario on gcc's binaries, every variable of the three
    recorded; the scenario as loaded; and ``folder(build, fmus)``: the FMUs of a build unpacked
    into a folder an instance, beside the specs of the closed loop and of each FMU alone."""

    def __init__(self, root, native_fmus):
        self.root = root
        doc = paper_document(native_fmus)
        doc["output"].update(csv=str(root / "ours.csv"), variables=[f"{name}.*" for name in INSTANCES])
        path = write_scenario(root, doc, "paper.yaml")
        assert run_scenario(path).status.completed
        self.scenario = load_scenario(path, build=False)
        self.rows = read_csv(root / "ours.csv")

    def folder(self, build: str, fmus: dict):
        folder = self.root / build
        if folder.is_dir():
            return folder
        uris = {}
        for name, instance in self.scenario.fmus.items():
            with zipfile.ZipFile(fmus[instance.model_description.coSimulation.modelIdentifier]) as archive:
                archive.extractall(folder / name)
            uris[name] = (folder / name / "resources").as_uri()
        (folder / "loop.spec").write_text(loop_spec(self.scenario, TICKS, uris))
        for name in INSTANCES:
            (folder / f"{name}.spec").write_text(replay_spec(self.scenario, name, self.rows, TICKS, uris))
        return folder


@pytest.fixture(scope="module")
def paper(native_fmus, tmp_path_factory):
    return Paper(tmp_path_factory.mktemp("paper-loop"), native_fmus)


def _run(master, folder, spec: str) -> bytes:
    """closed_loop SPEC OUT in the build's folder (its specs name the FMUs' folders from there)."""
    command, env = master
    out = folder / f"{spec}.{os.path.basename(command[-1])}.out"
    result = subprocess.run([*command, f"{spec}.spec", out.name], cwd=folder, env=env, capture_output=True,
                            text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-2000:]
    return out.read_bytes()


def _compile(command, output) -> None:
    result = subprocess.run([str(c) for c in command] + ["-o", str(output)], capture_output=True, text=True)
    assert result.returncode == 0 and not result.stderr.strip(), result.stderr  # and no warning


@pytest.fixture(scope="module")
def gcc_master(tmp_path_factory):
    """closed_loop.c built by gcc for this machine (linux64)."""
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    master = tmp_path_factory.mktemp("gcc-master") / "closed_loop"
    _compile(["gcc", *MASTER_FLAGS, "-ldl"], master)
    return [str(master)], None


@pytest.fixture(scope="module")
def reference(paper, native_fmus, gcc_master):
    """Each spec's output on gcc's linux64 binaries: what every other build must give."""
    folder = paper.folder("gcc", native_fmus)
    return {spec: _run(gcc_master, folder, spec) for spec in SPECS}


def test_the_c_master_gives_our_masters_outputs_to_the_bit(paper, reference):
    lines = reference["loop"].decode().splitlines()
    assert len(lines) == TICKS + 1 and len(lines[0].split()) == 1 + 41  # every output of the three
    assert lines == as_written(paper.scenario, list(INSTANCES), paper.rows, TICKS)
    assert max(paper.rows["controller.readhesion_active"]) == 1.0  # the run holds the controller's slips


@pytest.mark.parametrize("name", INSTANCES)
def test_each_fmu_alone_on_the_inputs_our_master_gave_it_gives_its_outputs_to_the_bit(paper, reference, name):
    assert reference[name].decode().splitlines() == as_written(paper.scenario, [name], paper.rows, TICKS)


@pytest.mark.parametrize("change, message", [
    (lambda spec: spec + "frob 1\n", "unknown directive 'frob'"),
    (lambda spec: spec.replace("table rig 3 3fe199999999999a", "table rig 3 0.55", 1),
     "table INIT: expected the 16 hex digits of a double, got '0.55'"),
    (lambda spec: spec[:spec.index(" 12000 ")], "ends where table TICK was expected"),
    (lambda spec: spec.replace("init 3 rig", "init 3 wheel", 1), "init N NAME...: 'wheel' is not an fmu named before it"),
], ids=["directive", "double", "truncated", "instance"])
def test_a_wrong_spec_is_one_line_naming_the_file_and_what_was_expected(paper, native_fmus, gcc_master, change,
                                                                         message):
    folder = paper.folder("gcc", native_fmus)
    (folder / "wrong.spec").write_text(change((folder / "loop.spec").read_text()))
    result = subprocess.run([*gcc_master[0], "wrong.spec", "wrong.out"], cwd=folder, capture_output=True, text=True)
    assert result.returncode == 2 and result.stderr == f"closed_loop: wrong.spec: {message}\n"


@pytest.fixture(scope="module")
def cross_folder(paper, cross_fmus):
    return paper.folder("cross", cross_fmus)


@pytest.mark.parametrize("spec", SPECS)
def test_zigs_linux64_binaries_give_gccs_outputs_to_the_byte(cross_folder, gcc_master, reference, spec):
    assert _run(gcc_master, cross_folder, spec) == reference[spec]


@pytest.fixture(scope="module")
def arm64_master(cross_fmus, tmp_path_factory):
    """closed_loop.c built by the cross toolchain for ARM64 Linux, run under qemu-user."""
    if shutil.which("qemu-aarch64") is None or not ARM64_ROOT.is_dir():
        pytest.skip("needs qemu-user and libc6-arm64-cross (README: cross builds)")
    master = tmp_path_factory.mktemp("arm64-master") / "closed_loop"
    _compile([*cross_build.zig(), "cc", "-target", cross_build.LINUX_ARM, *MASTER_FLAGS, "-ldl"], master)
    return ["qemu-aarch64", "-L", str(ARM64_ROOT), str(master)], None


@pytest.mark.parametrize("spec", SPECS)
def test_the_arm64_binaries_under_qemu_give_linux64s_outputs_to_the_bit(cross_folder, arm64_master, reference,
                                                                        spec):
    assert _run(arm64_master, cross_folder, spec) == reference[spec]


@pytest.fixture(scope="module")
def windows_master(cross_fmus, tmp_path_factory):
    """closed_loop.c built by the cross toolchain for Windows, run under wine."""
    folder = tmp_path_factory.mktemp("windows-master")
    command, env = wine(folder)
    _compile([*cross_build.zig(), "cc", "-target", cross_build.WINDOWS, *MASTER_FLAGS], folder / "closed_loop.exe")
    return [command, str(folder / "closed_loop.exe")], env


@pytest.mark.parametrize("spec", SPECS)
def test_the_windows_binaries_under_wine_give_linux64s_outputs_to_the_bit(cross_folder, windows_master, reference,
                                                                         spec):
    assert _run(windows_master, cross_folder, spec) == reference[spec]


#: glibc's tunable that makes x86-64 glibc take the variants of its functions for a CPU without
#: fused multiply-add and AVX2 (which differ from the others in the last bit in about 0.07 % of
#: cos, sin, exp and pow arguments)
NO_FMA = {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA"}


@pytest.mark.parametrize("spec", SPECS)
def test_the_outputs_do_not_depend_on_the_cpus_fused_multiply_add(paper, native_fmus, gcc_master, reference, spec):
    """the FMUs call no elementary function of the C library (traction_physics/elementary.py), so
    glibc's variants for another CPU change nothing: before, the closed loop departed at tick 258"""
    folder = paper.folder("gcc", native_fmus)
    assert _run((gcc_master[0], {**os.environ, **NO_FMA}), folder, spec) == reference[spec]
