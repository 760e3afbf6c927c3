"""What every FMU shell of this project shares: declared variables with units, a
complete modelDescription (its units and ModelStructure: ``fmu_description``), the whole
internal state, and a guarded doStep; the sample instants of a discrete controller are
``sample_clock``'s.

Used as a mixin, ``class TractionMotor(FmuShell, Fmi2Slave)``: pythonfmu 0.7's
loader fails every other instantiation when the script's namespace holds an
``Fmi2Slave`` subclass besides the FMU class itself (docs/fmus.md), so this
module defines no such subclass.

At build time this module is bundled as ``fmu_support_<hash>`` (docs/fmus.md), its two
helpers as ``fmu_description_<hash>`` and ``sample_clock_<hash>``: the suffix of its own
module name is the hash of the sources the FMU was built from, and it is written into the
modelDescription's ``version``.
"""
from __future__ import annotations

import math
from dataclasses import fields
from operator import attrgetter

from pythonfmu import Boolean, Fmi2Causality, Fmi2Variability, Integer, Real, String
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status

from fmu_description import UNITS, VARIANCE_UNITS, complete_description  # noqa: F401 (VARIANCE_UNITS: the shells')
from sample_clock import SampleClock  # noqa: F401 (the shells import it from here)
from traction_physics import __version__ as PHYSICS_VERSION

_BASE_NAME = "fmu_support"
SOURCE_HASH = __name__[len(_BASE_NAME) + 1:] if __name__.startswith(_BASE_NAME + "_") else "dev"

_CAUSALITY = {
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "parameter": Fmi2Causality.parameter,
}


#: The FMI type of a dataclass field by its annotation (the physics modules use
#: ``from __future__ import annotations``, so an annotation is its text)
_FIELD_KINDS = {"int": Integer, "bool": Boolean}


class StepFailure(ArithmeticError):
    """A step could not be completed; the message names the variable and the time."""


def _values_getter(names: tuple):
    """A function of an object returning the tuple of its attributes ``names`` (one C call)."""
    if not names:
        return lambda obj: ()
    getter = attrgetter(*names)
    return (lambda obj: (getter(obj),)) if len(names) == 1 else getter


