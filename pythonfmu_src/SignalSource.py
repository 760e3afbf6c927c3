"""Signal source FMU: piecewise-constant outputs from step tables, so that a scenario's
time-varying inputs travel with it into an SSP archive (``cosim export --format ssp``,
docs/third-party.md) and run unchanged in any FMI 2.0 host (Ecos, libcosim).

Output ``y<k>`` follows the table ``table_y<k>`` = "t0 v0; t1 v1; ..." (times increasing): at
time t it is the value of the last row with t_i <= t + ``eps``. After ``doStep(t, h)`` it is the
value at t + h, so a consumer whose step starts at t + h sees it there, as this project's master
applies an input signal at the start of the receiver's step. The outputs hold their start value
already in initialisation mode (hosts read and pass values before fmi2ExitInitializationMode).
"""
import bisect

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real, String

#: Outputs (the scenario's time-varying inputs one source can carry)
OUTPUTS = 8


def parse_table(text: str) -> tuple[list[float], list[float]]:
    """Times and values of "t0 v0; t1 v1; ..."; ValueError naming the row if one is not two numbers."""
    times, values = [], []
    for row in (r for r in text.split(";") if r.strip()):
        fields = row.split()
        if len(fields) != 2:
            raise ValueError(f"table row {row.strip()!r}: expected 'time value'")
        times.append(float(fields[0]))
        values.append(float(fields[1]))
    if not times or any(b <= a for a, b in zip(times, times[1:])):
        raise ValueError(f"table {text[:60]!r}: needs at least one row, times strictly increasing")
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

    def _value(self, k: int) -> float:
        times, values = self._tables[k - 1] if self._tables else parse_table(getattr(self, f"table_y{k}"))
        return values[max(bisect.bisect_right(times, self._time + self.eps) - 1, 0)]

    def setup_experiment(self, start_time, stop_time, tolerance):
        self._time = start_time

    def exit_initialization_mode(self):
        self._tables = [parse_table(getattr(self, f"table_y{k}")) for k in range(1, OUTPUTS + 1)]

    def do_step(self, current_time, step_size):
        self._time = current_time + step_size
        return True
