"""The rig's parameters the scorecard's criteria read (the physical bound of a step, the creep
curve of a patch): from a case's scenario document, else from its rig FMU's start values."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

#: the rig's instance: the criteria read its columns (rig.*) and these of its parameters
RIG_PARAMETERS = ("R_wheel", "gear_ratio", "R_roller", "F_N", "J_roller", "contact_G", "contact_a", "contact_b",
                  "contact_C11")


@dataclass(frozen=True)
class RigParameters:
    R_wheel: float
    gear_ratio: float
    R_roller: float
    F_N: float
    J_roller: float
    contact_G: float
    contact_a: float
    contact_b: float
    contact_C11: float


def rig_parameters(document: dict, rig: str, folder: Path | None = None) -> RigParameters | str:
    """The rig's parameters the bound needs, from the case's scenario: the rig instance's
    parameters there (``rig``: the rig's instance), else its FMU's start values (its path, if
    relative, from ``folder``: the scenario file's); or why they cannot be had."""
    spec = document.get("fmus", {}).get(rig)
    if not isinstance(spec, dict):
        return f"the scenario has no instance {rig!r}"
    values = {name: spec.get("parameters", {})[name] for name in RIG_PARAMETERS
              if name in spec.get("parameters", {})}
    missing = [name for name in RIG_PARAMETERS if name not in values]
    if missing:
        try:
            from fmpy import read_model_description

            fmu = Path(spec["path"]) if folder is None else Path(folder) / spec["path"]  # (an absolute path stays)
            starts = {v.name: v.start for v in read_model_description(str(fmu)).modelVariables}
        except Exception as exc:  # a missing or broken FMU: the criteria that need the rig are not evaluated
            return f"cannot read the rig's parameters {', '.join(missing)} from its FMU: {exc}"
        values.update({name: starts[name] for name in missing if starts.get(name) is not None})
    missing = [name for name in RIG_PARAMETERS if name not in values]
    if missing:
        return f"the rig's parameters {', '.join(missing)} are neither in the scenario nor in its FMU"
    return RigParameters(**{name: float(value) for name, value in values.items()})
