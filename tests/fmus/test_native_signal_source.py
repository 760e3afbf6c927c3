"""The native signal source (native/SignalSource.c), the C twin of pythonfmu_src/SignalSource.py that
an SSP export with --native carries: the same variables; every output the Python's to the bit over
whole runs (the paper scenario's inputs, and tables with steps at awkward instants, at the first and
the last sample, a single row, 100,000 rows, float()'s syntax, a later start, steps of varying size);
the same messages for a malformed table; its FMU state; the shell's String rules; and a plain C host
with no Python in the process, plain, under ASan/UBSan and in a locale whose decimal point is a comma."""
import math
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE

from cosim.fmu import pythonfmu_exit
from native_lib import SANITIZER_ENV, SANITIZERS, assert_sanitizer_clean
from scenario_util import PROJECT, paper_document, write_scenario
from test_signal_source import MALFORMED

H, START, STEPS = 1e-4, 0.25, 2000
EPS = H / 2
BUILDS = ("python", "native")


class Source:
    """One signal-source instance through fmpy in initialisation mode, its messages kept."""

    def __init__(self, path, start=0.0):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.outputs = [self.vr[f"y{k}"] for k in range(1, 9)]
        self.messages = []
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(path), modelIdentifier="SignalSource",
                             instanceName="signals")
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(lambda env, name, status, category, text:
                                                        self.messages.append((status, text.decode())))
        self.fmu.instantiate(loggingOn=True, callbacks=self._callbacks)
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()

    def set(self, tables: dict, eps=EPS):
        self.fmu.setString([self.vr[name] for name in tables], list(tables.values()))
        self.fmu.setReal([self.vr["eps"]], [eps])

    def read(self):
        return self.fmu.getReal(self.outputs)

    def errors(self):
        return [text for status, text in self.messages if status >= 3]

    def close(self):
        self.fmu.fmi2FreeInstance(self.fmu.component)
        pythonfmu_exit.release(self.fmu.dll)
        self.fmu.freeLibrary()


def run(path, tables, steps, start=0.0, eps=EPS) -> np.ndarray:
    """The outputs in initialisation mode, after it and after each doStep(t, h) of ``steps``."""
    source = Source(path, start)
    try:
        source.set(tables, eps)
        rows = [source.read()]
        source.fmu.exitInitializationMode()
        rows.append(source.read())
        for t, h in steps:
            try:
                source.fmu.doStep(t, h)
            except FMICallException:
                raise AssertionError(f"{path}: doStep({t!r}, {h!r}): {source.errors()}") from None
            rows.append(source.read())
    finally:
        source.close()
    return np.array(rows)


def assert_bit_for_bit(signal_sources, tables, steps, start=0.0) -> np.ndarray:
    python, native = (run(signal_sources[b], tables, steps, start) for b in BUILDS)
    assert python.shape == native.shape == (len(steps) + 2, 8)
    assert python.tobytes() == native.tobytes()  # every bit, the sign of a zero too
    return python


def test_the_native_source_declares_the_python_sources_variables(signal_sources):
    python, native = (read_model_description(signal_sources[b]) for b in BUILDS)

    def table(md):
        return [(v.name, v.valueReference, v.type, v.causality, v.variability, v.unit, v.description, v.start)
                for v in md.modelVariables]

    assert table(native) == table(python) and len(table(native)) == 17
    assert native.guid != python.guid and "native C build" in native.description
    sources = native.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert {"SignalSource.c", "fmu_shell.c", "fmu_texts.c", "fmi2_functions.c"} <= set(sources)
    with zipfile.ZipFile(signal_sources["native"]) as archive:
        names = archive.namelist()
    assert "binaries/linux64/SignalSource.so" in names and not any(n.startswith("resources/") for n in names)


def test_the_paper_scenarios_inputs_bit_for_bit_over_the_whole_run(signal_sources, built_fmus, tmp_path):
    from cosim.interop.ssp import input_table, varying_inputs
    from cosim.scenario.load import load_scenario

    scenario = load_scenario(write_scenario(tmp_path, paper_document(built_fmus)))
    varying = varying_inputs(scenario)
    tables = {f"table_y{k}": input_table(scenario, s) for k, s in enumerate(varying, start=1)}
    h = scenario.base_ns / 1e9
    steps = [(k * h, h) for k in range(round(scenario.stop_time / h))]  # 35,000: t as libcosim's k h
    outputs = assert_bit_for_bit(signal_sources, tables, steps)
    for k, s in enumerate(varying):  # each output went through its input's steps
        assert len(set(outputs[:, k])) == len(set(s.signal.values)) > 1, s.target


