"""Conformance: each FMU driven through the FMI 2.0 state machine with wrong calls and bad
arguments (tests/fmus/conformance_probe.py: 30 cases, each in a fresh instance, in a process of its
own so that a crash is a result), the Python FMUs and the native plant. Every misuse is answered
by an error status and a logged message, nothing crashes, no output changes.

Where pythonfmu 0.7's C layer decides the returned status (docs/fmus.md, "Misuse"), the answer
is the logged message and the next fmi2DoStep's refusal: its get, set, setup and initialisation
calls return fmi2OK whatever the slave does, its doStep reports a refusal as fmi2Discard, and
a NULL or foreign FMU state is fmi2Fatal. A non-finite input is answered, by both builds, by the
next doStep, which names the input and the time.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from native_lib import C_HOSTS, SANITIZERS, misuse_references

PROBE = Path(__file__).resolve().parent / "conformance_probe.py"
DEFERRED = {"set Real NaN on an input", "set Real infinity on an input"}  # answered by the next doStep
PYTHONFMU_OK = {"get Real, unknown reference", "set Real, unknown reference", "get Integer, unknown reference",
                "set Integer, unknown reference", "get Boolean, unknown reference", "set Boolean, unknown reference",
                "get String, unknown reference", "set Real on an output", "set a fixed parameter in step mode",
                "get Real of a non-Real variable", "set Real of a non-Real variable",
                "setup experiment in step mode", "enter initialisation in step mode",
                "exit initialisation in step mode", "exit initialisation before entering it"}
PYTHONFMU_FATAL = {"set FMU state to null", "deserialise garbage as FMU state"}  # the C layer's own
ERROR = 3
FATAL = 4  # after it a host calls nothing more (FMI 2.0, 2.1.3): outputs are not read again


@pytest.fixture(scope="module")
def probed(built_fmus, request):
    """{(build, FMU): {case: result}}: the Python FMUs, and the native plant where it builds."""
    fmus = {("python", name): path for name, path in built_fmus.items()}
    try:
        fmus.update({("native", name): path for name, path in request.getfixturevalue("native_fmus").items()})
    except pytest.skip.Exception:
        pass
    return {key: _probe(key, path) for key, path in fmus.items()}


def _probe(key, path) -> dict:
    """Every case of the probe on one FMU; a process per run up to each fmi2Fatal (the probe's docstring)."""
    from conformance_probe import cases
    from fmpy import read_model_description

    results, names = {}, list(cases(read_model_description(str(path))))
    while len(results) < len(names):
        rest = [name for name in names if name not in results]
        run = subprocess.run([sys.executable, str(PROBE), str(path), *rest], capture_output=True, text=True,
                             timeout=600)
        assert run.returncode == 0, f"{key}: the probe crashed (rc {run.returncode}): {run.stderr[-2000:]}"
        results.update(json.loads(run.stdout))
    return results


def test_at_least_25_distinct_misuse_cases_on_every_fmu(probed):
    assert all(len(cases) >= 25 for cases in probed.values()), {k: len(v) for k, v in probed.items()}


def _answered(build: str, case: str, result: dict) -> str:
    """Why the FMU's answer to ``case`` falls short, or ""."""
    if result["outputs_unchanged"] is None:  # not read after fmi2Fatal
        fatal = build == "python" and case in PYTHONFMU_FATAL and result["status"] == FATAL
        return "" if fatal and result["errors_logged"] else f"status {result['status']} and no output read after it"
    if not result["outputs_unchanged"]:
        return "an output changed"
    if case in DEFERRED:
        if result["next_step"] is None or result["next_step"] < 2 or not result["next_step_errors"]:
            return f"the next doStep passed (status {result['next_step']}) or logged nothing"
        return ""
    if not result["errors_logged"]:
        return "nothing was logged at error level"
    if result["status"] >= ERROR:
        return ""
    if build == "python" and case in PYTHONFMU_OK and result["status"] == 0:
        refused = result["next_step"] is None or result["next_step"] >= 2
        return "" if refused else "pythonfmu returned fmi2OK and the next doStep passed"
    if build == "python" and case.startswith("do step") and result["status"] == 2:
        return ""  # pythonfmu reports a doStep that returns False as fmi2Discard
    return f"status {result['status']}"


def test_every_misuse_is_answered_by_an_error_and_a_message_and_changes_no_output(probed):
    short = {f"{build} {name}: {case}": why for (build, name), cases in probed.items()
             for case, result in cases.items() if (why := _answered(build, case, result))}
    assert short == {}


def test_the_native_plant_answers_every_immediate_misuse_with_fmi2error(probed):
    native = {key: cases for key, cases in probed.items() if key[0] == "native"}
    if not native:
        pytest.skip("no native build here")
    for key, cases in native.items():
        weaker = {case: r["status"] for case, r in cases.items() if case not in DEFERRED and r["status"] != ERROR}
        assert weaker == {}, key


def test_the_messages_name_the_call_and_the_rule(probed):
    cases = probed[("python", "RollerRig")]
    assert "no variable has value reference 999999" in cases["get Integer, unknown reference"]["errors_logged"][0]
    assert "the last step ended at t=0.0001 s" in cases["do step, a gap in the communication points"]["errors_logged"][0]
    assert "input T_e is nan" in cases["set Real NaN on an input"]["next_step_errors"][0]


# ---- the same misuse from a plain C host (no Python in the process) --------------------

def _misuse_host(folder: Path, flags=()) -> Path:
    import fmpy

    host = folder / "misuse"
    subprocess.run(["gcc", "-std=c11", "-Wall", "-Wextra", "-Werror", *flags, "-o", str(host),
                    str(C_HOSTS / "misuse.c"),
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-ldl", "-lm"], check=True)
    return host


def _misuse_in_c(host: Path, fmu: Path, folder: Path, env: dict) -> dict[str, tuple[int, int, int | None]]:
    """case -> (status, messages logged at error level, output unchanged: 1, 0, or None when not
    read); a case answered by fmi2Fatal ends its process (tests/c_host/misuse.c), the next one
    starts a new process."""
    import zipfile

    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    with zipfile.ZipFile(fmu) as archive:
        archive.extractall(folder)

    args = [str(host), str(folder / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"),
            (folder / "resources").as_uri(), md.guid,
            *map(str, misuse_references(md, "Real", ("Integer", "Boolean")))]
    results = {}
    while True:
        run = subprocess.run([*args, str(len(results))], capture_output=True, text=True, env=env, timeout=120)
        assert run.returncode == 0, run.stderr
        assert "Sanitizer" not in run.stderr and "runtime error" not in run.stderr, run.stderr
        lines = [line.split("\t") for line in run.stdout.splitlines()]
        results.update({case: (int(status), int(logged), None if unchanged == "-" else int(unchanged))
                        for case, status, logged, unchanged in lines})
        if not lines or int(lines[-1][1]) != FATAL:
            return results


@pytest.mark.parametrize("sanitized", [False, True], ids=["plain", "asan-ubsan"])
def test_a_plain_c_host_gets_fmi2error_and_a_message_for_every_misuse_of_the_native_plant(
        native_fmus, tmp_path, sanitized):
    import shutil

    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    flags = SANITIZERS \
        if sanitized else ()
    host = _misuse_host(tmp_path, flags)
    env = {"PATH": "/nonexistent", "LANG": "C", "ASAN_OPTIONS": "detect_leaks=1"}  # nothing of Python
    for name, fmu in native_fmus.items():
        if sanitized:
            from cosim.fmu.native_build import build_native

            fmu, _ = build_native(name, tmp_path / "sanitized", extra_flags=flags)
        results = _misuse_in_c(host, fmu, tmp_path / name, env)
        assert len(results) >= 25
        short = {case: r for case, r in results.items() if r != (ERROR, r[1], 1) or r[1] < 1}
        assert short == {}, name


def test_a_plain_c_host_gets_an_answer_to_every_misuse_of_the_python_fmus(built_fmus, tmp_path):
    """The same 29 calls on the Python FMUs from the C host (libpython preloaded, as a non-Python
    host must): none crashes, each logs at error level and changes no output; the statuses are
    pythonfmu's (the module docstring). After pythonfmu's fmi2Fatal the host reads nothing more
    (FMI 2.0, 2.1.3): going on crashed about 1 run in 40 at interpreter exit, in CI too."""
    import shutil
    import sysconfig

    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    host = _misuse_host(tmp_path)
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("INSTSONAME")
    env = {**os.environ, "LD_PRELOAD": str(libpython), "PYTHONPATH": sysconfig.get_paths()["purelib"]}
    for name, fmu in built_fmus.items():
        results = _misuse_in_c(host, fmu, tmp_path / name, env)
        assert len(results) >= 25
        short = {}
        for case, (status, logged, unchanged) in results.items():
            pythonfmu_status = (case in PYTHONFMU_OK and status == 0) or (case.startswith("do step") and status == 2)
            fatal_unread = unchanged is None and status == FATAL and case in PYTHONFMU_FATAL
            if not ((unchanged or fatal_unread) and logged >= 1 and (status >= ERROR or pythonfmu_status)):
                short[case] = (status, logged, unchanged)
        assert short == {}, name
