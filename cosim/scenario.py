"""Scenario files: load, check, and resolve into what the master runs.

Checking happens in two passes, both before anything runs, and every problem is
collected (not just the first): the JSON schema (``scenario.schema.json``) checks
structure, keys and types; resolution then checks the scenario against the FMUs'
model descriptions (variables, causalities, types, steps). Each problem is one
line: ``<file>: <key>: <what is wrong>``. The format is documented in
``docs/scenario-format.md``.

Times are held as integer nanoseconds, as libcosim does, so that step ratios and
the output grid are exact.
"""
from __future__ import annotations

import fnmatch
import json
import math
import re
import zipfile
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Callable, Optional

import yaml

from traction_physics.parameters import ParameterError

from . import signals
from .errors import InputError
from .native_build import NATIVE_FMU_NAMES
from .problems import ScenarioError, did_you_mean, key_path, schema_problem
from .simulator import Variable, variables_of

NS = 1_000_000_000  # nanoseconds per second


@dataclass(frozen=True)
class FmuInstance:
    name: str
    path: Path
    step_ns: int
    parameters: dict
    variables: dict[str, Variable]
    model_description: Any = field(repr=False)
    own_process: bool = False  # process: own (cosim.remote)


@dataclass(frozen=True)
class Connection:
    source: tuple[str, str]
    target: tuple[str, str]


@dataclass(frozen=True)
class InputSignal:
    target: tuple[str, str]
    signal: Callable[[float], float]
    where: str


@dataclass(frozen=True)
class Event:
    time: float
    target: tuple[str, str]
    action: str
    value: float


@dataclass(frozen=True)
class Output:
    csv: Path
    interval_ns: int
    columns: list[tuple[str, str]]
    figures: list[dict]


@dataclass(frozen=True)
class Scenario:
    path: Path
    name: str
    description: str
    start_ns: int
    stop_ns: int
    base_ns: int
    algorithm: str
    order: list[str]
    fmus: dict[str, FmuInstance]
    connections: list[Connection]
    inputs: list[InputSignal]
    events: list[Event]
    output: Output
    warnings: list[str]
    document: dict = field(repr=False)

    @property
    def start_time(self) -> float:
        return self.start_ns / NS

    @property
    def stop_time(self) -> float:
        return self.stop_ns / NS


#: The folder name that makes a project FMU's path choose its native (C) build
NATIVE_FOLDER = "native"


@dataclass
class Overrides:
    """What the command line changes: --set, --stop-time, --step, --out; and, for a sweep's
    ``fmus`` and ``--fmu``, FMU files that replace instances' own (not built)."""

    set: dict[str, str] = field(default_factory=dict)
    stop_time: Optional[float] = None
    steps: dict[str, float] = field(default_factory=dict)
    out: Optional[Path] = None
    fmus: dict[str, Path] = field(default_factory=dict)
    native_plant: bool = False  # --native-plant: the motor and the rig from fmus/native/ (docs/native.md)
    algorithm: Optional[str] = None  # --algorithm: the master algorithm instead of the scenario's


# ---- reading --------------------------------------------------------------------

class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's numbers: ``1e-4`` and ``1E-4`` are floats.

    PyYAML follows YAML 1.1, whose float needs a dot (``1.0e-4``), so ``1e-4`` would be
    the string '1e-4'; an engineer writes it without one. The resolvers are copied, not
    shared, so PyYAML's own SafeLoader is left as it is.
    """


_Loader.yaml_implicit_resolvers = {first: list(resolvers)
                                   for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()}
_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def read_document(path: Path) -> dict:
    """Parse a YAML file safely (no code executes); InputError naming the file otherwise."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: file not found") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read the file ({exc})") from None
    try:
        document = yaml.load(text, Loader=_Loader)  # safe: no tag constructs an object
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f":{mark.line + 1}:{mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise InputError(f"{path}{where}: YAML syntax error: {problem}") from None
    except Exception as exc:  # a tagged scalar PyYAML cannot construct (!!timestamp x, 2001-13-45)
        raise InputError(f"{path}: YAML value error: {exc}") from None
    if not isinstance(document, dict):
        raise InputError(f"{path}: expected a mapping of scenario keys at the top level, "
                         f"got {type(document).__name__}")
    _check_aliases(document, path)
    return document


