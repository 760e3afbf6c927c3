"""The size rules of the whole project (docs/architecture.md, "Sizes"): no Python module over 400
lines, no C file over 500 without its reason at its top, and no function (Python or C) over 60 lines unless it is a faithful port of code whose
shape it must keep, marked so where it stands (``FAITHFUL PORT`` in the comment above it).
Every Python and C file of the checkout is measured (cosim/, pythonfmu_src/, native/, bench/,
tests/), the ones added since too; vendored third_party/ is not. What is over today and waits for its own change is listed
below with the reason; the list may only shrink: a listed file or function that is back under
its limit fails here until it is taken off the list."""
import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
MODULE_LINES, C_FILE_LINES, FUNCTION_LINES = 400, 500, 60
#: not measured: the checkout's generated or installed folders (at its top: the built FMUs' fmus/ is
#: not tests/fmus/), caches anywhere, and third_party/ (vendored sources kept byte for byte as their
#: project ships them, so that an update is a plain copy)
SKIPPED_AT_TOP = {".git", "build", "dist", "fmus", "results", "htmlcov", ".venv", ".pytest_cache", "third_party"}
SKIPPED_ANYWHERE = {"__pycache__", ".pytest_cache"}

#: modules over the limit that wait for a change of their own
LONG_MODULES = {
    "tests/controller/test_native_robust_controller.py": "the robust controller's back-to-back tests, under change with it",
    "tests/controller/test_robust_estimator.py": "the robust controller's estimator tests, under change with it",
}
#: C files over 500 lines without a reason at their top (``LONG FILE:`` in the first comment)
LONG_C_FILES = {
    "native/traction_physics/estimator.c": "the paper EKF's twin, under change with the controller",
}
#: functions over the limit that wait for a change of their own: (file, function) -> why
LONG_FUNCTIONS = {
    ("tests/fmus/conformance_probe.py", "cases"): "a table of FMI calls, one entry a case",
    ("native/ReadhesionController.c", "start"): "the controller's start(), under change with the controller",
}


def _files(suffix: str) -> list[Path]:
    def measured(parts: tuple) -> bool:
        return parts[0] not in SKIPPED_AT_TOP and not SKIPPED_ANYWHERE & set(parts[:-1]) \
            and not any(part.endswith(".egg-info") for part in parts)

    return sorted(p for p in ROOT.rglob(f"*{suffix}") if measured(p.relative_to(ROOT).parts))


def _name(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


def python_functions(path: Path):
    """(name, first line, lines) of every function and method of a Python file."""
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            first = min([node.lineno, *(d.lineno for d in node.decorator_list)])
            yield node.name, first, node.end_lineno - first + 1


_C_DEFINITION = re.compile(r"^(?!typedef\b|struct\b|enum\b|union\b)[A-Za-z_][^;=(]*?\b(\w+)\s*\(")


def c_functions(path: Path):
    """(name, first line, lines) of every function definition of a C file: a definition starts in
    column 0 (the project's style), its signature runs until a ``{`` that ends a line, and it ends
    at the ``}`` in column 0 that closes it."""
    lines = path.read_text().splitlines()
    k = 0
    while k < len(lines):
        match = _C_DEFINITION.match(lines[k])
        brace = None
        for j in range(k, min(k + 6, len(lines))) if match else ():
            if ";" in lines[j].split("//")[0] and not lines[j].rstrip().endswith("{"):
                break
            if lines[j].rstrip().endswith("{"):
                brace = j
                break
        if brace is not None:
            end = next(j for j in range(brace + 1, len(lines)) if lines[j].startswith("}"))
            yield match.group(1), k + 1, end - k + 1
            k = end
        k += 1


def _is_marked_port(path: Path, first: int) -> bool:
    above = "\n".join(path.read_text().splitlines()[max(0, first - 8):first - 1])
    return "FAITHFUL PORT" in re.sub(r"\s*\n\s*\*?\s*", " ", above)


def test_no_python_module_is_over_400_lines():
    long = {_name(p): n for p in _files(".py") if (n := len(p.read_text().splitlines())) > MODULE_LINES}
    assert {k: v for k, v in long.items() if k not in LONG_MODULES} == {}
    assert sorted(set(LONG_MODULES) - set(long)) == [], "back under the limit: take it off LONG_MODULES"


def test_no_c_file_is_over_500_lines_without_a_reason_at_its_top():
    long = {_name(p) for p in _files(".c") if len(p.read_text().splitlines()) > C_FILE_LINES
            and "LONG FILE:" not in p.read_text().split("*/", 1)[0]}
    assert long - set(LONG_C_FILES) == set()
    assert sorted(set(LONG_C_FILES) - long) == [], "back under the limit: take it off LONG_C_FILES"


def _long_functions() -> dict[tuple[str, str], int]:
    found = {}
    for path in _files(".py") + _files(".c"):
        functions = python_functions(path) if path.suffix == ".py" else c_functions(path)
        for name, first, n in functions:
            if n > FUNCTION_LINES and not _is_marked_port(path, first):
                found[(_name(path), name)] = n
    return found


def test_no_function_is_over_60_lines_but_the_marked_ports():
    long = _long_functions()
    assert {k: v for k, v in long.items() if k not in LONG_FUNCTIONS} == {}
    assert sorted(set(LONG_FUNCTIONS) - set(long)) == [], "back under the limit: take it off LONG_FUNCTIONS"


@pytest.mark.parametrize("path, name", [("native/traction_physics/optimum.c", "tp_minimize_scalar_bounded"),
                                        ("native/float_repr.c", "shortest")])
def test_the_marked_ports_are_the_ones_over_the_limit(path, name):
    """The reader of the measure: it finds the two long ports (marked), so an unmarked long C
    function would be found too."""
    found = {n: (first, lines) for n, first, lines in c_functions(ROOT / path)}
    first, lines = found[name]
    assert lines > FUNCTION_LINES and _is_marked_port(ROOT / path, first)
