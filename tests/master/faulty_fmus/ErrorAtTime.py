"""Test FMU: a torque source that refuses every step from ``fault_time`` on.

``do_step`` returning False is pythonfmu's fmi2Discard, which the master treats as a
failed step; the FMU logs why at error level first.
"""
from pythonfmu.enums import Fmi2Status

from torque_source import TorqueSource


class ErrorAtTime(TorqueSource):
    description = "Test FMU: refuses its steps from fault_time on"

    def do_step(self, current_time, step_size):
        if not self.faulty(current_time, step_size):
            return True
        self.log(f"deliberate refusal of the step at t={current_time:.9g} s", Fmi2Status.error)
        return False
