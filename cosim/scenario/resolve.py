"""Resolution: a schema-checked scenario document checked against the FMUs' model descriptions
(variables, causalities, types, steps) and turned, part by part, into the pieces of
``cosim.scenario.model.Scenario``. Every problem is collected, one line each:
``<file>: <key>: <what is wrong>``; ``cosim.scenario.load`` runs the parts in order.
"""
from __future__ import annotations

import fnmatch
import math
from pathlib import Path
from typing import Any, Optional

from traction_physics.parameters import ParameterError

from cosim.analysis.roles import SIGNATURES, role_candidates, to_role_names
from cosim.fmu.fmu_info import Variable, variables_of
from cosim.problems import did_you_mean
from cosim.scenario import signals
from cosim.scenario.document import article
from cosim.scenario.fmu_files import load_fmus
from cosim.scenario.values import parse_override, type_problem
from cosim.scenario.model import NS, Connection, Event, InputSignal, Output, Overrides, derive_order, to_ns


#: an input an FMU reads only when a Boolean parameter of its is true: input -> parameter (the
#: controller's speed reference, docs/line-speed.md); undriven while it is read, it is an error
READ_WITH = {"omega_roller": "speed_reference"}


class Resolver:
    """Builds a Scenario from a checked document; collects every problem."""

    def __init__(self, document: dict, path: Path, overrides: Overrides, build: bool):
        self.doc = document
        self.path = Path(path)
        self.base_dir = self.path.parent
        self.overrides = overrides
        self.build = build
        self.problems: list[str] = []
        self.warnings: list[str] = []
        self.built: list[Path] = []  # the project FMUs (re)built for this scenario, fmu_files

    def problem(self, where: str, message: str) -> None:
        self.problems.append(f"{self.path}: {where}: {message}")
    # -- FMUs
    def load_fmus(self) -> dict[str, tuple[Path, Any]]:
        return load_fmus(self.doc, self.path, self.overrides, self.build, self.problem, self.built)

    # -- roles
    def roles(self, loaded) -> dict[str, str]:
        """{role: instance}: the document's ``roles`` (an instance, or a prefix inside one: plant.rig,
        checked against its outputs), the rest inferred from the FMUs' outputs."""
        given = self.doc.get("roles", {})
        outputs = {name: [v.name for v in variables_of(md).values() if v.causality == "output"]
                   for name, (_, md) in loaded.items()}
        for role, instance in given.items():
            base = instance.partition(".")[0]
            if base not in self.doc["fmus"]:
                self.problem(f"roles.{role}", f"unknown instance {instance!r}{did_you_mean(instance, self.doc['fmus'])}")
            elif base in outputs:  # the outputs as the role reads them (to_role_names: a prefix, plant.rig, too)
                as_role = to_role_names((f"{base}.{n}" for n in outputs[base]), {role: instance})
                missing = sorted(SIGNATURES[role] - {c.partition(".")[2] for c in as_role.values()})
                if missing:
                    self.problem(f"roles.{role}", f"{instance} has no output {', '.join(missing)}: not a {role}")
        if len(set(given.values())) < len(given):
            self.problem("roles", "an instance plays one role at most")
        candidates = role_candidates({n: o for n, o in outputs.items() if n not in given.values()})
        for role, names in candidates.items():
            if role not in given and len(names) > 1:
                self.warnings.append(f"{' and '.join(names)} could each be the {role}: name it under roles: "
                                     f"(key figures need the {role})")
        return {**{role: names[0] for role, names in candidates.items() if len(names) == 1 and role not in given},
                **given}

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
                    self.problem(f"connections[{k}].from", f"{spec['from']} is {article(src.causality)}, "
                                 f"not an output: only outputs can be connected from")
                    continue
                if dst.causality != "input":
                    self.problem(where, f"{target_text} is {article(dst.causality)}, not an input: "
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
                if (parsed := parse_override(value, f"--set {text}", self.problems)) is not None:
                    specs[text] = parsed
            elif causality != "parameter":
                self.problem(f"--set {text}", f"{text} is {article(causality)}; only parameters "
                             f"and inputs can be set")
        for text, spec in specs.items():
            where = f"inputs.{text}" if not text.startswith("--") else text
            port = self.port(where, text, loaded)
            if port is None:
                continue
            var = self.variable(port, loaded)
            if not (var.causality == "input" or (var.causality == "parameter" and var.variability == "tunable")):
                kind = f"a {var.variability} parameter" if var.causality == "parameter" else article(var.causality)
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
                    if (parsed := parse_override(value, f"--set {text}", self.problems)) is not None:
                        values[variable] = parsed
            checked = {}
            for variable, value in values.items():
                where = f"fmus.{name}.parameters.{variable}"
                var = variables.get(variable)
                if var is None:
                    self.problem(where, f"{name} has no variable {variable!r}{did_you_mean(variable, variables)}")
                elif var.causality not in ("parameter", "input"):
                    self.problem(where, f"{name}.{variable} is {article(var.causality)}; "
                                 f"only parameters and input start values can be set")
                elif problem := type_problem(var, value):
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
                self.problem(f"{where}.variable", f"{spec['variable']} is {article(var.causality)}: "
                             f"events act on inputs and tunable parameters")
                continue
            result.append(Event(float(spec["time"]), port, spec["action"], float(spec.get("value", 0.0))))
        return result

    def check_drivers(self, connections, inputs, loaded, parameters=None) -> None:
        """No input may have two sources; an undriven input keeps its start value (warning), except
        an input that a Boolean parameter of its FMU switches (``READ_WITH``): undriven while it is
        read, an error; while it is not, nothing."""
        drivers: dict[tuple[str, str], str] = {}
        for k, c in enumerate(connections):
            self._drive(drivers, c.target, f"a connection from {'.'.join(c.source)}")
        for signal in inputs:
            self._drive(drivers, signal.target, signal.where)
        for name, (path, md) in loaded.items():
            variables = variables_of(md)
            for var in variables.values():
                if var.causality != "input" or (name, var.name) in drivers:
                    continue
                switch = READ_WITH.get(var.name)
                if switch in variables:  # read only while the switch is true: else nothing to warn of
                    if (parameters or {}).get(name, {}).get(switch) is True:
                        self.problem(f"fmus.{name}.parameters.{switch}",
                                     f"is true, so {name} reads {var.name}, which is not connected and has no "
                                     f"signal: it would read {var.start} (a train standing still); connect the "
                                     f"vehicle's speed to it, e.g. {{from: rig.omega_roller, to: {name}.{var.name}}}")
                    continue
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
            csv = csv.with_name(f"{csv.stem}{self.overrides.build_suffix}.csv")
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
        if any("zooms" in fig for fig in figures):  # (plotting imports pandas: not for a plain run)
            from cosim.analysis.plotting import zoom_problems
        for k, fig in enumerate(figures):
            for problem in (zoom_problems(fig) if "zooms" in fig else []):
                self.problem(f"output.figures[{k}].{problem.partition(': ')[0]}", problem.partition(": ")[2])
            ys = fig["y"] if isinstance(fig["y"], list) else [fig["y"]]
            for col in [fig.get("x", "time"), *ys]:
                if col not in names:
                    self.problem(f"output.figures[{k}]", f"{col!r} is not a recorded column"
                                 f"{did_you_mean(col, names)}")
        return Output(csv, interval_ns or 0, columns, figures)
