"""The oracle's run of a campaign case (docs/robustness.md, "The oracle"): the case's scenario
with the controller under test replaced by the OracleController FMU, which sees the rig's true
creepage and traction coefficient a loop delay late. Same coupling, order, rates and process
placement as the case, so the oracle's peak creepage is the case's own physical bound.

``oracle_document`` makes that scenario document from the case's: the controller instance's FMU
becomes the oracle's, keeping the speed loop's settings it shares with every controller
(``SHARED_SETTINGS``) and taking the rig's parameters (the oracle knows the plant: the rig's own
R_wheel, J_roller, F_N, ... and the Polach reduction factors held by the rig's inputs); the rig's
``creepage`` and ``mu`` are connected to the oracle's inputs of those names; what the scenario
gives the controller and the oracle lacks (its noise, its model, its tuning) is left out.
"""
from __future__ import annotations

import copy
import fnmatch
from pathlib import Path

#: The project FMU of the oracle (pythonfmu_src/OracleController.py, native/OracleController.c)
ORACLE_FMU = "OracleController"
#: The controller's parameters the oracle takes as they are: its speed loop and sample time
SHARED_SETTINGS = ("sample_time", "T_max", "K_p", "K_i", "speed_bandwidth")
#: The rig's outputs the oracle reads, to its inputs of the same names
TRUE_CONTACT = ("creepage", "mu")
#: The rig's inputs that the oracle holds as parameters when the scenario holds them constant
RIG_CONSTANTS = ("k_A", "k_S")


def oracle_document(document: dict, roles: dict[str, str], oracle_fmu: Path, variables: set[str],
                    lag: int) -> dict:
    """The case's scenario ``document`` run by the oracle with ``lag``: ``roles`` the scenario's
    {role: instance}; ``variables`` the oracle FMU's variable names."""
    doc = copy.deepcopy(document)
    controller, rig = roles.get("controller", "controller"), roles.get("rig", "rig")
    spec = doc["fmus"][controller]
    given = spec.get("parameters") or {}
    parameters = {name: given[name] for name in SHARED_SETTINGS if name in given}
    rig_given = doc["fmus"][rig].get("parameters") or {}
    parameters.update({name: value for name, value in rig_given.items() if name in variables})
    inputs = doc.get("inputs") or {}
    parameters.update({name: inputs[f"{rig}.{name}"] for name in RIG_CONSTANTS
                       if isinstance(inputs.get(f"{rig}.{name}"), (int, float))})
    parameters.update({"readhesion_enabled": True, "lag": int(lag)})
    doc["fmus"][controller] = {**{k: v for k, v in spec.items() if k not in ("build", "parameters")},
                               "path": str(oracle_fmu), "parameters": parameters}
    doc["connections"] = [*doc.get("connections", []),
                          *({"from": f"{rig}.{name}", "to": f"{controller}.{name}"} for name in TRUE_CONTACT)]
    doc["inputs"] = {target: signal for target, signal in inputs.items() if _kept(target, controller, variables)}
    if "events" in doc:
        doc["events"] = [event for event in doc["events"] if _kept(event.get("variable", ""), controller, variables)]
    output = doc.get("output") or {}
    if "variables" in output:
        output["variables"] = [pattern for pattern in output["variables"] if _kept(pattern, controller, variables)]
    doc["roles"] = {**doc.get("roles", {}), "controller": controller, "rig": rig}
    return doc


def _kept(name: str, controller: str, variables: set[str]) -> bool:
    """Whether a scenario's ``instance.variable`` (or output pattern) still names something with
    the oracle in the controller's place."""
    instance, _, variable = name.partition(".")
    if instance != controller:
        return True
    return any(fnmatch.fnmatchcase(v, variable) for v in variables)


# ---- the oracle's cases of a sweep -----------------------------------------------------

def oracle_fmu(scenario) -> Path:
    """The oracle FMU beside the scenario's rig (fmus/ or fmus/native/, as the rig's build is),
    built there if missing or out of date; so the oracle is Python or native as the plant is."""
    from cosim.fmu.fmu_build import build
    from cosim.fmu.native_build import build_native
    from cosim.scenario.model import NATIVE_FOLDER

    folder = scenario.fmus[scenario.roles.get("rig", "rig")].path.parent
    path, _ = (build_native if folder.name == NATIVE_FOLDER else build)(ORACLE_FMU, folder)
    return path


def oracle_cases(cases: list, control: str, scenario, folder: Path, lag: int) -> list:
    """An oracle case for every case with control on (``control`` true): the same values and
    name, its document run by the oracle with ``lag``, after every case of the sweep."""
    import hashlib
    import json

    from fmpy import read_model_description

    from cosim.fmu.fmu_info import file_sha256
    from cosim.sweep.cases import Case, case_id

    fmu = oracle_fmu(scenario)
    variables = {v.name for v in read_model_description(str(fmu), validate=False).modelVariables}
    fmu_hash = file_sha256(fmu)
    made = []
    for case in (c for c in cases if c.values.get(control) is True):
        index = len(cases) + len(made)
        document = oracle_document(case.document, scenario.roles, fmu, variables, lag)
        digest = hashlib.sha256(json.dumps({"case": case.input_hash, "oracle": fmu_hash, "lag": lag},
                                           sort_keys=True).encode()).hexdigest()
        identifier = case_id(index, {**case.values, "oracle_lag": lag}, case.name)
        made.append(Case(index, identifier, case.values, folder / "cases" / identifier, document, digest,
                         case.name, oracle_lag=lag))
    return made