#: More values than a scenario needs (long tables belong in a csv signal): only alias
#: expansion ("billion laughs") gets there.
MAX_DOCUMENT_NODES = 1_000_000


def _check_aliases(document, path: Path) -> None:
    """Refuse a YAML alias that contains itself, or aliases that expand without bound."""
    count, stack = 0, [(document, ())]
    while stack:
        node, ancestors = stack.pop()
        count += 1
        if count > MAX_DOCUMENT_NODES:
            raise InputError(f"{path}: the document expands to more than {MAX_DOCUMENT_NODES:,} "
                             f"values (nested YAML aliases?)")
        children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
        for child in children:
            if isinstance(child, (dict, list)):
                if id(child) in ancestors or child is node:
                    raise InputError(f"{path}: a YAML alias refers to a value that contains it")
                stack.append((child, ancestors + (id(node),)))


def _schema() -> dict:
    return json.loads(resources.files("cosim").joinpath("scenario.schema.json").read_text())


def schema_errors(document: dict) -> list:
    """The scenario schema's ValidationErrors of ``document``, in the order of their key paths."""
    import jsonschema

    validator = jsonschema.Draft202012Validator(_schema())
    return sorted(validator.iter_errors(document), key=lambda e: (list(map(str, e.absolute_path)), e.validator))


# ---- resolving ------------------------------------------------------------------

def to_ns(seconds: float) -> Optional[int]:
    """Seconds as integer nanoseconds, or None if not a whole number of nanoseconds."""
    if not math.isfinite(seconds):
        return None
    ns = round(seconds * NS)
    return ns if abs(ns - seconds * NS) <= 1e-6 * max(1.0, abs(seconds * NS)) else None


def _parse_value(text: str):
    lowered = text.strip().lower()
    if lowered in ("true", "false"):
        return lowered == "true"
    return float(text)


