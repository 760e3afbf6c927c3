"""Test FMU: a torque source whose output turns NaN in the step that ends at ``fault_time``,
while every step still reports ok."""
import math

from torque_source import TorqueSource


class NanOutput(TorqueSource):
    description = "Test FMU: output y becomes NaN at fault_time"

    def do_step(self, current_time, step_size):
        if self.faulty(current_time + step_size, step_size):
            self.y = math.nan
        return True
