"""Instance roles: which instance of a run is the plant's rig, its motor, its controller.

Every key figure, criterion and report reads a result table through its roles, never through
instance names: ``read_role_table`` renames the columns ``<instance>.<variable>`` of the
instances that play a role to ``<role>.<variable>`` (``my_rig.creepage`` becomes
``rig.creepage``), so that ``cosim.analysis.metrics`` and ``cosim.analysis.key_figures`` are
written once, in role names. A scenario may state its roles (``roles:``, docs/scenario-format.md);
otherwise they are inferred from the FMUs' outputs, and a run records them in its metadata
(``<result>.meta.json``, key ``roles``), where a result table's readers find them. A table without
metadata (another tool's, a merged libcosim log) has its roles inferred from its columns.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Mapping, Optional

if TYPE_CHECKING:  # pandas is imported where a table is read: a run records without it
    import pandas as pd

from cosim.analysis.csvio import metadata_path

#: The roles, in the order they are inferred
ROLES = ("rig", "controller", "motor")

#: The outputs that mark an instance's role: the rig's creep force, the controller's torque
#: command and friction estimate, the motor's electromagnetic torque (an instance with a role
#: already is not a candidate for a later one: a rig's recorded input T_e does not make it the motor)
SIGNATURES = {
    "rig": frozenset({"creepage", "creep_force", "omega_roller"}),
    "controller": frozenset({"T_e_ref", "mu0_est"}),
    "motor": frozenset({"T_e"}),
}


def role_candidates(variables: Mapping[str, Iterable[str]]) -> dict[str, list[str]]:
    """{role: the instances that could play it}, from each instance's variable names: those with
    the role's signature and no role of their own yet (a role with one candidate takes it)."""
    candidates, taken = {}, set()
    for role in ROLES:
        candidates[role] = [name for name, names in variables.items()
                            if name not in taken and SIGNATURES[role] <= set(names)]
        if len(candidates[role]) == 1:
            taken.add(candidates[role][0])
    return candidates


def infer_roles(variables: Mapping[str, Iterable[str]]) -> dict[str, str]:
    """{role: instance}: a role goes to the one instance that has its signature; a role two
    instances could play, or none, is left out."""
    return {role: names[0] for role, names in role_candidates(variables).items() if len(names) == 1}


def roles_of_columns(columns: Iterable[str]) -> dict[str, str]:
    """Roles inferred from a result table's ``<instance>.<variable>`` column names."""
    variables: dict[str, set[str]] = {}
    for column in columns:
        instance, dot, variable = str(column).partition(".")
        if dot:
            variables.setdefault(instance, set()).add(variable)
    return infer_roles(variables)


def recorded_roles(csv: Path, columns: Iterable[str]) -> dict[str, str]:
    """The roles of the result ``csv``: those its run recorded in its metadata, else inferred
    from its ``columns``."""
    try:
        recorded = json.loads(metadata_path(csv).read_text()).get("roles")
    except (OSError, ValueError, AttributeError):
        recorded = None
    return dict(recorded) if isinstance(recorded, dict) else roles_of_columns(columns)


def to_role_names(columns: Iterable[str], roles: Mapping[str, str]) -> dict[str, str]:
    """{column: role column} for the columns of instances that play a role. A role's instance may
    be a prefix inside an instance (``plant.rig``: the rig inside a container FMU ``plant``,
    cosim.interop.container); the longest prefix that matches wins."""
    prefixes = sorted(((f"{instance}.", role) for role, instance in roles.items()), key=lambda p: -len(p[0]))
    renamed = {}
    for column in columns:
        for prefix, role in prefixes:
            if str(column).startswith(prefix):
                renamed[column] = f"{role}.{str(column)[len(prefix):]}"
                break
    return renamed


def _as_read(columns: Iterable[str], roles: Mapping[str, str]) -> dict[str, str]:
    """{column kept: its name as read}: the role instances' columns in role names, ``time``, and
    the other columns unless they would clash with a role column (an instance named ``rig`` that
    is not the rig)."""
    renamed = to_role_names(columns, roles)
    taken = set(renamed.values())
    return {c: renamed.get(c, c) for c in columns if c in renamed or c == "time" or c not in taken}


def as_read(columns: Iterable[str], roles: Mapping[str, str]) -> dict[str, str]:
    """{column kept: its name as read} (``_as_read``): for a reader of rows that are not a file."""
    return _as_read(columns, roles)


def role_view(frame: pd.DataFrame, roles: Mapping[str, str]) -> pd.DataFrame:
    """``frame`` with its role instances' columns in role names (``_as_read``)."""
    names = _as_read(frame.columns, roles)
    return frame[list(names)].rename(columns=names)


def read_role_table(csv: Path, wanted: Optional[Iterable[str]] = None,
                    roles: Optional[Mapping[str, str]] = None, **read_csv) -> pd.DataFrame:
    """A result CSV in role names, reading only the role columns ``wanted`` (all if None) and
    ``time``; ``roles`` default to the result's own (``recorded_roles``). Extra keywords go to
    ``pandas.read_csv`` (``chunksize`` gives an iterator of role-named chunks)."""
    import pandas as pd

    header = list(pd.read_csv(csv, nrows=0).columns)
    names = _as_read(header, recorded_roles(csv, header) if roles is None else roles)
    wanted = None if wanted is None else set(wanted) | {"time"}
    table = pd.read_csv(csv, usecols=[c for c, name in names.items() if wanted is None or name in wanted],
                        **read_csv)
    if "chunksize" in read_csv:
        return (chunk.rename(columns=names) for chunk in table)
    return table.rename(columns=names)


def role_columns_of(csv: Path) -> set[str]:
    """The column names of a result CSV as ``read_role_table`` gives them."""
    import pandas as pd

    header = list(pd.read_csv(csv, nrows=0).columns)
    return set(_as_read(header, recorded_roles(csv, header)).values())
