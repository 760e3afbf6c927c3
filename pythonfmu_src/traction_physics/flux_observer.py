"""Rotor-flux observer from the measured stator currents (the "current model" of
indirect field-oriented drives, Bose 2002, ch. 8), and the torque of eq. 3-12.

The rotor equations 2-6 and 2-7 involve only the stator current, the rotor speed
and the rotor flux:

    dpsi/dt = (L_m / t_r) i - (1/t_r - j omega_r) psi,   omega_r = n_p omega_motor

so with the currents and the speed measured the flux follows without the stator
voltages, the stator resistance or the leakage inductance. That is what makes it
robust where the voltage path is not: a voltage averaged over another interval
than the estimator's sample (a plant stepping at another rate), or an inverter
voltage error, move a voltage-fed observer's flux and torque but not this one.
Its weak point is the rotor time constant t_r; a t_r error acts only over
intervals of t_r itself (0.165 s here), and the estimator's learnt inertia absorbs
the torque scale error that remains (docs/estimator.md).

The stator equations 2-4, 2-5 give, over an interval, the mean current from the
stator's volt-seconds: integrating di/dt = -a i + c (1/t_r - j omega_r) psi + b u,

    int i dt = (b h u_mean + c (1/t_r - j omega_r) h psi_mean - (i_1 - i_0)) / a

exact for any voltage profile inside the interval if u_mean is its mean over exactly
that interval (the flux moves little in it: psi_mean is the mean of its ends; the
speed in the rotor term is the one at the interval's start, as a plant that holds its
speed input over a step has it: the term is large, a 1 % speed error is about 1 % of
torque at 6 rad/s). The
interval's mean torque, k_T Im(conj(psi_mean) i_mean) (eq. 3-12), is then what the
mechanics integrated, where the sampled torques' trapezoid misses about 1 % of a
fast transient (``interval_torque``; rigid_body decides whether the voltage is to be
trusted).

Exact for currents that vary linearly between samples and a speed held over the
sample: with z = -(1/t_r - j omega_r) and i(s) = i_0 + (i_1 - i_0) s / h,

    psi(h) = e^{zh} psi(0) + (L_m / t_r) [i_0 phi_1 + (i_1 - i_0) phi_2 / h]
    phi_1 = (e^{zh} - 1) / z,   phi_2 = (e^{zh} - 1 - z h) / z^2
"""
from __future__ import annotations


from .elementary import complex_exp
from . import machine
from .parameters import MachineParams


class FluxObserver:
    """The current model of eq. 2-6, 2-7, stepped sample by sample; ``torque`` is eq. 3-12."""

    def __init__(self, params: MachineParams):
        self._gain = params.L_m / params.tau_r  # L_m / t_r
        self._inv_tau_r = 1.0 / params.tau_r
        self._pole_pairs = params.pole_pairs
        self._k_T = params.torque_constant
        self._L_m = params.L_m
        self._stator = machine.MachineCoefficients.of(params)
        self.psi = 0j
        self._i = 0j
        self._psi_before = self._i_before = 0j  # at the start of the last interval
        self._key = None  # (omega_r, h) of the cached coefficients

    def start(self, i_alpha: float, i_beta: float) -> None:
        """The drive magnetised the machine: the steady flux L_m i of a standing current."""
        self._i = complex(i_alpha, i_beta)
        self.psi = self._L_m * self._i

    def step(self, i_alpha: float, i_beta: float, omega_motor: float, h: float) -> None:
        """Advance the flux over h to the sample where the current is (i_alpha, i_beta)."""
        i1 = complex(i_alpha, i_beta)
        decay, w0, w1 = self._coefficients(self._pole_pairs * omega_motor, h)
        i0 = self._i
        self._psi_before, self._i_before = self.psi, i0
        self.psi = decay * self.psi + w0 * i0 + w1 * (i1 - i0)
        self._i = i1

    def _coefficients(self, omega_r: float, h: float):
        """(e^{zh}, (L_m/t_r) phi_1, (L_m/t_r) phi_2 / h), computed again only when omega_r or h change."""
        key = (omega_r, h)
        if key != self._key:
            z = complex(-self._inv_tau_r, omega_r)
            decay = complex_exp(z * h)
            phi_1 = (decay - 1.0) / z
            phi_2 = (decay - 1.0 - z * h) / (z * z)
            self._key, self._value = key, (decay, self._gain * phi_1, self._gain * phi_2 / h)
        return self._value

    def torque(self, i_alpha: float, i_beta: float) -> float:
        """Eq. 3-12 with the estimated flux and the measured current [N.m]."""
        psi = self.psi
        return self._k_T * (psi.real * i_beta - psi.imag * i_alpha)

    def interval_torque(self, u_alpha: float, u_beta: float, omega_motor: float, h: float) -> float:
        """The mean torque over the last interval (``step``'s), from its mean stator voltage
        (eq. 2-4, 2-5 integrated over the interval, eq. 3-12) [N.m]; ``omega_motor``: the
        speed at the interval's start."""
        k = self._stator
        psi_mean = 0.5 * (self._psi_before + self.psi)
        rotor = complex(k.inv_tau_r, -k.pole_pairs * omega_motor)
        i_mean = (k.b * complex(u_alpha, u_beta) + k.c * rotor * psi_mean - (self._i - self._i_before) / h) / k.a
        return self._k_T * (psi_mean.real * i_mean.imag - psi_mean.imag * i_mean.real)

    def get_state(self) -> list[float]:
        return [self.psi.real, self.psi.imag, self._i.real, self._i.imag]

    def set_state(self, values) -> None:
        self.psi = complex(values[0], values[1])
        self._i = complex(values[2], values[3])
        self._psi_before, self._i_before = self.psi, self._i
        self._key = None


class TorqueScale:
    """The flux observer's torque per torque the drive delivers, learnt from the drive.

    A wrong L_m or t_r in the estimator's model scales its torque estimate (L_m 10 %
    low: the flux and k_T both 10 % low, the torque 19 % low), while the drive's own
    current control delivers the torque it is commanded. Where the command has held
    steady for ``steady_samples`` samples at the adhesion limit (the drive has
    followed it, and the limit keeps the drive off its own current limit), the ratio
    of the estimate to the command is a measurement of that scale; it is averaged
    with the weight ``rate`` a sample. The estimator divides its torques by it.
    """

    def __init__(self, steady_samples: int = 3, rate: float = 0.02, least_torque: float = 50.0):
        self.value = 1.0
        self.steady_samples, self.rate, self.least_torque = steady_samples, rate, least_torque
        self._commands = []  # the last commands held at the adhesion limit (None: not held)

    def observe(self, estimate: float, command: float, held: bool) -> float:
        """The torque estimate of this sample (as the observer gives it) and this sample's
        command, held at the adhesion limit or not; returns the factor the scale moved by."""
        recent = self._commands[-self.steady_samples:]
        old = self.value
        if (len(recent) == self.steady_samples and None not in recent and abs(recent[0]) >= self.least_torque
                and max(recent) - min(recent) <= 0.01 * abs(recent[0])):
            ratio = estimate / recent[-1]
            if 0.5 < ratio < 1.5:
                self.value += self.rate * (ratio - self.value)
        self._commands = [*recent, command if held else None]
        return self.value / old

    def extras(self) -> dict:
        return {"commands": list(self._commands)}

    def restore_extras(self, extras: dict) -> None:
        self._commands = list(extras["commands"])
