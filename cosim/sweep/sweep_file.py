"""Sweep files: one scenario run over a grid and random samples of values, as cases.

A sweep file names a scenario and what to vary (``docs/sweeps.md``): a ``grid``
(every combination of listed values) and ``random`` samples (N draws from
stated distributions with numpy's ``default_rng(seed)``); with both, every grid
combination is run with every sample; named ``cases`` (a mapping of case
name to values) are each run with every grid combination and sample. A varied
name is either ``instance.variable`` (a parameter, or an input held at a
constant, as ``cosim run --set`` does) or a path to a number in the scenario
document, such as ``inputs.controller.omega_ref.steps[1][1]``, for a schedule
value; a named case's value may be any YAML value, and its path may end in a
key new to an existing mapping (``fmus.controller.process``).

Loading checks the file (JSON schema ``sweep.schema.json``, the scenario, then
every name against the scenario and its FMUs) and raises ``ScenarioError`` with
one line per problem naming the sweep file and key; nothing is written before.
Each case then gets a folder of its own (``cosim.sweep.cases``). With an ``envelope`` the
named cases are drawn (``cosim.sweep.envelope``); with ``scorecard.oracle`` every case with
control gets an oracle's case beside it (``cosim.sweep.oracle``).
"""
from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Optional

from cosim.errors import InputError
from cosim.problems import ScenarioError, did_you_mean, key_path, schema_problem
from cosim.scenario.document import read_document
from cosim.scenario.model import Overrides, Scenario
from cosim.scenario.load import load_scenario
from cosim.sweep.cases import CASE_NAME, Case, base_document, canonical, case_id, with_values
from cosim.sweep.varied import Varied, checked

DEFAULT_FIGURE = "summary.png"


@dataclass(frozen=True)
class Sweep:
    path: Path
    name: str
    scenario: Scenario
    varied: dict[str, Varied]  # of the grid and the random samples
    grid_names: tuple[str, ...]
    cases: list[Case]
    folder: Path
    figure: dict  # x, y, group (or None), file (a Path), title
    case_names: tuple[str, ...] = ()  # the named cases, in file order
    scorecard: Optional[dict] = None  # the sweep file's scorecard section (cosim.sweep.scorecard)
    builds: str = "python"  # which builds of the project FMUs the cases run on (BUILDS)
    envelope: Optional[dict] = None  # the sweep file's envelope section (cosim.sweep.envelope)


# ---- the file --------------------------------------------------------------------

def _schema() -> dict:
    return json.loads(resources.files("cosim.sweep").joinpath("sweep.schema.json").read_text())


def _schema_line(error) -> str:
    """``schema_problem``, in the words of a sweep file where a scenario's differ."""
    where = key_path(error.absolute_path)
    if error.validator == "anyOf":
        return f"{where}: needs a grid, random samples or named cases"
    if error.validator == "minItems" and not error.instance:
        return f"{where}: must not be empty"
    if error.validator in ("minItems", "maxItems"):
        meaning = "[mean, standard deviation]" if error.absolute_path[-1] == "normal" else "[low, high]"
        return f"{where}: expected {meaning}, got {error.instance!r}"
    if error.validator in ("minProperties", "maxProperties") and "uniform" in error.schema.get("properties", {}):
        return (f"{where}: a distribution has exactly one of {', '.join(error.schema['properties'])}; "
                f"got {', '.join(map(str, error.instance)) or 'none'}")
    return schema_problem(error)


def _schema_problems(document: dict, path: Path) -> list[str]:
    import jsonschema

    validator = jsonschema.Draft202012Validator(_schema())
    errors = sorted(validator.iter_errors(document), key=lambda e: (list(map(str, e.absolute_path)),
                                                                     e.validator))
    if any(e.validator == "additionalProperties" and not e.absolute_path for e in errors):
        errors = [e for e in errors if e.validator != "anyOf"]  # a misspelt grid is one mistake
    return [f"{path}: {_schema_line(e)}" for e in errors]