class _Resolver:
    """Builds a Scenario from a checked document; collects every problem."""

    def __init__(self, document: dict, path: Path, overrides: Overrides, build: bool):
        self.doc = document
        self.path = Path(path)
        self.base_dir = self.path.parent
        self.overrides = overrides
        self.build = build
        self.problems: list[str] = []
        self.warnings: list[str] = []

    def problem(self, where: str, message: str) -> None:
        self.problems.append(f"{self.path}: {where}: {message}")

    # -- FMUs
    def load_fmus(self) -> dict[str, tuple[Path, Any]]:
        loaded = {}
        for name, spec in self.doc["fmus"].items():
            where = f"fmus.{name}.path"
            replaced = self.overrides.fmus.get(name)
            path = Path(replaced).resolve() if replaced else (self.base_dir / spec["path"]).resolve()
            if self.overrides.native_plant and not replaced and spec.get("build") in NATIVE_FMU_NAMES:
                path = path.parent / NATIVE_FOLDER / path.name
            if spec.get("build") and not replaced and self.build:
                if not self._build(name, spec["build"], path):
                    continue
            md = self._model_description(where, str(replaced or spec["path"]), path)
            if md is not None:
                loaded[name] = (path, md)
        return loaded

    def _build(self, name: str, fmu_name: str, path: Path) -> bool:
        from .fmu_build import FMU_NAMES, build

        if fmu_name not in FMU_NAMES:
            self.problem(f"fmus.{name}.build", f"unknown project FMU {fmu_name!r}"
                         f"{did_you_mean(fmu_name, FMU_NAMES)}; expected one of {', '.join(FMU_NAMES)}")
            return False
        if path.name != f"{fmu_name}.fmu":
            self.problem(f"fmus.{name}.path", f"a project FMU built from {fmu_name} must be named "
                         f"{fmu_name}.fmu, got {path.name}")
            return False
        if path.parent.name == NATIVE_FOLDER:  # the path chooses the build: fmus/native/ is the C one
            from .native_build import build_native

            if fmu_name not in NATIVE_FMU_NAMES:
                self.problem(f"fmus.{name}.path", f"{fmu_name} has no native build (native builds: "
                             f"{', '.join(NATIVE_FMU_NAMES)}); use ../fmus/{fmu_name}.fmu")
                return False
            build_native(fmu_name, path.parent)
            return True
        build(fmu_name, path.parent)
        return True

    def _model_description(self, where: str, given: str, path: Path):
        from fmpy import read_model_description

        if not path.is_file():
            self.problem(where, f"FMU file {given} not found (looked for {path})")
            return None
        try:
            with zipfile.ZipFile(path) as archive:
                names = archive.namelist()
        except (zipfile.BadZipFile, OSError):
            self.problem(where, f"{given} is not an FMU (not a zip archive)")
            return None
        unsafe = [n for n in names if n.startswith(("/", "\\")) or ".." in Path(n).parts or ":" in n]
        if unsafe:
            self.problem(where, f"{given} has an archive entry that escapes its folder "
                         f"({unsafe[0]!r}); refusing to extract it")
            return None
        if "modelDescription.xml" not in names:
            self.problem(where, f"{given} is not an FMU (no modelDescription.xml)")
            return None
        try:
            version = fmi_version(path)
        except Exception as exc:  # ElementTree.ParseError, or a damaged archive member
            self.problem(where, f"{given}: unreadable modelDescription.xml ({exc})")
            return None
        if version != "2.0":
            self.problem(where, f"{given} is an FMI {version} FMU; only FMI 2.0 is supported")
            return None
        try:
            md = read_model_description(str(path), validate=False)
        except Exception as exc:  # fmpy raises plain exceptions for malformed XML
            self.problem(where, f"{given}: unreadable modelDescription.xml ({exc})")
            return None
        if md.coSimulation is None:
            self.problem(where, f"{given} is a model-exchange-only FMU; a co-simulation FMU is needed")
            return None
        return md

    # -- times and steps
    def times(self, loaded) -> tuple[int, int, int, dict[str, int]]:
        start = self.doc.get("start_time", 0.0)
        stop = self.overrides.stop_time if self.overrides.stop_time is not None else self.doc["stop_time"]
        start_ns, stop_ns = to_ns(start), to_ns(stop)
        if start_ns is None:
            self.problem("start_time", f"{start!r} s is not a whole number of nanoseconds")
        if stop_ns is None:
            self.problem("stop_time", f"{stop!r} s is not a whole number of nanoseconds")
        if start_ns is not None and stop_ns is not None and stop_ns <= start_ns:
            self.problem("stop_time", f"must be after start_time ({start!r} s), got {stop!r} s")
        steps = {}
        for name in self.doc["fmus"]:
            step = self.overrides.steps.get(name, self.doc["fmus"][name].get("step", self.doc.get("base_step")))
            where = f"fmus.{name}.step"
            if step is None:
                self.problem(where, "missing: give the FMU a step or the scenario a base_step")
                continue
            if not step > 0:
                self.problem(where, f"must be > 0 s, got {step!r}")
                continue
            ns = to_ns(step)
            if ns is None or ns == 0:
                self.problem(where, f"{step!r} s is not a whole number of nanoseconds")
                continue
            steps[name] = ns
        base_ns = self._base_step(steps)
        if base_ns and start_ns is not None and stop_ns is not None and stop_ns > start_ns:
            for name, ns in steps.items():
                if (stop_ns - start_ns) % ns:
                    self.problem(f"fmus.{name}.step", f"{ns / NS!r} s does not divide the run "
                                 f"({(stop_ns - start_ns) / NS!r} s from start_time to stop_time)")
        return start_ns or 0, stop_ns or 0, base_ns or 0, steps

    def _base_step(self, steps: dict[str, int]) -> Optional[int]:
        if not steps:
            return None
        given = self.doc.get("base_step")
        if given is None:
            return math.gcd(*steps.values())
        base = to_ns(given)
        if base is None:
            self.problem("base_step", f"{given!r} s is not a whole number of nanoseconds")
            return None
        for name, ns in steps.items():
            if ns % base:
                self.problem(f"fmus.{name}.step", f"{ns / NS!r} s is not an integer multiple of "
                             f"the base step {given!r} s")
        return base

    # -- variables
    def port(self, where: str, text: str, loaded) -> Optional[tuple[str, str]]:
        instance, dot, variable = text.partition(".")
        if not dot or not variable:
            self.problem(where, f"{text!r} must be instance.variable")
            return None
        if instance not in self.doc["fmus"]:
            self.problem(where, f"unknown instance {instance!r}{did_you_mean(instance, self.doc['fmus'])}")
            return None
        if instance not in loaded:
            return None  # its FMU could not be read; already reported
        variables = variables_of(loaded[instance][1])
        if variable not in variables:
            self.problem(where, f"{instance} has no variable {variable!r}{did_you_mean(variable, variables)}")
            return None
        return instance, variable

    def variable(self, port, loaded) -> Variable:
        return variables_of(loaded[port[0]][1])[port[1]]

    def connections(self, loaded) -> list[Connection]:
        result = []
        for k, spec in enumerate(self.doc.get("connections", [])):
            targets = spec["to"] if isinstance(spec["to"], list) else [spec["to"]]
            source = self.port(f"connections[{k}].from", spec["from"], loaded)
            for j, target_text in enumerate(targets):
                where = f"connections[{k}].to" + (f"[{j}]" if isinstance(spec["to"], list) else "")
                target = self.port(where, target_text, loaded)
                if source is None or target is None:
                    continue
                src, dst = self.variable(source, loaded), self.variable(target, loaded)
                if src.causality != "output":
                    self.problem(f"connections[{k}].from", f"{spec['from']} is {_article(src.causality)}, "
                                 f"not an output: only outputs can be connected from")
                    continue
                if dst.causality != "input":
                    self.problem(where, f"{target_text} is {_article(dst.causality)}, not an input: "
                                 f"only inputs can be connected to")
                    continue
                if src.type != dst.type:
                    self.problem(where, f"type mismatch: {spec['from']} is {src.type}, "
                                 f"{target_text} is {dst.type}")
                    continue
                result.append(Connection(source, target))
        return result

    def inputs(self, loaded) -> list[InputSignal]:
        result = []
        specs = dict(self.doc.get("inputs", {}))
        for text, value in self.overrides.set.items():
            port = self.port(f"--set {text}", text, loaded)
            if port is None:
                continue
            causality = self.variable(port, loaded).causality
            if causality == "input":
                specs[text] = _parse_override(value, f"--set {text}", self)
            elif causality != "parameter":
                self.problem(f"--set {text}", f"{text} is {_article(causality)}; only parameters "
                             f"and inputs can be set")
        for text, spec in specs.items():
            where = f"inputs.{text}" if not text.startswith("--") else text
            port = self.port(where, text, loaded)
            if port is None:
                continue
            var = self.variable(port, loaded)
            if not (var.causality == "input" or (var.causality == "parameter" and var.variability == "tunable")):
                kind = f"a {var.variability} parameter" if var.causality == "parameter" else _article(var.causality)
                self.problem(where, f"{text} is {kind}: signals drive only inputs and tunable parameters"
                             + ("; set it under fmus.<instance>.parameters" if var.causality == "parameter" else ""))
                continue
            signal = self._signal(where, spec)
            if signal is not None:
                result.append(InputSignal(port, signal, where))
        return result

    def _signal(self, where: str, spec):
        try:
            if not isinstance(spec, dict):
                return signals.Constant(float(spec))
            (kind, body), = spec.items()
            if kind == "value":
                return signals.Constant(float(body))
            if kind == "steps":
                return signals.Steps(tuple(float(t) for t, _ in body), tuple(float(v) for _, v in body))
            if kind == "ramp":
                return signals.Ramp(body["start"], body["duration"], body["from"], body["to"])
            if kind == "table":
                return signals.Table(tuple(body["time"]), tuple(body["value"]),
                                     body.get("interpolation", "linear"))
            return signals.table_from_csv(self.base_dir / body["file"], body["column"],
                                          body.get("time_column", "time"),
                                          body.get("interpolation", "linear"))
        except (signals.SignalError, ParameterError) as exc:
            self.problem(where, str(exc))
            return None

    def parameters(self, loaded) -> dict[str, dict]:
        result = {}
        for name, (path, md) in loaded.items():
            variables = variables_of(md)
            values = dict(self.doc["fmus"][name].get("parameters", {}))
            for text, value in self.overrides.set.items():
                instance, _, variable = text.partition(".")
                if instance == name and variable in variables and variables[variable].causality == "parameter":
                    values[variable] = _parse_override(value, f"--set {text}", self)
            checked = {}
            for variable, value in values.items():
                where = f"fmus.{name}.parameters.{variable}"
                var = variables.get(variable)
                if var is None:
                    self.problem(where, f"{name} has no variable {variable!r}{did_you_mean(variable, variables)}")
                elif var.causality not in ("parameter", "input"):
                    self.problem(where, f"{name}.{variable} is {_article(var.causality)}; "
                                 f"only parameters and input start values can be set")
                elif problem := _type_problem(var, value):
                    self.problem(where, problem)
                else:
                    checked[variable] = value
            result[name] = checked
        return result

    def events(self, loaded, start_ns, stop_ns) -> list[Event]:
        result = []
        for k, spec in enumerate(self.doc.get("events", [])):
            where = f"events[{k}]"
            port = self.port(f"{where}.variable", spec["variable"], loaded)
            if to_ns(spec["time"]) is None or not start_ns <= to_ns(spec["time"]) <= stop_ns:
                self.problem(f"{where}.time", f"must lie between start_time and stop_time, got {spec['time']!r}")
                continue
            if spec["action"] != "reset" and "value" not in spec:
                self.problem(where, f"action {spec['action']!r} needs a value")
                continue
            if port is None:
                continue
            var = self.variable(port, loaded)
            if not (var.causality == "input" or (var.causality == "parameter" and var.variability == "tunable")):
                self.problem(f"{where}.variable", f"{spec['variable']} is {_article(var.causality)}: "
                             f"events act on inputs and tunable parameters")
                continue
            result.append(Event(float(spec["time"]), port, spec["action"], float(spec.get("value", 0.0))))
        return result

    def check_drivers(self, connections, inputs, loaded) -> None:
        """No input may have two sources; an undriven input keeps its start value (warning)."""
        drivers: dict[tuple[str, str], str] = {}
        for k, c in enumerate(connections):
            self._drive(drivers, c.target, f"a connection from {'.'.join(c.source)}")
        for signal in inputs:
            self._drive(drivers, signal.target, signal.where)
        for name, (path, md) in loaded.items():
            for var in variables_of(md).values():
                if var.causality == "input" and (name, var.name) not in drivers:
                    self.warnings.append(f"{self.path}: {name}.{var.name} is not connected and has no "
                                         f"signal; it keeps its start value {var.start}")

    def _drive(self, drivers, target, origin):
        name = ".".join(target)
        if target in drivers:
            self.problem(f"{name}", f"driven by two sources: {drivers[target]} and {origin}")
        else:
            drivers[target] = origin

    def order(self, connections) -> list[str]:
        names = list(self.doc["fmus"])
        given = self.doc.get("order")
        if given is None:
            return derive_order(names, connections)
        unknown = [n for n in given if n not in names]
        for n in unknown:
            self.problem("order", f"unknown instance {n!r}{did_you_mean(n, names)}")
        missing = [n for n in names if n not in given]
        if missing and not unknown:  # a misspelt name is one mistake, not two
            self.problem("order", f"must list every instance; missing {', '.join(missing)}")
        return list(given)

    def output(self, loaded, base_ns) -> Output:
        spec = self.doc.get("output", {})
        if self.overrides.out is not None:
            csv = Path(self.overrides.out).resolve()
        else:
            csv = (self.base_dir / spec.get("csv", f"../results/{self.path.stem}.csv")).resolve()
            if self.overrides.native_plant:
                csv = csv.with_name(f"{csv.stem}-native-plant.csv")
        interval = spec.get("interval")
        interval_ns = to_ns(interval) if interval is not None else base_ns
        if interval is not None and (interval_ns is None or (base_ns and interval_ns % base_ns)):
            self.problem("output.interval", f"{interval!r} s is not a multiple of the base step "
                         f"{base_ns / NS!r} s")
        columns = []
        patterns = spec.get("variables", ["*"])
        all_ports = [(n, v.name) for n, (_, md) in loaded.items() for v in variables_of(md).values()
                     if v.type in ("Real", "Integer", "Boolean")]
        wildcard = set("*?[")
        for k, pattern in enumerate(patterns):
            # a wildcard selects inputs and outputs; an exact name selects any variable
            matches = [p for p in all_ports if fnmatch.fnmatchcase(".".join(p), pattern)
                       and (not wildcard & set(pattern)
                            or variables_of(loaded[p[0]][1])[p[1]].causality in ("input", "output"))]
            if not matches and len(loaded) == len(self.doc["fmus"]):
                hint = did_you_mean(pattern, [".".join(p) for p in all_ports])
                self.problem(f"output.variables[{k}]", f"{pattern!r} matches no variable{hint}")
            columns += [p for p in matches if p not in columns]
        figures = list(spec.get("figures", []))
        names = {".".join(p) for p in columns} | {"time"}
        for k, fig in enumerate(figures):
            ys = fig["y"] if isinstance(fig["y"], list) else [fig["y"]]
            for col in [fig.get("x", "time"), *ys]:
                if col not in names:
                    self.problem(f"output.figures[{k}]", f"{col!r} is not a recorded column"
                                 f"{did_you_mean(col, names)}")
        return Output(csv, interval_ns or 0, columns, figures)


