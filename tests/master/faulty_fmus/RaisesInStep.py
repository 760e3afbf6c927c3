"""Test FMU: a torque source whose Python ``do_step`` raises from ``fault_time`` on
(pythonfmu reports that as fmi2Fatal)."""
from torque_source import TorqueSource


class RaisesInStep(TorqueSource):
    description = "Test FMU: do_step raises RuntimeError from fault_time on"

    def do_step(self, current_time, step_size):
        if self.faulty(current_time, step_size):
            raise RuntimeError(f"deliberate failure at t={current_time:.9g} s")
        return True
