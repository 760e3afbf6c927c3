"""The all-native loop (motor, rig and the C controller) in the third-party hosts: exported as
SSP with --native, its step inputs travelling with it in the C signal source (native/SignalSource.c),
and run by libcosim and by Ecos, each matching our master under the same coupling (Jacobi) within
1e-6 of every signal's range: through their Python bindings in processes without LD_PRELOAD or
PYTHONPATH, and through their C libraries (libcosimc, libecosc) in C programs with no Python in
the process or its environment (tests/c_host/libcosim_host.c, ecos_host.c). The FMUs link only
libc and libm (tests/native/test_native.py), where the plain C host also runs each of them."""
import os
import subprocess
import sys
import zipfile

import pandas as pd
import pytest

from scenario_util import HELPERS, PROJECT, paper_document, write_scenario
from third_party_hosts import assert_matches

STOP, STEP = 0.3, 1e-4
SIGNALS = ["rig.omega_motor", "rig.creepage", "rig.creep_force", "motor.T_e", "controller.T_e_ref",
           "controller.creepage_est", "controller.mu0_est", "controller.T_e_limit"]


@pytest.fixture(scope="module")
def exported(native_fmus, tmp_path_factory):
    """A speed step onto the low-adhesion rail, all native, exported with --native and run here under Jacobi."""
    folder = tmp_path_factory.mktemp("native-ssp")
    doc = paper_document(native_fmus)
    # the rig starts at 2 pi rad/s (the scenario's start) on dry rail; the rail turns wet at 10 ms and the
    # speed reference steps to 3 pi at 20 ms: step inputs, so the signal source travels with the archive
    doc["inputs"].update({"controller.omega_ref": {"steps": [[0.0, 6.283185307179586], [0.02, 9.42477796076938]]},
                          "rig.mu0": {"steps": [[0.0, 0.3], [0.01, 0.06]]}, "rig.B": 0.2})
    doc.update(stop_time=STOP, algorithm="jacobi")
    doc["output"].update(csv=str(folder / "ours.csv"), figures=[])
    path = write_scenario(folder, doc, "native.yaml")
    for args in (("export", path, "--format", "ssp", "--native", "--out", folder), ("run", "--quiet", path)):
        result = subprocess.run([sys.executable, "-m", "cosim.cli", *map(str, args)], capture_output=True, text=True)
        assert result.returncode == 0, result.stderr
    return folder / "paper-with-controller.ssp", pd.read_csv(folder / "ours.csv")


