"""The C parameter structs (native/traction_physics/parameters.h) against the Python parameter
dataclasses they mirror (traction_physics/parameters.py): the same field names and kinds, and
filled by name (C99 designated initialisers) wherever the native code builds one from values, so
a field reordered on one side cannot swap two doubles without an error."""
import re
from dataclasses import fields, is_dataclass

import pytest
from traction_physics import parameters

from cosim.fmu.native_build import native_source_dir
from native_lib import PARAMETER_STRUCTS, PARAMETERS_OF, c_structs

NATIVE = native_source_dir()
STRUCTS = c_structs((NATIVE / "traction_physics" / "parameters.h").read_text())
C_KIND = {"double": "float", "int": "int"}


def test_every_c_parameter_struct_has_a_python_namesake():
    assert [name for name in STRUCTS if not is_dataclass(getattr(parameters, name, None))] == []


@pytest.mark.parametrize("struct", sorted(STRUCTS))
def test_a_c_parameter_struct_has_the_dataclass_fields_and_kinds(struct):
    python = {f.name: str(f.type) for f in fields(getattr(parameters, struct))}
    c = {name: C_KIND[c_type] for name, c_type, _ in STRUCTS[struct]}
    assert c == python


def test_the_native_code_fills_parameter_structs_by_name():
    """``RigParams rig = {V(R_wheel), ...}`` would fill by position; every such initialiser in the
    FMUs' C code names its fields (``{.R_wheel = V(R_wheel), ...}``)."""
    positional = re.compile(rf"\b({'|'.join(STRUCTS)})\s+\w+\s*=\s*\{{(?!\s*\.)")
    found = [f"{path.relative_to(NATIVE)}:{text[:m.start()].count(chr(10)) + 1}"
             for path in sorted(NATIVE.rglob("*.c")) for text in [path.read_text()]
             for m in positional.finditer(text)]
    assert found == []


def test_the_wrappers_constructors_name_every_field():
    for name, cls in PARAMETER_STRUCTS.items():
        body = PARAMETERS_OF.split(f" {name}(", 1)[1].split("}", 1)[0]
        assert re.findall(r"\.(\w+) =", body) == [f.name for f in fields(cls)]