class FmuShell:
    """Mixin for an ``Fmi2Slave``: declare variables, describe them fully, guard the step.

    A shell sets ``description`` and ``internal_names`` and implements ``_start()``
    (build the physics from the parameters, at exit of initialisation),
    ``_advance(t, h)`` (integrate one communication step), ``_internal_state()`` /
    ``_restore_internal_state(values)`` (everything not held in a registered
    variable, as a list of floats named by ``internal_names``).
    """

    description = ""
    author = "readhesion-cosim developers"
    license = "MIT"  # (the project's, pyproject.toml)
    #: the paper scenario's span and communication step (Zhao & Liang, section 4.2)
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=3.5, step_size=1e-4)
    internal_names: tuple = ()
    #: the inputs the outputs at the end of initialisation are computed from (with the
    #: parameters): the InitialUnknowns' dependencies, so a host sees no algebraic loop
    initial_inputs: tuple = ()

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._units: dict[str, str] = {}
        self._inputs: list[str] = []
        self._outputs: list[str] = []
        self._failed = False
        self._failure = ""
        self._started = False
        self._start_time = 0.0
        self._real_getters: dict = {}
        self._real_setters: dict = {}
        self._fixed: set[str] = set()  # parameters that may not change after initialisation
        self._initialised = self._terminated = False  # past fmi2ExitInitializationMode, fmi2Terminate
        self._in_initialisation = False  # between fmi2EnterInitializationMode and its exit
        self._next_time = 0.0  # where the next fmi2DoStep must start (the last one's end)
        # the inputs' and outputs' values as one tuple, made at exit of initialisation
        self._input_values = self._output_values = _values_getter(())
        self._field_names: dict = {}  # (dataclass, prefix) -> the names _declare_fields declared

    def _declare(self, name: str, causality: str, unit: str, description: str, start,
                 kind=Real, tunable: bool = False) -> None:
        """Set the attribute to its start value and register it with its unit."""
        if unit not in UNITS:
            raise KeyError(f"unit {unit!r} of {name} has no UnitDefinition")
        setattr(self, name, start)
        kwargs = {"causality": _CAUSALITY[causality], "description": description}
        if causality == "parameter":
            kwargs["variability"] = Fmi2Variability.tunable if tunable else Fmi2Variability.fixed
            if not tunable:
                self._fixed.add(name)
        elif kind is Real:
            kwargs["variability"] = Fmi2Variability.continuous
        else:
            kwargs["variability"] = Fmi2Variability.discrete
        self.register_variable(kind(name, **kwargs))
        self._units[name] = unit
        if causality == "output":
            self._outputs.append(name)
        elif causality == "input":
            self._inputs.append(name)

    def _declare_fields(self, values, names=None, prefix: str = "", about: str = "",
                        causality: str = "parameter") -> None:
        """Declare fields of the dataclass instance ``values`` (all, or ``names`` in that
        order) as variables ``prefix + name``, starting at their values in ``values``, with
        the unit and description of the field's metadata (``traction_physics.parameters.param``);
        the causality is ``causality``, the FMI type the field's (Integer for ``int``).

        ``about``: the description is "<about>: <short>", the field's ``short`` phrase (or its
        description with a lower-case first letter). ``_from_fields`` builds the dataclass back.
        """
        by_name = {f.name: f for f in fields(values)}
        names = tuple(by_name) if names is None else tuple(names)
        for name in names:
            meta = by_name[name].metadata
            description = meta["description"]
            if about:
                short = meta.get("short") or description[:1].lower() + description[1:]
                description = f"{about}: {short}"
            self._declare(prefix + name, causality, meta["unit"], description, getattr(values, name),
                          kind=_FIELD_KINDS.get(by_name[name].type, Real))
        key = (type(values), prefix)
        self._field_names[key] = self._field_names.get(key, ()) + names  # (in several calls, in any order)

    def _from_fields(self, cls, prefix: str = "", **given):
        """The dataclass ``cls`` from the variables ``_declare_fields`` declared for it (with
        ``prefix``), and the other fields ``given`` (the rest at their defaults)."""
        names = self._field_names[(cls, prefix)]
        return cls(**{name: getattr(self, prefix + name) for name in names}, **given)

    # ---- get and set: pythonfmu's, with the names looked up once per list of vrs --
    # pythonfmu calls a lambda per variable and checks its type on every call; a host
    # exchanges the same lists of value references every step, so they are resolved
    # once into one attrgetter (the variables are plain attributes: _declare).
    def get_real(self, vrs):
        key = tuple(vrs)
        getter = self._real_getters.get(key)
        if getter is None:
            problems = [self._reference_problem(vr, Real, "fmi2GetReal") for vr in key]
            if any(problems):  # a value reference that is no Real of ours: NaN, and the failure latched
                for problem in filter(None, problems):
                    self._fail(problem)
                return [math.nan if problem else float(getattr(self, self.vars[vr].local_name))
                        for vr, problem in zip(key, problems)]
            getter = self._real_getters[key] = _values_getter(tuple(self.vars[vr].local_name for vr in key))
        return list(map(float, getter(self)))

    def get_integer(self, vrs):
        return self._get_checked(vrs, Integer, "fmi2GetInteger", 0)

    def get_boolean(self, vrs):
        return self._get_checked(vrs, Boolean, "fmi2GetBoolean", False)

    def get_string(self, vrs):
        return self._get_checked(vrs, String, "fmi2GetString", "")

    def _get_checked(self, vrs, kind, call: str, default):
        """The values of ``vrs``; a reference that is no ``kind`` of ours gives ``default``, logged
        and latched (pythonfmu turns an exception here into fmi2Fatal)."""
        values = []
        for vr in vrs:
            problem = self._reference_problem(vr, kind, call)
            if problem:
                self._fail(problem)
            values.append(default if problem else getattr(self, self.vars[vr].local_name))
        return values

    def set_real(self, vrs, values):
        key = tuple(vrs)
        names = self._real_setters.get(key)
        if names is None:
            if any(self._set_problem(vr, Real, "fmi2SetReal") for vr in key):
                self._set_checked(key, values, Real, "fmi2SetReal", float)  # set the rest (logged, latched)
                return
            names = self._real_setters[key] = tuple(self.vars[vr].local_name for vr in key)
        for name, value in zip(names, values):
            setattr(self, name, value)

    def set_integer(self, vrs, values):
        self._set_checked(vrs, values, Integer, "fmi2SetInteger", int)

    def set_boolean(self, vrs, values):
        self._set_checked(vrs, values, Boolean, "fmi2SetBoolean", bool)

    def _set_checked(self, vrs, values, kind, call: str, cast) -> None:
        """Set the variables of ``kind`` that may be set now; log and latch the others.

        pythonfmu turns an exception in a get or set into fmi2Fatal, after which freeing the
        instance crashes the host (docs/fmus.md), so a wrong call is reported this way instead."""
        for vr, value in zip(vrs, values):
            problem = self._set_problem(vr, kind, call)
            if problem:
                self._fail(problem)
            else:
                setattr(self, self.vars[vr].local_name, cast(value))

    def _reference_problem(self, vr, kind, call: str):
        """Why ``vr`` is not a variable of ``kind``, or None."""
        variable = self.vars.get(vr)
        if variable is None:
            return f"{call}: no variable has value reference {vr}"
        if not isinstance(variable, kind):
            return f"{call}: variable {variable.name} (value reference {vr}) is not of type {kind.__name__}"
        return None

    def _set_problem(self, vr, kind, call: str):
        """Why ``vr`` may not be set as ``kind`` now (FMI 2.0, 4.2.4), or None."""
        problem = self._reference_problem(vr, kind, call)
        if problem:
            return problem
        name = self.vars[vr].local_name
        if name in self._outputs:
            return f"{call}: {name} is an output; it cannot be set"
        if self._initialised and name in self._fixed:
            return f"{call}: parameter {name} is fixed; it cannot be set after initialisation"
        return None

    # ---- modelDescription (fmu_description) --------------------------------------
    def to_xml(self, model_options=dict()):
        """pythonfmu's modelDescription plus units, ModelStructure and the source hash."""
        root = super().to_xml(model_options)
        root.set("version", f"{PHYSICS_VERSION}+src.{SOURCE_HASH}")
        root.set("description", f"{type(self).description} (built from sources sha256:{SOURCE_HASH})")
        complete_description(root, self._units, lambda name: getattr(self, name), self.initial_inputs)
        return root

    # ---- lifecycle ---------------------------------------------------------------
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if self._initialised or self._in_initialisation:
            self._fail("fmi2SetupExperiment is allowed only before fmi2EnterInitializationMode")
            return
        self._start_time = float(start_time)

    def enter_initialization_mode(self):
        if self._initialised or self._in_initialisation:
            self._fail("fmi2EnterInitializationMode is allowed only once, before initialisation")
            return
        self._in_initialisation = True

    # No exception may leave these methods: pythonfmu 0.7 turns it into fmi2Fatal and
    # releases the instance's Python objects twice when the host then frees the
    # instance, which corrupts the interpreter (docs/fmus.md). Failures are logged at
    # error level and latched instead; the next doStep reports them.
    def exit_initialization_mode(self):
        if not self._in_initialisation:
            self._fail("fmi2ExitInitializationMode is allowed only in initialisation mode "
                       "(after fmi2EnterInitializationMode)")
            return
        self._in_initialisation = False
        self._initialised = True
        self._next_time = self._start_time
        self._real_setters.clear()  # the lists of references set from now on are checked again
        try:
            self._input_values = _values_getter(tuple(self._inputs))
            self._output_values = _values_getter(tuple(self._outputs))
            self._start()
            self._started = True
            self._check_finite(self._start_time, self._outputs, self._output_values(self))
        except ModuleNotFoundError as exc:  # the host's Python lacks a package the model needs
            self._fail(f"initialisation failed: {exc}: {missing_package_hint(exc.name)}")
        except Exception as exc:  # noqa: BLE001 - see above
            self._fail(f"initialisation failed: {exc}")

    def terminate(self):
        self._terminated = True

    def do_step(self, current_time, step_size):
        if self._terminated:
            self.log(f"{self.instance_name}: fmi2DoStep is not allowed after fmi2Terminate "
                     f"(t={current_time:.9g} s)", Fmi2Status.error)
            return False
        if self._failed:
            self.log(f"{self.instance_name}: refusing to step at t={current_time:.9g} s after "
                     f"an earlier failure: {self._failure}", Fmi2Status.error)
            return False
        refusal = self._step_refusal(current_time, step_size)
        if refusal:
            return self._fail(refusal)
        try:
            self._check_finite(current_time, self._inputs, self._input_values(self), "input")
            self._advance(current_time, step_size)
            self._check_finite(current_time + step_size, self._outputs, self._output_values(self))
            self._check_internal_finite(current_time + step_size)
        except StepFailure as exc:
            return self._fail(str(exc))
        except Exception as exc:  # noqa: BLE001 - see above
            return self._fail(f"step from t={current_time:.9g} s failed: {type(exc).__name__}: {exc}")
        self._next_time = current_time + step_size
        return True

    def _step_refusal(self, current_time: float, step_size: float) -> str:
        """Why fmi2DoStep(current_time, step_size) breaks FMI 2.0's rules (4.2.4), or ""."""
        if not self._initialised:
            return "fmi2DoStep is not allowed before fmi2ExitInitializationMode"
        if not (step_size > 0 and math.isfinite(step_size)):
            return f"fmi2DoStep: the communication step size must be a number > 0, got {step_size!r}"
        if not abs(current_time - self._next_time) <= 1e-9 * max(1.0, abs(self._next_time)):
            return (f"fmi2DoStep from t={current_time!r} s, but the last step ended at t={self._next_time!r} s: "
                    f"communication points follow on (or the FMU state is restored first)")
        return ""

    def _fail(self, message: str) -> bool:
        """Log at error level, refuse further steps, and report the failed step."""
        self._failed = True
        self._failure = message
        self.log(f"{self.instance_name}: {message}", Fmi2Status.error)
        return False

    def _check_finite(self, time: float, names, values, role: str = "output") -> None:
        """StepFailure naming the first of ``names`` whose value is not finite."""
        if math.isfinite(sum(values)):  # one test for all: NaN and inf propagate through a sum
            return
        for name, value in zip(names, values):  # (or the finite values overflowed the sum)
            if not math.isfinite(value):
                raise StepFailure(f"{role} {name} is {value!r} at t={time:.9g} s")

    def _check_internal_finite(self, time: float) -> None:
        if self._internal_state_finite():
            return
        for name, value in zip(self.internal_names, self._internal_state()):
            if not math.isfinite(value):
                raise StepFailure(f"internal state {name} is {value!r} at t={time:.9g} s")

    def _internal_state_finite(self) -> bool:
        """Whether every value of ``_internal_state()`` is finite; a shell with a large
        state overrides it with a cheaper test."""
        return math.isfinite(sum(self._internal_state()))

    # ---- FMU state ---------------------------------------------------------------
    def _extra_state(self):
        """Internal state that is not a list of floats (JSON-able), or None."""
        return None

    def _restore_extra_state(self, value) -> None:
        pass

    def _get_fmu_state(self):
        # plain Python values only: the state is serialised as JSON, which knows no numpy scalar
        state = {name: value.item() if hasattr(value, "item") else value
                 for name, value in super()._get_fmu_state().items()}
        state["_internal"] = [float(v) for v in self._internal_state()] if self._started else None
        state["_extra"] = self._extra_state() if self._started else None
        state["_failed"] = self._failed
        state["_next_time"] = self._next_time
        return state

    def _set_fmu_state(self, state):
        state = dict(state)
        internal = state.pop("_internal", None)
        extra = state.pop("_extra", None)
        failed = state.pop("_failed", False)
        next_time = state.pop("_next_time", self._next_time)
        super()._set_fmu_state(state)
        self._failed = failed
        self._next_time = next_time
        if internal is not None and self._started:
            self._restore_internal_state(internal)
            self._restore_extra_state(extra)


def missing_package_hint(module: str) -> str:
    """What to do when ``module`` cannot be imported: a Python FMU runs in the host process's own
    Python, so that Python must have the package (docs/third-party.md, "What a host needs")."""
    import platform
    import sys

    package = (module or "").split(".")[0]
    return (f"this FMU runs in the host's Python ({platform.python_version()}, {sys.prefix}), which must "
            f"provide {package}: {sys.prefix}/bin/python -m pip install {package}")
