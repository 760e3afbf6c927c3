"""``native_build.MODEL_PHYSICS`` (the physics modules each native FMU compiles) against the C
``#include``s: the modules a model needs are the headers its C file includes, and theirs, that
have a C file of their own, followed through the included modules' sources too. A module added
to an include but not to the list fails to link only at build time; one left in the list after
its include went is compiled for nothing. Here both fail, naming the module."""
import re

import pytest

from cosim.fmu.native_build import MODEL_PHYSICS, native_source_dir

NATIVE = native_source_dir()
PHYSICS = NATIVE / "traction_physics"
_INCLUDE = re.compile(r'^\s*#include\s+"(?:traction_physics/)?(\w+)\.h"', re.M)


def _included(path) -> set[str]:
    return set(_INCLUDE.findall(path.read_text())) if path.is_file() else set()


def needed_modules(model: str) -> set[str]:
    """The physics modules with a C file reached from ``<model>.c`` through includes."""
    seen: set[str] = set()
    todo = {h for h in _included(NATIVE / f"{model}.c") if (PHYSICS / f"{h}.h").is_file()}
    while todo:
        header = todo.pop()
        if header in seen:
            continue
        seen.add(header)
        todo |= (_included(PHYSICS / f"{header}.h") | _included(PHYSICS / f"{header}.c")) - seen
    return {h for h in seen if (PHYSICS / f"{h}.c").is_file()}


@pytest.mark.parametrize("model", sorted(MODEL_PHYSICS))
def test_each_model_compiles_the_physics_its_includes_reach(model):
    listed = set(MODEL_PHYSICS[model])
    needed = needed_modules(model)
    assert sorted(needed - listed) == [], f"{model}: included but not in MODEL_PHYSICS"
    assert sorted(listed - needed) == [], f"{model}: in MODEL_PHYSICS but no include reaches it"
    assert len(MODEL_PHYSICS[model]) == len(listed), f"{model}: a module listed twice"


@pytest.mark.parametrize("model", MODEL_PHYSICS)
def test_every_c_file_of_an_fmu_includes_unfused_h_first(model):
    """unfused.h's pragma keeps a*b + c unfused in a host's own build of the sources; included
    after other headers, gcc's optimize pragma would leave their inline functions fused, and
    not included at all, the file's arithmetic"""
    from cosim.fmu.native_build import model_sources

    for version in (2, 3) if model != "SignalSource" else (2,):
        for name, path in model_sources(model, NATIVE, version):
            if name.endswith(".c"):
                first = re.search(r'^\s*#include\s+[<"]([^">]+)[">]', path.read_text(), re.M)
                assert first and first.group(1).endswith("unfused.h"), name