def _article(causality: str) -> str:
    return {"output": "an output", "input": "an input", "parameter": "a parameter",
            "local": "a local variable", "independent": "the independent variable",
            "calculatedParameter": "a calculated parameter"}.get(causality, causality)


def _type_problem(var: Variable, value) -> str:
    if var.type == "Boolean" and not isinstance(value, bool):
        return f"{var.name} is Boolean: expected true or false, got {value!r}"
    if var.type in ("Real", "Integer") and (isinstance(value, bool) or not isinstance(value, (int, float))):
        return f"{var.name} is {var.type}: expected a number, got {value!r}"
    if var.type == "Integer" and not float(value).is_integer():
        return f"{var.name} is Integer: expected a whole number, got {value!r}"
    if var.type == "String" and not isinstance(value, str):
        return f"{var.name} is String: expected text, got {value!r}"
    return ""


def _parse_override(text, where: str, resolver: _Resolver):
    if not isinstance(text, str):
        return text
    try:
        return _parse_value(text)
    except ValueError:
        resolver.problems.append(f"{where}: expected a number or true/false, got {text!r}")
        return 0.0


def fmi_version(fmu: Path) -> str:
    """The fmiVersion attribute of an FMU's modelDescription.xml, read before fmpy parses it
    (fmpy's FMI 2.0 reader fails on FMI 3.0 variables before it reports the version)."""
    from xml.etree import ElementTree

    with zipfile.ZipFile(fmu) as archive, archive.open("modelDescription.xml") as xml:
        for _, element in ElementTree.iterparse(xml, events=("start",)):
            return element.get("fmiVersion", "(unstated)")
    return "(unstated)"


