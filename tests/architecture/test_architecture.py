"""The package's folders are its architecture (docs/architecture.md): each layer imports only
its own layer and the ones below, no import runs in a loop, and no module takes another's
private name. Below every layer of ``cosim`` lies the physics (``pythonfmu_src/traction_physics``,
imported as ``traction_physics``), which imports nothing of the project but itself; the FMU
scripts beside it (``pythonfmu_src/*.py``) import the physics and pythonfmu, never ``cosim``.
Above them all stand the developers' tools, ``tests/`` and ``bench/``, which nothing of ``cosim`` or
``pythonfmu_src`` imports; a folder of tests imports, of the tests' own modules, only its own and
the shared helpers beside ``tests/conftest.py`` (the folders are not packages: each test's folder
and ``tests/`` are on sys.path, so a module name is one module). Read from the source (every
import, also those inside functions)."""
import ast
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE = ROOT / "cosim"
FMU_SCRIPTS = ROOT / "pythonfmu_src"
PHYSICS = FMU_SCRIPTS / "traction_physics"
TESTS, BENCH = ROOT / "tests", ROOT / "bench"

#: Top to bottom; a module may import from its own layer and every layer below it.
LAYERS = {
    "cli": 5,
    "sweep": 4,
    "interop": 3, "master": 3, "reference": 3,
    "scenario": 2,
    "analysis": 1, "fmu": 1,
    "errors": 0, "problems": 0, "cache": 0, "files": 0, "__init__": 0,
}
#: The bottom layer, under every layer of ``cosim`` (each may import it): the physics.
PHYSICS_PACKAGE = "traction_physics"
#: What the physics may import besides itself (by relative imports: the FMU build bundles it
#: under a renamed package, cosim/fmu/fmu_build.py): the standard library, numpy, scipy.
PHYSICS_MAY_IMPORT = {"numpy", "scipy"}
#: The installed names of the FMU source trees (pyproject.toml, docs/architecture.md "Folders
#: and installed names") and the FMU scripts' own modules: only the FMU boundary reads them.
FMU_SOURCE_NAMES = {"fmu_sources", "fmu_native"} | {p.stem for p in FMU_SCRIPTS.glob("*.py")} - {"__init__"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _modules() -> dict[str, ast.Module]:
    return {_module_name(p): ast.parse(p.read_text(), str(p)) for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(name: str, tree: ast.Module, known: set[str]):
    """(imported module, imported names) for every import of a cosim module in ``tree``."""
    package = name if name.count(".") == 0 or _is_package(name) else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, base] if base else anchor)
            if not base.startswith("cosim"):
                continue
            for alias in node.names:
                target = f"{base}.{alias.name}"
                yield (target, None) if target in known else (base, alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.startswith("cosim"):
                    yield alias.name, None


def _is_package(name: str) -> bool:
    return (PACKAGE.parent / name.replace(".", "/") / "__init__.py").exists()


def _layer(module: str) -> int:
    parts = module.split(".")
    return LAYERS[parts[1] if len(parts) > 1 else "__init__"]


MODULES = _modules()
GRAPH = {name: sorted({t for t, _ in _imports(name, tree, set(MODULES)) if t != name})
         for name, tree in MODULES.items()}


def test_every_module_has_a_layer():
    assert [m for m in MODULES if m != "cosim" and m.split(".")[1] not in LAYERS] == []


@pytest.mark.parametrize("module", sorted(MODULES))
def test_no_import_points_up_a_layer(module):
    upward = [t for t in GRAPH[module] if t in MODULES and _layer(t) > _layer(module)]
    assert upward == [], f"{module} (layer {_layer(module)}) imports a higher layer: {upward}"


def test_no_import_loop():
    state: dict[str, int] = {}
    loops = []

    def visit(node, path):
        state[node] = 1
        for t in GRAPH.get(node, []):
            if state.get(t) == 1:
                loops.append(path[path.index(t):] + [t])
            elif t in GRAPH and not state.get(t):
                visit(t, path + [t])
        state[node] = 2

    for m in GRAPH:
        if not state.get(m):
            visit(m, [m])
    assert loops == []


def test_no_private_name_imported_across_modules():
    private = [f"{m} takes {base}.{n}" for m, tree in MODULES.items()
               for base, n in _imports(m, tree, set(MODULES)) if n and n.startswith("_") and n != "__version__"]
    assert private == []


@pytest.mark.parametrize("package", sorted(m for m in MODULES if _is_package(m) and m != "cosim"))
def test_each_layer_imports_only_what_its_docstring_allows(package):
    """Each subpackage's docstring says what it owns and ``May import: ...``; its modules keep to it."""
    doc = ast.get_docstring(MODULES[package]) or ""
    assert "May import:" in doc, f"{package}/__init__.py: its docstring should say what it owns and may import"
    allowed = set(re.findall(r"``(cosim\.\w+)``", doc.split("May import:", 1)[1].split("Imported by")[0]))
    used = {".".join(t.split(".")[:2]) for m in MODULES if m.startswith(package + ".") for t in GRAPH[m]}
    assert used - allowed - {package, "cosim"} == set()


def _top_level_imports(tree: ast.Module):
    """(top-level name, is relative) of every import in ``tree``."""
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            yield (node.module or "").split(".")[0], node.level > 0
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name.split(".")[0], False


def _physics_modules() -> dict[str, ast.Module]:
    return {p.stem: ast.parse(p.read_text(), str(p)) for p in sorted(PHYSICS.glob("*.py"))}


@pytest.mark.parametrize("module", sorted(_physics_modules()))
def test_physics_imports_only_itself_the_standard_library_numpy_and_scipy(module):
    allowed = set(sys.stdlib_module_names) | PHYSICS_MAY_IMPORT
    tree = _physics_modules()[module]
    absolute_self = [n for n, relative in _top_level_imports(tree) if not relative and n == PHYSICS_PACKAGE]
    others = [n for n, relative in _top_level_imports(tree) if not relative and n not in allowed]
    assert absolute_self == [], f"traction_physics.{module}: imports itself by name (relative imports only)"
    assert others == [], f"traction_physics.{module} imports {others} (the physics is the bottom layer)"


@pytest.mark.parametrize("script", sorted(p.name for p in FMU_SCRIPTS.glob("*.py")))
def test_fmu_scripts_import_the_physics_and_pythonfmu_never_the_tool(script):
    tree = ast.parse((FMU_SCRIPTS / script).read_text())
    from cosim.fmu.fmu_build import SUPPORT_MODULES

    allowed = set(sys.stdlib_module_names) | {PHYSICS_PACKAGE, "pythonfmu", *SUPPORT_MODULES}
    assert [n for n, relative in _top_level_imports(tree) if not relative and n not in allowed] == []


def test_only_the_fmu_boundary_reads_the_fmu_sources():
    """``cosim`` reaches the FMU scripts and the C sources only through ``cosim.fmu`` (which finds
    their folders); every layer may import the physics."""
    readers = sorted({m for m, tree in MODULES.items() if not m.startswith("cosim.fmu")
                      for n, _ in _top_level_imports(tree) if n in FMU_SOURCE_NAMES})
    assert readers == []


# (the size rules, over the whole checkout: tests/architecture/test_sizes.py)


def test_no_tracked_file_is_ignored():
    """The ignore rules match only what is generated: a tracked file they match (as ``build/``
    once matched ``cosim/build/``) would hide its new neighbours from git and from every tool
    that follows the rules."""
    root = PACKAGE.parent
    if shutil.which("git") is None or not (root / ".git").exists():
        pytest.skip("not a git checkout")
    ignored = subprocess.run(["git", "ls-files", "--ignored", "--exclude-standard", "--cached"],
                             cwd=root, capture_output=True, text=True, check=True).stdout.split()
    assert ignored == []


def test_installed_names_are_the_ones_documented():
    """pyproject.toml's package folders and docs/architecture.md's table of installed names agree,
    and every installed package's folder exists."""
    tomllib = pytest.importorskip("tomllib")
    package_dir = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    section = (ROOT / "docs" / "architecture.md").read_text().split("## Folders and installed names", 1)[1]
    documented = dict(re.findall(r"^\| `([\w/]+)/` \| `(\w+)` \|", section, re.M))
    assert {folder: name for name, folder in package_dir.items()} == documented
    assert all((ROOT / folder / "__init__.py").is_file() for folder in package_dir.values())


# ---- the developers' tools: tests/ and bench/ ----------------------------------------------
def _python_files(folder: Path) -> list[Path]:
    return sorted(p for p in folder.rglob("*.py") if "__pycache__" not in p.parts)


TEST_MODULES = {}  # module name -> its file, of every Python file under tests/ but conftest.py
for _path in _python_files(TESTS):
    if _path.name != "conftest.py":
        TEST_MODULES.setdefault(_path.stem, []).append(_path)


def test_each_module_of_the_tests_has_a_name_of_its_own():
    """An import by name finds one module only if no two files of tests/ share the name."""
    assert {name: paths for name, paths in TEST_MODULES.items() if len(paths) > 1} == {}


@pytest.mark.parametrize("path", _python_files(TESTS), ids=lambda p: p.relative_to(TESTS).as_posix())
def test_a_folder_of_tests_imports_only_its_own_modules_and_the_shared_helpers(path):
    """Of the tests' modules, a test file imports those of its folder and the shared helpers (the
    modules beside tests/conftest.py); a shared helper imports only the other helpers."""
    wrong = []
    for name, _ in _top_level_imports(ast.parse(path.read_text(), str(path))):
        (target,) = TEST_MODULES.get(name, [None])
        if target is not None and target.parent not in ({path.parent, TESTS} if path.parent != TESTS else {TESTS}):
            wrong.append(target.relative_to(TESTS).as_posix())
    assert wrong == [], f"tests/{path.relative_to(TESTS).as_posix()} imports {wrong}"


def test_nothing_of_the_tool_or_the_fmus_imports_the_tests_or_bench():
    tools = set(TEST_MODULES) | {p.stem for p in BENCH.glob("*.py")}
    trees = {**{m: t for m, t in MODULES.items()},
             **{p.relative_to(ROOT).as_posix(): ast.parse(p.read_text()) for p in _python_files(FMU_SCRIPTS)}}
    readers = sorted({(m, n) for m, tree in trees.items() for n, _ in _top_level_imports(tree)
                      if n in tools | {"tests", "bench"}})
    assert readers == []