def _distribution_problems(distributions: dict) -> list[tuple[str, str]]:
    """(key, problem) of distributions the schema lets through: an empty or reversed range."""
    problems = []
    for name, spec in distributions.items():
        (kind, args), = spec.items()
        where = f"random.variables.{name}.{kind}"
        if kind == "uniform" and not args[0] < args[1]:
            problems.append((where, f"low must be below high, got {args!r}"))
        elif kind == "integers" and not args[0] <= args[1]:
            problems.append((where, f"low must not be above high, got {args!r}"))
        elif kind == "normal" and not args[1] >= 0:
            problems.append((where, f"the standard deviation must be >= 0, got {args[1]!r}"))
    return problems


# ---- names -----------------------------------------------------------------------

def _varied(document: dict, scenario: Scenario,
            path: Path) -> tuple[dict[str, Varied], dict[str, dict[str, Varied]], list[str]]:
    """The grid's and random samples' names, each named case's own, and the problems."""
    grid = document.get("grid", {})
    random = document.get("random", {}).get("variables", {})
    varied, problems = {}, []
    for section, names in (("grid", grid), ("random.variables", random)):
        for name in names:
            if section != "grid" and name in grid:
                problems.append(f"{path}: {section}.{name}: also in the grid; vary a value in one place")
                continue
            resolved = checked(name, scenario, varied)
            if isinstance(resolved, str):
                problems.append(f"{path}: {section}.{name}: {resolved}")
            else:
                varied[name] = resolved
    problems += [f"{path}: {where}: {what}" for where, what in _distribution_problems(random)]
    cases = {}
    for case, values in document.get("cases", {}).items():
        cases[case] = {}
        for name in values:
            clash = "the grid" if name in grid else "random.variables" if name in random else None
            resolved = (f"also in {clash}; vary a value in one place" if clash
                        else checked(name, scenario, {**varied, **cases[case]}, any_value=True))
            if isinstance(resolved, str):
                problems.append(f"{path}: cases.{case}.{name}: {resolved}")
            else:
                cases[case][name] = resolved
    return varied, cases, problems


# ---- the figure ------------------------------------------------------------------

def _figure(document: dict, names: list[str], grid_names: list[str], folder: Path,
            path: Path) -> tuple[dict, list[str]]:
    spec = document.get("figure", {})
    default_group = next((n for n in grid_names if n != spec.get("x", names[0])), None)
    figure = {"x": spec.get("x", names[0]), "y": spec.get("y", "peak_creepage"),
              "group": spec.get("group", default_group),
              "file": (folder / spec.get("file", DEFAULT_FIGURE)).resolve(), "title": spec.get("title")}
    problems = []
    for key in ("x", "group"):
        if figure[key] is not None and figure[key] not in names:
            problems.append(f"{path}: figure.{key}: {figure[key]!r} is not a varied value"
                            f"{did_you_mean(figure[key], names)}")
    if figure["group"] is not None and figure["group"] == figure["x"]:
        problems.append(f"{path}: figure.group: must differ from figure.x")
    from cosim.analysis.key_figures import FIGURES, is_figure  # (pandas: not for cosim run's is_sweep)

    if not is_figure(figure["y"]):
        problems.append(f"{path}: figure.y: unknown key figure {figure['y']!r}{did_you_mean(figure['y'], FIGURES)}; "
                        f"known: {', '.join(FIGURES)}, peak_creepage_phase<k>")
    return figure, problems


# ---- the cases -------------------------------------------------------------------