def derive_order(names: list[str], connections: list[Connection]) -> list[str]:
    """A Gauss-Seidel order: producers before consumers where the graph allows (Kahn);
    a cycle is broken at the instance declared first."""
    consumers = {n: set() for n in names}
    producers = {n: set() for n in names}
    for c in connections:
        if c.source[0] != c.target[0]:
            consumers[c.source[0]].add(c.target[0])
            producers[c.target[0]].add(c.source[0])
    order, remaining = [], list(names)
    while remaining:
        ready = [n for n in remaining if not (producers[n] & set(remaining))]
        chosen = ready[0] if ready else remaining[0]
        order.append(chosen)
        remaining.remove(chosen)
    return order


#: What a resolution step may raise when it meets a part of the document the schema refused
_MALFORMED = (KeyError, TypeError, AttributeError, ValueError, IndexError, ArithmeticError)
#: The top-level keys each resolution step reads: a step runs after schema problems only where
#: none of them has one (else its findings would be consequences of those, not problems of their own)
_STEP_READS = {
    "load_fmus": {"fmus"},
    "times": {"fmus", "start_time", "stop_time", "base_step"},
    "connections": {"fmus", "connections"},
    "inputs": {"fmus", "inputs"},
    "parameters": {"fmus"},
    "events": {"fmus", "events", "start_time", "stop_time", "base_step"},
    "output": {"fmus", "output", "start_time", "stop_time", "base_step"},
    "check_drivers": {"fmus", "connections", "inputs"},
    "order": {"fmus", "order", "algorithm", "connections"},
}


