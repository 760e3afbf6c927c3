"""A start that cannot work is loud (docs/third-party.md, "When a start fails"): a host Python
without scipy, an FMU without its resources, a GUID of another build. Each ends in one line that
names the cause and the fix, exit code 1 or 2, and no crash."""
import os
import subprocess
import sys
import zipfile

import pytest

from scenario_util import HELPERS, plant_step_document, write_scenario


def _run(path, **env):
    return subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(path)], capture_output=True,
                          text=True, env={**os.environ, **env})


def test_a_host_python_without_scipy_stops_the_run_naming_the_package_and_the_fix(built_fmus, tmp_path):
    """The FMUs run in the host's own Python; here a scipy that cannot be imported stands in for none."""
    fake = tmp_path / "no-scipy" / "scipy"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ModuleNotFoundError(\"No module named 'scipy'\", name='scipy')\n")
    doc = plant_step_document(built_fmus)
    doc["output"]["csv"] = str(tmp_path / "out.csv")
    result = _run(write_scenario(tmp_path, doc), PYTHONPATH=str(fake.parent))
    assert result.returncode == 1
    line = result.stderr.strip().splitlines()[-1]
    assert "No module named 'scipy'" in line and "python -m pip install scipy" in line
    assert "Traceback" not in result.stderr


def test_an_fmu_without_its_resources_is_refused_before_it_can_crash_the_host(built_fmus, tmp_path):
    broken = tmp_path / "RollerRig.fmu"
    with zipfile.ZipFile(built_fmus["RollerRig"]) as source, zipfile.ZipFile(broken, "w") as target:
        for item in source.infolist():
            if not item.filename.startswith("resources/"):
                target.writestr(item, source.read(item))
    doc = plant_step_document(built_fmus)
    doc["fmus"]["rig"]["path"] = str(broken)
    doc["output"]["csv"] = str(tmp_path / "out.csv")
    result = _run(write_scenario(tmp_path, doc))
    assert result.returncode == 2, result.stderr  # (pythonfmu 0.7 segfaults in fmi2Instantiate on it)
    assert "fmus.rig.path" in result.stderr and "without resources/slavemodule.txt" in result.stderr
    assert "rebuild it (cosim build)" in result.stderr


def test_a_wrong_guid_is_refused_by_the_native_fmu_naming_both(tmp_path, request):
    native = request.getfixturevalue("native_fmus")["RollerRig"]
    from fmpy import extract, read_model_description

    from cosim.errors import RunError
    from cosim.master.simulator import Simulator

    md = read_model_description(str(native))
    md.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(RunError, match=r"GUID \{00000000-0000-0000-0000-000000000000\} does not match"):
        Simulator("rig", md, extract(str(native)))


def test_in_fmpy_the_reason_reaches_a_logger_with_debug_logging_on(built_fmus, tmp_path):
    """fmpy's simulate_fmu instantiates with loggingOn = debug_logging (default False), and pythonfmu
    0.7 then passes no message at all: the run stops after one row, silently. With
    debug_logging=True the host's logger gets the FMU's line (docs/third-party.md)."""
    fake = tmp_path / "no-scipy" / "scipy"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ModuleNotFoundError(\"No module named 'scipy'\", name='scipy')\n")
    script = (
        "import sys\n"
        "from fmpy import simulate_fmu\n"
        "seen = []\n"
        "def logger(c, instance, status, category, message):\n"
        "    seen.append((status, message.decode()))\n"
        f"rows = simulate_fmu({str(built_fmus['ReadhesionController'])!r}, stop_time=0.001, step_size=1e-4,\n"
        "                    logger=logger, debug_logging=sys.argv[1] == 'on')\n"
        "print(len(rows), [m for s, m in seen if s >= 3][:1])\n")
    runs = {flag: subprocess.run([sys.executable, "-c", script, flag], capture_output=True, text=True,
                                 env={**os.environ, "PYTHONPATH": str(fake.parent)}) for flag in ("off", "on")}
    assert runs["off"].returncode == 0 and runs["off"].stdout.strip() == "2 []"
    assert runs["on"].returncode == 0 and "No module named 'scipy'" in runs["on"].stdout
    assert "pip install scipy" in runs["on"].stdout


def test_in_libcosim_and_ecos_the_host_python_without_scipy(built_fmus, tmp_path):
    """The paper scenario's SSP archive run with scipy unimportable: libcosim prints the FMU's line
    at error level and stops at the first step; Ecos goes on with the controller frozen (its
    command stays 0) and shows nothing, since it ignores a failed doStep (docs/third-party.md)."""
    from test_ssp import _export_and_run

    ssp, _ = _export_and_run(built_fmus, tmp_path, 0.01)
    fake = tmp_path / "no-scipy" / "scipy"
    fake.mkdir(parents=True)
    (fake / "__init__.py").write_text("raise ModuleNotFoundError(\"No module named 'scipy'\", name='scipy')\n")
    script = (
        "import sys\n"
        f"sys.path.insert(0, {str(HELPERS)!r})\n"
        "from third_party_hosts import run_in_ecos, run_in_libcosim\n"
        "run = run_in_libcosim if sys.argv[1] == 'libcosim' else run_in_ecos\n"
        f"frame = run({str(ssp)!r}, 0.01, 1e-4, ['controller.T_e_ref'])\n"
        "print('rows', len(frame), 'largest command', frame['controller.T_e_ref'].abs().max())\n")
    env = {**os.environ, "PYTHONPATH": str(fake.parent)}
    libcosim = subprocess.run([sys.executable, "-c", script, "libcosim"], capture_output=True, text=True, env=env)
    assert libcosim.returncode != 0 and "libcosim: a step failed" in libcosim.stderr
    shown = libcosim.stdout + libcosim.stderr  # (libcosim's log goes to standard output)
    assert "No module named 'scipy'" in shown and "pip install scipy" in shown
    try:
        from third_party_hosts import load_ecospy

        load_ecospy()
    except (ImportError, OSError) as exc:
        pytest.skip(f"ecospy: {exc}")
    ecos = subprocess.run([sys.executable, "-c", script, "ecos"], capture_output=True, text=True, env=env)
    assert ecos.returncode == 0 and "rows 101 largest command 0.0" in ecos.stdout
    assert "scipy" not in ecos.stdout + ecos.stderr