def _awkward_tables() -> dict:
    """Steps within eps of a communication point, at exactly t + eps, mid-step, before the start, at
    the first and at the last sample; one row; 100,000 rows; float()'s syntax; white space of every kind."""
    end = START + STEPS * H
    times = [START - 1.0, START, START + 3 * H - 1e-12, START + 5 * H + EPS, START + 7.5 * H, 0.1 * 3,
             START + 40 * H + EPS - 1e-15, end - H, end - EPS, end, end + 1.0]
    sampled = "; ".join(f"{START + k * 2e-6!r} {math.sin(k)!r}" for k in range(100_000))
    return {"table_y1": "; ".join(f"{t!r} {k}" for k, t in enumerate(sorted(times))),
            "table_y2": "0.3 42",
            "table_y3": sampled,
            "table_y4": "2_5e-2 1; .2600_1 -0.0; +0.27E0 1e+1; 3e-1 1_0.5; 0.31 5e-324; 0.32 -1.7976931348623157e308",
            "table_y5": "\t0.25\x0b 1 ;\n;  0.3\x1f 2 ;\r\n",
            "table_y6": "0.3 7",  # (y7, y8: their start "0 0")
            }


def test_awkward_tables_bit_for_bit_on_summed_and_varying_steps(signal_sources):
    tables = _awkward_tables()
    summed, t = [], START
    for _ in range(STEPS):  # a host that sums its time: t drifts from START + k h
        summed.append((t, H))
        t += H
    outputs = assert_bit_for_bit(signal_sources, tables, summed, START)
    # rows 1 to 9 of y1 but row 8: row 0 is before the start, 8 (end - eps) and 9 (end) come in the last step
    assert set(outputs[:, 0]) == {1, 2, 3, 4, 5, 6, 7, 9} and len(set(outputs[:, 2])) > 1000
    varying, t = [], START
    for h in [1e-4, 3e-4, 5e-5, 2.5e-4] * 250:
        varying.append((t, h))
        t += h
    assert_bit_for_bit(signal_sources, tables, varying, START)


@pytest.mark.parametrize("table, message", MALFORMED + [(None, "eps must be a finite number >= 0 s, got nan")])
def test_a_malformed_table_is_refused_with_the_pythons_messages(signal_sources, table, message):
    """In initialisation mode a read of the outputs logs it (the Python answers NaN, which pythonfmu
    lets it; the C refuses the call, fmi2Error, as it does any call it cannot answer); then both
    log and latch it at the end of initialisation, read NaN and refuse every doStep naming it."""
    seen = {}
    for build in BUILDS:
        source = Source(signal_sources[build])
        try:
            source.set({"table_y1": "0 1", "table_y3": "0 1" if table is None else table}, math.nan if table is None else EPS)
            try:
                early = source.read()
            except FMICallException as exc:
                early = exc.status
            source.fmu.exitInitializationMode()
            late = source.read()
            with pytest.raises(FMICallException) as refused:
                source.fmu.doStep(0.0, H)
            seen[build] = (source.errors(), early, late, refused.value.status)
        finally:
            source.close()
    failure = f"signals: initialisation failed: {message}"
    refusal = f"signals: refusing to step at t=0 s after an earlier failure: initialisation failed: {message}"
    early = [] if table is None else [f"signals: fmi2GetReal: {message}"]
    for build, (errors, _, late, status) in seen.items():
        assert errors == early + [failure, refusal], build
        assert all(math.isnan(v) for v in late) and status == 2  # fmi2Discard
    if table is not None:
        assert math.isnan(seen["python"][1][2]) and seen["native"][1] == 3  # y3 NaN; fmi2Error


def test_the_fmu_state_restores_the_time_and_the_tables_in_both(signal_sources):
    tables = {"table_y1": "; ".join(f"{k * 3.7e-4!r} {k}" for k in range(40)), "table_y2": "0 1; 0.002 2"}
    seen = {}
    for build in BUILDS:
        source = Source(signal_sources[build])
        try:
            source.set(tables)
            in_initialisation = source.fmu.getFMUstate()
            source.fmu.setString([source.vr["table_y2"]], ["0 5"])
            source.fmu.setFMUstate(in_initialisation)
            restored_text = source.fmu.getString([source.vr["table_y2"]])[0].decode()
            source.fmu.exitInitializationMode()
            for k in range(10):
                source.fmu.doStep(k * H, H)
            saved = source.fmu.serializeFMUstate(source.fmu.getFMUstate())
            first = []
            for k in range(10, 40):
                source.fmu.doStep(k * H, H)
                first.append(source.read())
            source.fmu.setFMUstate(source.fmu.deSerializeFMUstate(saved))
            again = [source.read()]
            for k in range(10, 40):
                source.fmu.doStep(k * H, H)
                again.append(source.read())
            seen[build] = (restored_text, first, again)
        finally:
            source.close()
    assert seen["python"] == seen["native"]
    text, first, again = seen["native"]
    assert text == tables["table_y2"] and again[1:] == first and again[0] != first[-1]


