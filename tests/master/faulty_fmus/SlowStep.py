"""Test FMU: a torque source that sleeps ``delay`` seconds of wall-clock time in every step."""
import time

from torque_source import TorqueSource


class SlowStep(TorqueSource):
    description = "Test FMU: every do_step takes delay seconds of wall-clock time"

    def do_step(self, current_time, step_size):
        time.sleep(self.delay)
        return True
