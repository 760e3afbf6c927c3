"""The CSV writer's compiled formatter (native/float_repr.c, cosim.master.float_format) writes
every double exactly as repr does: edge cases (zeros, subnormals, the largest double, powers
of ten at the switch to exponent notation, integers beyond 2^53, halfway cases) and random
doubles of every kind, 600,000 in all; and its fallback (no compiler) is repr itself."""
import array
import random
import struct

import pytest

from cosim.master import float_format, native_library

EDGE = [0.0, -0.0, 1.0, -1.0, 0.1, 0.2, 0.3, 1 / 3, 2 / 3, 1e16, 1e15, 9999999999999998.0, 1e-4, 1e-5, 0.00012,
        123456.789, 5e-324, -5e-324, 2.2250738585072014e-308, 2.225073858507201e-308, 1.7976931348623157e308,
        float(2 ** 53), float(2 ** 53 + 2), 6.283185307179586, 0.55, 1e22, 1e23, 1e-7, 9.5, 100.0, 1e300, 1e-300,
        float("inf"), float("-inf"), 4.35, 2.5, 0.5, 1e100, 123e-20, 9007199254740993.0]


def _random_doubles(n: int) -> list[float]:
    rng = random.Random(20261216)
    bits = [struct.unpack("d", struct.pack("Q", rng.getrandbits(64)))[0] for _ in range(n)]
    values = [v for v in bits if v == v]  # (NaN: written "nan", as repr)
    values += [rng.uniform(-1000.0, 1000.0) for _ in range(n)]
    values += [rng.choice((1.0, -1.0)) * 10.0 ** rng.uniform(-320.0, 308.0) for _ in range(n)]
    values += [round(rng.uniform(-100.0, 100.0), rng.randint(0, 6)) for _ in range(n // 2)]
    return values


@pytest.fixture(scope="module")
def compiled():
    if native_library.library() is None:
        pytest.skip("no compiled formatter here (no C compiler)")


def _lines(values, n_columns=1):
    return float_format.format_rows(array.array("d", values), n_columns).splitlines()


def test_edge_cases_are_written_as_repr_writes_them(compiled):
    assert _lines(EDGE) == [repr(v) for v in EDGE]
    assert _lines([float("nan")]) == ["nan"]


def test_random_doubles_are_written_as_repr_writes_them(compiled):
    values = _random_doubles(170_000)
    assert len(values) > 590_000
    lines = _lines(values)
    wrong = [(v, line) for v, line in zip(values, lines) if line != repr(v)]
    assert len(lines) == len(values) and wrong == []


def test_rows_are_comma_separated_lines(compiled):
    assert float_format.format_rows(array.array("d", [1.0, 0.1, -2.5, 1e-5, 3.0, 4.0]), 3) == "1.0,0.1,-2.5\n1e-05,3.0,4.0\n"


def test_without_the_compiled_formatter_repr_writes_the_rows(monkeypatch):
    monkeypatch.setenv("COSIM_LOOP", "python")
    assert float_format.format_rows(array.array("d", [1.0, 0.1, 1e-5, 2.0]), 2) == "1.0,0.1\n1e-05,2.0\n"


def test_the_formatter_runs_clean_under_address_and_undefined_behaviour_sanitizers(tmp_path):
    """float_repr.c in a C program built with -fsanitize=address,undefined: edge cases and 20,000
    random doubles, each line as repr writes it."""
    import shutil
    import subprocess

    from cosim.fmu.native_build import native_source_dir
    from cosim.master.native_library import tables_header

    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    (tmp_path / "float_repr_tables.h").write_text(tables_header())
    values = EDGE + _random_doubles(5_000)
    (tmp_path / "main.c").write_text(
        "#include <stdio.h>\n#include <stdlib.h>\n"
        "long long cosim_format_rows(const double*, long long, int, char*);\n"
        "int main(int argc, char** argv) {\n    (void)argc;\n"
        "    FILE* f = fopen(argv[1], \"rb\"); long long n = atoll(argv[2]);\n"
        "    double* v = malloc((size_t)n * sizeof(double)); char* out = malloc((size_t)n * 26 + 1);\n"
        "    if (fread(v, sizeof(double), (size_t)n, f) != (size_t)n) return 2;\n"
        "    long long w = cosim_format_rows(v, n, 1, out); fwrite(out, 1, (size_t)w, stdout);\n"
        "    free(v); free(out); fclose(f); return 0; }\n")
    (tmp_path / "values.bin").write_bytes(array.array("d", values).tobytes())
    flags = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=undefined"]
    subprocess.run(["gcc", "-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", *flags, f"-I{tmp_path}",
                    str(native_source_dir() / "float_repr.c"), str(tmp_path / "main.c"), "-o", str(tmp_path / "fmt")],
                   check=True)
    run = subprocess.run([str(tmp_path / "fmt"), str(tmp_path / "values.bin"), str(len(values))],
                         capture_output=True, text=True, env={"ASAN_OPTIONS": "detect_leaks=1"})
    assert run.returncode == 0 and "runtime error" not in run.stderr and "Sanitizer" not in run.stderr, run.stderr
    assert run.stdout.splitlines() == [repr(v) for v in values]
