"""Re-adhesion controller FMU: speed loop, estimator and re-adhesion limiter (Fig. 8, 9).

Takes what a drive measures (phase currents and voltages, motor speed) and the
speed command; gives the torque command T_e_ref. The speed PI samples every
``sample_time`` on its own clock. The estimates and the re-adhesion limiter
(section 3.1 and 4.1) are declared here with their final names; until the
extended Kalman filter is in place they report 0 and the limit reports T_max.
"""
from pythonfmu import Boolean, Fmi2Slave

from fmu_support import FmuShell, SampleClock
from traction_physics.parameters import SpeedLoopParams
from traction_physics.speed_control import SpeedController

_S = SpeedLoopParams()


class ReadhesionController(FmuShell, Fmi2Slave):
    description = "Speed loop with EKF-based re-adhesion control for a traction motor (Zhao & Liang)"
    internal_names = ("speed_integrator", "sample_index")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        d = self._declare
        d("omega_ref", "input", "rad/s", "Motor speed command omega_motor*", 0.0)
        d("omega_motor", "input", "rad/s", "Measured motor shaft speed", 0.0)
        for phase in "abc":
            d(f"i_{phase}", "input", "A", f"Measured stator current, phase {phase}", 0.0)
        for phase in "abc":
            d(f"u_{phase}", "input", "V", f"Measured stator voltage, phase {phase}", 0.0)
        d("T_e_ref", "output", "N.m", "Torque command T_e* to the motor drive", 0.0)
        d("T_e_est", "output", "N.m", "Estimated electromagnetic torque (eq. 3-12)", 0.0)
        d("creepage_est", "output", "1", "Estimated creepage", 0.0)
        d("creep_force_est", "output", "N", "Estimated creep force per wheel", 0.0)
        d("mu_est", "output", "1", "Estimated traction coefficient", 0.0)
        d("mu0_est", "output", "1", "Estimated friction coefficient", 0.0)
        d("T_e_limit", "output", "N.m", "Active torque limit of the re-adhesion controller (eq. 4-1)",
          _S.T_max)
        d("readhesion_active", "output", "1", "True while the re-adhesion limit holds T_e_ref",
          False, kind=Boolean)
        d("readhesion_enabled", "parameter", "1", "Re-adhesion control on; off gives plain field-oriented control",
          True, kind=Boolean)
        d("K_p", "parameter", "N.m.s/rad", "Speed PI proportional gain", _S.K_p)
        d("K_i", "parameter", "N.m/rad", "Speed PI integral gain", _S.K_i)
        d("T_max", "parameter", "N.m", "Torque command limit", _S.T_max)
        d("sample_time", "parameter", "s", "Sample time of the speed loop (and the estimator)",
          _S.sample_time)

    def _start(self):
        params = SpeedLoopParams(K_p=self.K_p, K_i=self.K_i, T_max=self.T_max,
                                 sample_time=self.sample_time)
        self._speed = SpeedController(params)
        self._clock = SampleClock(self._start_time, params.sample_time)
        self.T_e_limit = params.T_max
        self.readhesion_active = False

    def _advance(self, t, h):
        t_end = t + h
        while self._clock.next_due(t_end) is not None:
            self.T_e_ref = self._speed.sample(self.omega_ref, self.omega_motor)
            self._clock.advance()

    def _internal_state(self):
        return [*self._speed.get_state(), self._clock.next_index]

    def _restore_internal_state(self, values):
        self._speed.set_state(values[0:1])
        self._clock.next_index = int(values[1])