def test_the_shell_keeps_fmis_rules_for_string_variables(signal_sources):
    source = Source(signal_sources["native"])
    try:
        for call, message in [
                (lambda: source.fmu.setString([source.vr["eps"]], ["1"]),
                 "signals: fmi2SetString: variable eps (value reference 16) is of type Real, not String"),
                (lambda: source.fmu.getString([999]), "signals: fmi2GetString: no variable has value reference 999"),
                (lambda: source.fmu.setString([source.vr["table_y1"]], [None]),
                 "signals: fmi2SetString: the text for table_y1 is NULL")]:
            with pytest.raises(FMICallException):
                call()
            assert source.errors()[-1] == message
        source.fmu.exitInitializationMode()
        with pytest.raises(FMICallException):
            source.fmu.setString([source.vr["table_y1"]], ["0 1"])
        assert source.errors()[-1] == ("signals: fmi2SetString: parameter table_y1 is fixed; it cannot be set "
                                       "after initialisation")
        source.fmu.reset()  # the texts back to their starts
        source.fmu.setupExperiment(startTime=0.0)
        source.fmu.enterInitializationMode()
        assert source.fmu.getString([source.vr["table_y1"]]) == [b"0 0"]
    finally:
        source.close()


# ---- a plain C host: no Python in the process ------------------------------------------

def _host(folder: Path, flags=()) -> Path:
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    host = folder / "signal_source_host"
    subprocess.run(["gcc", "-std=c11", "-Wall", "-Wextra", "-Werror", *flags, "-o", str(host),
                    str(PROJECT / "tests" / "c_host" / "signal_source_host.c"),
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-ldl"], check=True)
    return host


def _host_run(host, fmu: Path, folder: Path, env: dict):
    """The host on the awkward tables (the 100,000-row one from a file) from START, STEPS steps of H."""
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = folder / "fmu"
    shutil.unpack_archive(fmu, unzipped, "zip")
    tables = _awkward_tables()
    (folder / "sampled.txt").write_text(tables["table_y3"])
    args = [f"T:{vr[name]}={'@' + str(folder / 'sampled.txt') if name == 'table_y3' else text}"
            for name, text in tables.items()]
    args += [f"E:{vr['eps']}=5e-05", *(f"O:{vr[f'y{k}']}" for k in range(1, 9))]
    result = subprocess.run([str(host), str(unzipped / "binaries" / "linux64" / "SignalSource.so"),
                             (unzipped / "resources").as_uri(), md.guid, "25e-2", "1e-4", str(STEPS), *args],
                            capture_output=True, text=True, env=env, timeout=600)
    return result


def _python_lines(signal_sources) -> list[str]:
    """The Python source's outputs at the host's points (START + k H, as the host computes them)."""
    outputs = run(signal_sources["python"], _awkward_tables(), [(START + k * H, H) for k in range(STEPS)], START)
    return [" ".join(f"{v:016x}" for v in row) for row in outputs.view(np.uint64)]


def test_a_c_program_runs_the_native_source_as_the_python_one_with_no_python_anywhere(signal_sources, tmp_path):
    result = _host_run(_host(tmp_path), signal_sources["native"], tmp_path, {"PATH": "/nonexistent", "LANG": "C"})
    assert result.returncode == 0, result.stderr[-3000:]
    assert result.stdout.split("\n")[:-1] == _python_lines(signal_sources)


def test_the_native_source_runs_clean_under_address_and_undefined_behaviour_sanitizers(signal_sources, tmp_path):
    from cosim.fmu.native_build import SIGNAL_SOURCE, build_native

    fmu, _ = build_native(SIGNAL_SOURCE, tmp_path / "sanitized", extra_flags=SANITIZERS)
    result = _host_run(_host(tmp_path, SANITIZERS), fmu, tmp_path, SANITIZER_ENV)
    assert_sanitizer_clean(result)
    assert result.stdout.split("\n")[:-1] == _python_lines(signal_sources)


def test_a_host_whose_locale_writes_a_decimal_comma_reads_the_tables_alike(signal_sources, tmp_path):
    """strtod reads the host's locale's decimal point; the C writes the table's point as that one."""
    if shutil.which("localedef") is None or not Path("/usr/share/i18n/locales/de_DE").exists():
        pytest.skip("needs localedef and the de_DE locale's source")
    subprocess.run(["localedef", "-i", "de_DE", "-f", "UTF-8", str(tmp_path / "de_DE.UTF-8")], check=True,
                   capture_output=True)
    result = _host_run(_host(tmp_path), signal_sources["native"], tmp_path,
                       {"PATH": "/nonexistent", "LOCPATH": str(tmp_path), "LC_ALL": "de_DE.UTF-8"})
    assert result.returncode == 0, result.stderr[-3000:]
    assert "the host's decimal point: ','" in result.stderr  # (the locale took)
    assert result.stdout.split("\n")[:-1] == _python_lines(signal_sources)