def _samples(random: dict) -> list[dict]:
    """The random samples, one dict per sample; each variable drawn in file order from one generator."""
    import numpy as np

    if not random:
        return [{}]
    rng = np.random.default_rng(random["seed"])
    n = int(random["samples"])
    columns = {}
    for name, spec in random["variables"].items():
        (kind, args), = spec.items()
        if kind == "uniform":
            columns[name] = [float(v) for v in rng.uniform(args[0], args[1], n)]
        elif kind == "normal":
            columns[name] = [float(v) for v in rng.normal(args[0], args[1], n)]
        elif kind == "integers":
            columns[name] = [int(v) for v in rng.integers(args[0], args[1], n, endpoint=True)]
        else:
            columns[name] = [args[int(k)] for k in rng.integers(0, len(args), n)]
    return [{name: values[k] for name, values in columns.items()} for k in range(n)]


def case_values(document: dict) -> list[tuple[Optional[str], dict]]:
    """Every case's name (None without named cases) and values: each named case (in file order)
    with each grid combination (in file order) with each random sample."""
    grid = document.get("grid", {})
    combinations = [dict(zip(grid, values)) for values in itertools.product(*grid.values())]
    samples = _samples(document.get("random", {}))
    named = document.get("cases") or {None: {}}
    return [(name, {**values, **combination, **sample}) for name, values in named.items()
            for combination in combinations for sample in samples]


def _cases(document: dict, sweep_doc: dict, varied: dict[str, Varied], case_varied: dict[str, dict[str, Varied]],
           scenario: Scenario, folder: Path) -> list[Case]:
    from cosim.fmu.fmu_info import file_sha256

    fmu_hashes = {name: file_sha256(fmu.path) for name, fmu in scenario.fmus.items()}
    cases = []
    for index, (name, values) in enumerate(case_values(sweep_doc)):
        case_document = with_values(document, values, {**varied, **case_varied.get(name, {})})
        digest = hashlib.sha256(canonical({"document": case_document, "fmus": fmu_hashes,
                                            "values": values})).hexdigest()
        identifier = case_id(index, values, name)
        cases.append(Case(index, identifier, values, folder / "cases" / identifier, case_document, digest, name))
    return cases


def _fmu_files(document: dict, path: Path, scenario_path: Path, given: dict[str, str]) -> dict[str, Path]:
    """The FMU files that replace the scenario's: the sweep file's ``fmus`` (relative to it), then
    ``given`` (``--fmu``, relative to the working directory); one line per unknown instance or
    missing file."""
    instances = read_document(scenario_path).get("fmus")
    instances = instances if isinstance(instances, dict) else {}
    sources = [(f"{path}: fmus.{name}", name, text, path.parent / text)
               for name, text in document.get("fmus", {}).items()]
    sources += [(f"--fmu {name}={text}", name, text, Path(text)) for name, text in given.items()]
    files, problems = {}, []
    for where, name, text, file in sources:
        if name not in instances:
            problems.append(f"{where}: unknown instance {name!r}{did_you_mean(name, instances)}; "
                            f"the scenario has {', '.join(map(str, instances))}")
        elif not file.is_file():
            problems.append(f"{where}: FMU file {text} not found (looked for {file.resolve()})")
        else:
            files[name] = file.resolve()
    if problems:
        raise ScenarioError(problems)
    return files


def is_sweep(path: Path) -> bool:
    """A sweep file names a ``scenario``; a scenario has ``fmus``, a study ``runs``."""
    return "scenario" in read_document(Path(path))


BUILDS = ("python", "native-plant", "native")  # a sweep file's ``builds``, --python/--native-plant/--native


def _overrides(builds: str, fmus: dict[str, Path]) -> Overrides:
    return Overrides(fmus=fmus, native_plant=builds == "native-plant", native=builds == "native")


