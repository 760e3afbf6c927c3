"""The healthy part of every faulty test FMU: a constant torque source ``y`` = ``torque``.

Parameters: ``torque`` [N.m], ``fault_time`` [s] (when the fault begins) and ``delay``
[s] (the slow FMU's sleep per step). Bundled into each faulty FMU by build.py.
"""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class TorqueSource(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.torque, self.fault_time, self.delay, self.y = 50.0, 0.005, 0.01, 50.0
        for name in ("torque", "fault_time", "delay"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable))
        self.register_variable(Real("y", causality=Fmi2Causality.output))

    def exit_initialization_mode(self):
        self.y = self.torque

    def faulty(self, current_time: float, step_size: float) -> bool:
        """True for the step that starts at fault_time and every later one."""
        return current_time + 0.5 * step_size >= self.fault_time

    def do_step(self, current_time, step_size):
        return True
