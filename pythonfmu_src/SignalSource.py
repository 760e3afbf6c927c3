"""Signal source FMU: piecewise-constant outputs from step tables, so that a scenario's
time-varying inputs travel with it into an SSP archive (``cosim export --format ssp``,
docs/third-party.md) and run unchanged in any FMI 2.0 host (Ecos, libcosim).

Output ``y<k>`` follows the table ``table_y<k>`` = "t0 v0; t1 v1; ..." (times increasing): at
time t it is the value of the last row with t_i <= t + ``eps``. After ``doStep(t, h)`` it is the
value at t + h, so a consumer whose step starts at t + h sees it there, as this project's master
applies an input signal at the start of the receiver's step. The outputs hold their start value
already in initialisation mode (hosts read and pass values before fmi2ExitInitializationMode).

A table is ASCII text whose rows are two finite numbers each. A malformed one is refused naming
the table and the row: a read of its output in initialisation mode logs it at error level and
gives NaN; at the end of initialisation it is logged and latched, every output is NaN and every
doStep is refused naming it. No exception leaves an FMI call (pythonfmu 0.7 turns one into
fmi2Fatal, after which freeing the instance crashes the host: docs/fmus.md). The C twin,
``native/SignalSource.c``, gives the same outputs to the bit and the same messages (docs/native.md).
"""
import bisect
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String
from pythonfmu.enums import Fmi2Status

#: Outputs (the scenario's time-varying inputs one source can carry)
OUTPUTS = 8
#: How much of a malformed row a message quotes (characters)
QUOTED = 60


def _two_numbers(row: str):
    """The row's two numbers if it is two finite numbers, else None."""
    fields = row.split()
    if len(fields) != 2:
        return None
    try:
        numbers = float(fields[0]), float(fields[1])
    except ValueError:
        return None
    return numbers if math.isfinite(numbers[0]) and math.isfinite(numbers[1]) else None


def parse_table(text: str, name: str) -> tuple[list[float], list[float]]:
    """The times and values of the step table ``name``, "t0 v0; t1 v1; ...": ASCII text, rows of
    two finite numbers, times strictly increasing; else ValueError naming the table and the row."""
    if not text.isascii():
        first = next(i for i, c in enumerate(text) if not c.isascii())
        raise ValueError(f"{name}: character {first} of the table is not ASCII")
    times, values = [], []
    for row in filter(None, (r.strip() for r in text.split(";"))):
        numbers = _two_numbers(row)
        if numbers is None:
            raise ValueError(f"{name}: table row {row[:QUOTED]!r}: expected 'time value', two finite numbers")
        if times and numbers[0] <= times[-1]:
            raise ValueError(f"{name}: table row {row[:QUOTED]!r}: its time is not after the previous row's")
        times.append(numbers[0])
        values.append(numbers[1])
    if not times:
        raise ValueError(f"{name}: the table has no rows (expected 't0 v0; t1 v1; ...')")
    return times, values


class SignalSource(Fmi2Slave):
    author = "readhesion-cosim developers"
    license = "MIT"
    description = "Piecewise-constant outputs from step tables (a scenario's time-varying inputs)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.eps = 1e-9
        self._time = 0.0
        self._tables = None  # parsed at the end of initialisation, when the tables are final
        self._failure = ""  # why initialisation failed (then every doStep is refused)
        for k in range(1, OUTPUTS + 1):
            setattr(self, f"table_y{k}", "0 0")
            self.register_variable(String(f"table_y{k}", causality=Fmi2Causality.parameter,
                                          variability=Fmi2Variability.fixed,
                                          description=f"Step table of y{k}: 't0 v0; t1 v1; ...'"))
            self.register_variable(Real(f"y{k}", causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.discrete,
                                        description=f"Output {k}: its table's value at the current time",
                                        getter=lambda k=k: self._value(k)))
        self.register_variable(Real("eps", causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                                    description="Time tolerance of a table's times [s] (half the host's step)"))

    def _table(self, k: int):
        return parse_table(getattr(self, f"table_y{k}"), f"table_y{k}")

    def _value(self, k: int) -> float:
        if self._tables is None:  # initialisation: the table as set so far
            try:
                times, values = self._table(k)
            except ValueError as exc:
                self.log(f"{self.instance_name}: fmi2GetReal: {exc}", Fmi2Status.error)
                return math.nan
        elif self._failure:
            return math.nan
        else:
            times, values = self._tables[k - 1]
        return values[max(bisect.bisect_right(times, self._time + self.eps) - 1, 0)]

    def setup_experiment(self, start_time, stop_time, tolerance):
        self._time = start_time

    def exit_initialization_mode(self):
        self._tables = []
        try:
            if not (math.isfinite(self.eps) and self.eps >= 0.0):
                raise ValueError(f"eps must be a finite number >= 0 s, got {self.eps!r}")
            self._tables = [self._table(k) for k in range(1, OUTPUTS + 1)]
        except ValueError as exc:
            self._failure = f"initialisation failed: {exc}"
            self.log(f"{self.instance_name}: {self._failure}", Fmi2Status.error)

    def do_step(self, current_time, step_size):
        if self._failure:
            self.log(f"{self.instance_name}: refusing to step at t={current_time:.9g} s after an earlier "
                     f"failure: {self._failure}", Fmi2Status.error)
            return False
        self._time = current_time + step_size
        return True

    # ---- FMU state: the tables, eps, the time and whether initialisation ended (and how) ----
    def _get_fmu_state(self):
        state = {f"table_y{k}": getattr(self, f"table_y{k}") for k in range(1, OUTPUTS + 1)}
        state.update(eps=self.eps, _time=self._time, _started=self._tables is not None, _failure=self._failure)
        return state

    def _set_fmu_state(self, state):
        for k in range(1, OUTPUTS + 1):
            setattr(self, f"table_y{k}", state[f"table_y{k}"])
        self.eps, self._time, self._failure = state["eps"], state["_time"], state["_failure"]
        self._tables = None
        if state["_started"]:  # (tables that parsed when initialisation ended parse again)
            self._tables = [] if self._failure else [self._table(k) for k in range(1, OUTPUTS + 1)]