def load_sweep(path: Path, out: Optional[Path] = None, fmus: Optional[dict[str, str]] = None,
               builds: Optional[str] = None) -> Sweep:
    """Read and check a sweep file and its scenario; every case planned, nothing written.
    ``fmus``: instance -> FMU file (``--fmu``) replacing the scenario's and the sweep file's;
    ``builds``: one of ``BUILDS`` in place of the sweep file's (default python)."""
    from cosim.analysis.criteria import spec_problems  # (pandas: not for cosim run's is_sweep)

    from cosim.sweep.study import is_study

    path = Path(path)
    document = read_document(path)
    if "scenario" not in document and ("fmus" in document or "runs" in document):
        raise InputError(f"{path}: is a {'study' if 'runs' in document else 'scenario'}, not a sweep file "
                         f"(which names a scenario); run it with cosim run")
    problems = _schema_problems(document, path)
    if problems:
        raise ScenarioError(problems)
    scenario_path = path.parent / document["scenario"]
    if not scenario_path.is_file():
        raise InputError(f"{path}: scenario: file {document['scenario']} not found (looked for "
                         f"{scenario_path.resolve()})")
    if is_study(scenario_path):
        raise InputError(f"{path}: scenario: {document['scenario']} is a study; a sweep varies one scenario")
    builds = builds or document.get("builds", "python")
    scenario = load_scenario(scenario_path, _overrides(builds, _fmu_files(document, path, scenario_path, fmus or {})))
    if "envelope" in document:
        document = _with_envelope(document, scenario, path)
    varied, case_varied, problems = _varied(document, scenario, path)
    folder = Path(out).resolve() if out is not None else (
        path.parent / document.get("output", {}).get("folder", f"../results/{path.stem}")).resolve()
    grid_names = tuple(document.get("grid", {}))
    case_names = tuple(document.get("cases", {}))
    figure, figure_problems = _figure(document, [*([CASE_NAME] if case_names else []), *document.get("grid", {}),
                                                 *document.get("random", {}).get("variables", {})],
                                      list(grid_names), folder, path)
    if "scorecard" in document:
        problems += [f"{path}: {where}: {what}" for where, what in
                     spec_problems(document["scorecard"], case_names, document.get("grid", {}), scenario.roles)]
    if problems + figure_problems:
        raise ScenarioError(problems + figure_problems)
    cases = _cases(base_document(scenario), document, varied, case_varied, scenario, folder)
    oracle = (document.get("scorecard") or {}).get("oracle")
    if oracle is not None:
        from cosim.analysis.criteria import control_of
        from cosim.sweep.oracle import oracle_cases

        cases += oracle_cases(cases, control_of(document["scorecard"], scenario.roles), scenario, folder,
                              oracle.get("lag", 1))
    return Sweep(path, document.get("name", path.stem), scenario, varied, grid_names, cases, folder, figure,
                 case_names, document.get("scorecard"), builds, document.get("envelope"))


def only_case(sweep: Sweep, name: str) -> Sweep:
    """The sweep with the runs of its named case ``name`` alone (``cosim sweep --case``): the same
    case folders and ids, so a rerun of one case is the run the whole sweep makes of it."""
    import dataclasses

    if name not in sweep.case_names:
        raise InputError(f"--case {name}: {sweep.path} has no named case {name!r}"
                         f"{did_you_mean(name, sweep.case_names)}")
    return dataclasses.replace(sweep, cases=[case for case in sweep.cases if case.name == name], case_names=(name,))


def _with_envelope(document: dict, scenario: Scenario, path: Path) -> dict:
    """The sweep file with its envelope's drawn cases among its named cases (cosim.sweep.envelope)."""
    from cosim.sweep.envelope import ENVELOPE_CASE, envelope_problems, expand_envelope

    problems = [f"{path}: {where}: {what}" for where, what in envelope_problems(document["envelope"])]
    drawn = {ENVELOPE_CASE.format(i) for i in range(1, document["envelope"]["samples"] + 1)}
    clash = sorted(set(document.get("cases") or {}) & drawn)
    problems += [f"{path}: cases.{name}: the name of a drawn envelope case; name it otherwise" for name in clash]
    if problems:
        raise ScenarioError(problems)
    return expand_envelope(document, scenario.document, scenario.roles)