def _run_without_python_in_the_environment(host: str, ssp, folder) -> pd.DataFrame:
    out = folder / f"{host}.csv"
    script = (f"import sys; sys.path.insert(0, {str(HELPERS)!r}); import third_party_hosts; "
              f"third_party_hosts.run_in_{host}({str(ssp)!r}, {STOP!r}, {STEP!r}, {SIGNALS!r}).to_csv({str(out)!r}, "
              f"index=False)")
    env = {k: v for k, v in os.environ.items() if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME")}
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    return pd.read_csv(out)


def _assert_matches(theirs: pd.DataFrame, ours: pd.DataFrame) -> None:
    assert_matches(theirs, ours, SIGNALS, STOP, STEP)  # the wheel slipped: the controller had work


def test_the_archive_carries_only_native_fmus_the_signal_source_among_them(exported):
    ssp, _ = exported
    with zipfile.ZipFile(ssp) as archive:
        fmus = sorted(n for n in archive.namelist() if n.endswith(".fmu"))
        descriptions = [archive.read(n) for n in fmus]
    assert fmus == ["resources/ReadhesionController.fmu", "resources/RollerRig.fmu", "resources/SignalSource.fmu",
                    "resources/TractionMotor.fmu"]
    import io

    for blob in descriptions:
        with zipfile.ZipFile(io.BytesIO(blob)) as fmu:
            assert b"native C build" in fmu.read("modelDescription.xml")


def test_libcosim_runs_the_all_native_loop_as_our_master_does(exported, tmp_path):
    pytest.importorskip("libcosimpy")
    ssp, ours = exported
    _assert_matches(_run_without_python_in_the_environment("libcosim", ssp, tmp_path), ours)


def test_ecos_runs_the_all_native_loop_as_our_master_does(exported, tmp_path):
    from third_party_hosts import load_ecospy

    try:
        load_ecospy()
    except (ImportError, OSError) as exc:  # not installed, or its TBB library missing
        pytest.skip(f"ecospy: {exc}")
    ssp, ours = exported
    _assert_matches(_run_without_python_in_the_environment("ecos", ssp, tmp_path), ours)


def test_a_c_program_runs_the_all_native_loop_in_libcosim_with_no_python_anywhere(exported, native_fmus, tmp_path):
    """tests/c_host/libcosim_host.c: libcosim's C API (libcosimc, the library libcosimpy ships) in a
    C program whose environment is PATH=/nonexistent and LANG=C only."""
    import shutil
    from pathlib import Path

    from fmpy import read_model_description

    libcosimpy = pytest.importorskip("libcosimpy")
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    library = Path(libcosimpy.__file__).parent / "libcosimc" / "libcosimc.so"
    host = tmp_path / "libcosim_host"
    subprocess.run(["gcc", "-std=c11", "-Wall", "-Wextra", "-Werror", "-o", str(host),
                    str(PROJECT / "tests" / "c_host" / "libcosim_host.c"), "-ldl"], check=True)
    builds = {"controller": "ReadhesionController", "motor": "TractionMotor", "rig": "RollerRig"}
    specs = []
    for signal in SIGNALS:
        instance, variable = signal.split(".", 1)
        md = read_model_description(str(native_fmus[builds[instance]]))
        specs.append(f"{instance}={next(v.valueReference for v in md.modelVariables if v.name == variable)}")
    ssp, ours = exported
    steps = round(STOP / STEP)
    result = subprocess.run([str(host), str(library), str(ssp), str(steps), *specs], capture_output=True, text=True,
                            env={"PATH": "/nonexistent", "LANG": "C"}, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    rows = [[float(x) for x in line.split("\t")] for line in result.stdout.splitlines()]
    theirs = pd.DataFrame(rows, columns=SIGNALS).assign(time=[(k + 1) * STEP for k in range(len(rows))])
    _assert_matches(theirs, ours)


def test_a_c_program_runs_the_all_native_loop_in_ecos_with_no_python_anywhere(exported, tmp_path):
    """tests/c_host/ecos_host.c: Ecos's C API (libecosc, the library ecospy ships) in a C program whose
    environment is LANG=C, the library path of Intel TBB (which libecosc links) and a PATH of one
    folder holding only ``unzip`` (which libecosc runs to unpack the archive: "Failed to unzip
    contents" without it)."""
    import shutil
    import sys
    from pathlib import Path

    from third_party_hosts import load_ecospy

    try:
        ecospy = load_ecospy()
    except (ImportError, OSError) as exc:  # not installed, or its TBB library missing
        pytest.skip(f"ecospy: {exc}")
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    library = Path(ecospy.__file__).parent / "binaries" / "libecosc.so"
    tbb = Path(sys.prefix) / "lib"
    if not (tbb / "libtbb.so.12").exists() or shutil.which("unzip") is None:
        pytest.skip("needs libtbb.so.12 (the tbb wheel) beside ecospy, and unzip")
    tools = tmp_path / "bin"
    tools.mkdir()
    (tools / "unzip").symlink_to(shutil.which("unzip"))
    host = tmp_path / "ecos_host"
    subprocess.run(["gcc", "-std=c11", "-Wall", "-Wextra", "-Werror", "-o", str(host),
                    str(PROJECT / "tests" / "c_host" / "ecos_host.c"), "-ldl"], check=True)
    ssp, ours = exported
    ids = [s.replace(".", "::", 1) for s in SIGNALS]
    result = subprocess.run([str(host), str(library), str(ssp), repr(STEP), str(round(STOP / STEP)), *ids],
                            capture_output=True, text=True, timeout=600,
                            env={"PATH": str(tools), "LANG": "C", "LD_LIBRARY_PATH": str(tbb)})
    assert result.returncode == 0, result.stderr[-3000:]
    rows = [[float(x) for x in line.split("\t")] for line in result.stdout.splitlines() if line[:1] in "-0123456789"]
    theirs = pd.DataFrame(rows, columns=SIGNALS).assign(time=[(k + 1) * STEP for k in range(len(rows))])
    _assert_matches(theirs, ours)