def _later_problems(document: dict, path: Path, overrides: Overrides, build: bool, errors: list) -> list[str]:
    """After the schema's ``errors``, the problems the resolution still finds in the parts the
    schema accepted, so that every independent problem is reported at once: a step runs only
    where every key it reads passed the schema, and is left out where it meets a malformed part."""
    broken = {str(e.absolute_path[0]) if e.absolute_path else "" for e in errors}
    if "" in broken:  # a problem of the whole document (a missing required key, an unknown one)
        return []
    r = _Resolver(document, path, overrides, build)

    def attempt(step: str, *args, default=None):
        if _STEP_READS[step] & broken:
            return default
        try:
            return getattr(r, step)(*args)
        except _MALFORMED:
            return default

    loaded = attempt("load_fmus", default={})
    times = attempt("times", loaded)
    connections = attempt("connections", loaded, default=[])
    inputs = attempt("inputs", loaded, default=[])
    attempt("parameters", loaded)
    if times is not None:
        attempt("events", loaded, times[0], times[1])
        attempt("output", loaded, times[2])
    attempt("check_drivers", connections, inputs, loaded)
    attempt("order", connections)
    return r.problems


def load_scenario(path: Path, overrides: Optional[Overrides] = None, build: bool = True) -> Scenario:
    """Read, check and resolve a scenario; ScenarioError lists every problem found."""
    path = Path(path)
    overrides = overrides or Overrides()
    document = read_document(path)
    errors = schema_errors(document)
    if errors:
        problems = [f"{path}: {schema_problem(e)}" for e in errors]
        raise ScenarioError(problems + [p for p in _later_problems(document, path, overrides, build, errors)
                                        if p not in problems])
    r = _Resolver(document, path, overrides, build)
    for name in overrides.steps:
        if name not in document["fmus"]:
            r.problems.append(f"--step {name}: unknown instance{did_you_mean(name, document['fmus'])}")
    loaded = r.load_fmus()
    start_ns, stop_ns, base_ns, steps = r.times(loaded)
    connections = r.connections(loaded)
    inputs = r.inputs(loaded)
    parameters = r.parameters(loaded)
    events = r.events(loaded, start_ns, stop_ns)
    r.check_drivers(connections, inputs, loaded)
    order = r.order(connections)
    output = r.output(loaded, base_ns)
    if r.problems:
        raise ScenarioError(r.problems)
    fmus = {name: FmuInstance(name, path_, steps[name], parameters[name], variables_of(md), md,
                              own_process=document["fmus"][name].get("process") == "own")
            for name, (path_, md) in loaded.items()}
    return Scenario(path=path, name=document.get("name", path.stem),
                    description=document.get("description", ""), start_ns=start_ns, stop_ns=stop_ns,
                    base_ns=base_ns, order=order,
                    algorithm=overrides.algorithm or document.get("algorithm", "gauss-seidel"),
                    fmus=fmus, connections=connections, inputs=inputs, events=events, output=output,
                    warnings=r.warnings, document=document)


__all__ = ["Scenario", "Overrides", "ScenarioError", "load_scenario", "read_document", "key_path"]
