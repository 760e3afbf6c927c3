"""Monolithic reference: the whole closed loop as one system, integrated tightly.

Motor (eq. 2-4 to 2-7), rig (eq. 2-1 to 2-3 with the consistent torque
balance) and Polach contact (eq. 2-8 to 2-12) form one continuous plant of six
states, integrated by a stiff scipy solver with an analytic Jacobian at tight tolerance: LSODA (ODEPACK, switching to BDF
when stiff) by default, or any of scipy's implicit ``solve_ivp`` methods
(Radau, BDF) to cross-check it. The discrete controllers are the very
classes the FMUs use (``traction_physics.foc``, ``traction_physics.speed_control``):
they are sampled at their own instants, and their outputs are held in between
(the ideal inverter holds the stator voltage in the stationary frame).

This is the ground truth the co-simulation is checked against: nothing in it
depends on a communication step.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
import pandas as pd
from scipy.integrate import ode, solve_ivp

from traction_physics import machine
from traction_physics.foc import FieldOrientedControl
from traction_physics.mechanics import outputs as rig_outputs
from traction_physics.parameters import (FocParams, ParameterError, PlantParams,
                                         PolachCondition, SpeedLoopParams)
from traction_physics.polach import CreepLaw
from traction_physics.speed_control import SpeedController

from cosim.scenario.schedules import PiecewiseConstant, paper_friction, paper_speed_command

SOLVERS = ("LSODA", "Radau", "BDF")
STATE_NAMES = ("i_alpha", "i_beta", "psi_alpha", "psi_beta", "omega_motor", "omega_roller")


@dataclass(frozen=True)
class ReferenceSetup:
    """Everything the reference needs: parameters, schedules, solver settings.

    ``initial_speed`` [rad/s] is the motor speed at t = 0 (default: the speed
    command at t = 0), with the roller turning at the matching no-slip speed;
    ``magnetised`` starts the machine with its rotor flux at psi_r*.
    ``output_interval`` must be a multiple of the current-control sample time.
    """

    plant: PlantParams = field(default_factory=PlantParams)
    foc: FocParams = field(default_factory=FocParams)
    speed_loop: SpeedLoopParams = field(default_factory=SpeedLoopParams)
    speed_command: PiecewiseConstant = field(default_factory=paper_speed_command)
    friction: PiecewiseConstant = field(default_factory=paper_friction)
    t_stop: float = 3.5
    initial_speed: Optional[float] = None
    magnetised: bool = True
    rtol: float = 1e-9
    atol: float = 1e-10
    method: str = "LSODA"
    output_interval: float = 1e-4

    def __post_init__(self):
        if not self.t_stop > 0:
            raise ParameterError(f"ReferenceSetup.t_stop must be > 0 s, got {self.t_stop!r}")
        for name in ("rtol", "atol"):
            if not getattr(self, name) > 0:
                raise ParameterError(f"ReferenceSetup.{name} must be > 0, got {getattr(self, name)!r}")
        if self.method not in SOLVERS:
            raise ParameterError(
                f"ReferenceSetup.method must be one of {', '.join(SOLVERS)}, got {self.method!r}"
            )
        _ticks(self.speed_loop.sample_time, self.foc.sample_time, "SpeedLoopParams.sample_time")
        _ticks(self.output_interval, self.foc.sample_time, "ReferenceSetup.output_interval")


def _ticks(period: float, base: float, name: str) -> int:
    """period / base as an integer, or a ParameterError naming the setting."""
    n = round(period / base)
    if n < 1 or abs(n * base - period) > 1e-9 * period:
        raise ParameterError(
            f"{name} must be a positive integer multiple of the current-control sample time "
            f"{base!r} s, got {period!r} s"
        )
    return n


class _Plant:
    """Right-hand side and Jacobian of the six-state plant, inputs held."""

    def __init__(self, plant: PlantParams):
        self.k = machine.MachineCoefficients.of(plant.machine)
        self.rig = plant.rig
        self.contact = plant.contact
        self.law = CreepLaw(plant.contact, plant.rig.F_N)
        self.u_alpha = 0.0
        self.u_beta = 0.0
        self.cond: Optional[PolachCondition] = None

    def _contact(self, omega_motor: float, omega_roller: float):
        rig = self.rig
        v_w = rig.R_wheel * omega_motor / rig.gear_ratio
        v_r = rig.R_roller * omega_roller
        return self.law.partials(self.cond, v_r - v_w, 0.5 * (v_r + v_w))[:3]

    def rhs(self, t, y):
        i_a, i_b, p_a, p_b, w_m, w_r = y
        k, rig = self.k, self.rig
        derivs = machine.derivatives(k, i_a, i_b, p_a, p_b, k.pole_pairs * w_m,
                                     self.u_alpha, self.u_beta)
        T_e = machine.torque(k, i_a, i_b, p_a, p_b)
        F, _, _ = self._contact(w_m, w_r)
        dw_m = (T_e - 2.0 * rig.R_wheel * F / rig.gear_ratio) / rig.J_eqv  # eq. 2-1 (consistent)
        dw_r = 2.0 * rig.R_roller * F / rig.J_roller  # eq. 2-3
        return [*derivs, dw_m, dw_r]

    def jac(self, t, y):
        i_a, i_b, p_a, p_b, w_m, w_r = y
        k, rig = self.k, self.rig
        n_p = k.pole_pairs
        w_el = n_p * w_m
        J = np.zeros((6, 6))
        J[0, :] = [-k.a, 0.0, k.c * k.inv_tau_r, k.c * w_el, k.c * n_p * p_b, 0.0]
        J[1, :] = [0.0, -k.a, -k.c * w_el, k.c * k.inv_tau_r, -k.c * n_p * p_a, 0.0]
        J[2, :] = [k.g, 0.0, -k.inv_tau_r, -w_el, -n_p * p_b, 0.0]
        J[3, :] = [0.0, k.g, w_el, -k.inv_tau_r, n_p * p_a, 0.0]
        _, s_dv, s_V = self._contact(w_m, w_r)
        r_w = rig.R_wheel / rig.gear_ratio
        dF_dwm = -s_dv * r_w + 0.5 * s_V * r_w
        dF_dwr = (s_dv + 0.5 * s_V) * rig.R_roller
        a_m = 1.0 / rig.J_eqv
        b_m = 2.0 * r_w / rig.J_eqv
        J[4, :] = [-k.k_T * p_b * a_m, k.k_T * p_a * a_m, k.k_T * i_b * a_m,
                   -k.k_T * i_a * a_m, -b_m * dF_dwm, -b_m * dF_dwr]
        c_r = 2.0 * rig.R_roller / rig.J_roller
        J[5, 4] = c_r * dF_dwm
        J[5, 5] = c_r * dF_dwr
        return J


def initial_state(setup: ReferenceSetup) -> list[float]:
    """Plant state at t = 0: running at the initial speed, no slip, flux at psi_r* (or none)."""
    plant = setup.plant
    w_m = setup.speed_command(0.0) if setup.initial_speed is None else setup.initial_speed
    w_r = w_m * plant.rig.R_wheel / (plant.rig.gear_ratio * plant.rig.R_roller)
    if setup.magnetised:
        psi = setup.foc.psi_r_ref
        return [psi / plant.machine.L_m, 0.0, psi, 0.0, w_m, w_r]
    return [0.0, 0.0, 0.0, 0.0, w_m, w_r]


def record(plant: PlantParams, cond: PolachCondition, y, T_e_ref: float,
           omega_ref: float) -> dict[str, float]:
    """One output row, named as the co-simulation names its columns (instance.variable)."""
    k = machine.MachineCoefficients.of(plant.machine)
    i_a, i_b, p_a, p_b, w_m, w_r = (float(v) for v in y)
    r = rig_outputs(plant.rig, plant.contact, cond, w_m, w_r)
    return {
        "motor.i_alpha": i_a, "motor.i_beta": i_b,
        "motor.psi_alpha": p_a, "motor.psi_beta": p_b,
        "motor.psi_r": machine.flux_magnitude(p_a, p_b),
        "motor.T_e": machine.torque(k, i_a, i_b, p_a, p_b),
        "rig.omega_motor": r.omega_motor, "rig.omega_wheel": r.omega_wheel,
        "rig.omega_roller": r.omega_roller, "rig.v_wheel": r.v_wheel,
        "rig.v_roller": r.v_roller, "rig.V": r.V, "rig.creepage": r.creepage,
        "rig.creep_force": r.creep_force, "rig.mu": r.mu, "rig.adhesion": r.adhesion,
        "rig.mu0": cond.mu0,
        "controller.omega_ref": omega_ref, "controller.T_e_ref": T_e_ref,
    }


def simulate_closed_loop(setup: ReferenceSetup = ReferenceSetup(),
                         progress: Optional[Callable[[float], None]] = None) -> pd.DataFrame:
    """Run the closed loop from 0 to setup.t_stop; one row per output interval.

    ``progress``, if given, is called with the simulated time after each output row.
    """
    T_s = setup.foc.sample_time
    speed_every = _ticks(setup.speed_loop.sample_time, T_s, "SpeedLoopParams.sample_time")
    output_every = _ticks(setup.output_interval, T_s, "ReferenceSetup.output_interval")
    n_samples = round(setup.t_stop / T_s)
    plant = _Plant(setup.plant)
    foc = FieldOrientedControl(setup.plant.machine, setup.foc)
    if not setup.magnetised:
        foc.reset_demagnetised()
    speed = SpeedController(setup.speed_loop)
    integrate = _HoldIntegrator(plant.rhs, plant.jac, setup.method, setup.rtol, setup.atol)
    y = np.array(initial_state(setup))
    rows, T_e_ref, omega_ref = [], 0.0, setup.speed_command(0.0)
    for n in range(n_samples + 1):
        t = n * T_s
        if n % speed_every == 0:
            omega_ref = setup.speed_command(t)
            T_e_ref = speed.sample(omega_ref, y[4])
        if n % output_every == 0:
            rows.append({"time": t, **record(setup.plant, setup.friction(t), y, T_e_ref, omega_ref)})
            if progress is not None:
                progress(t)
        if n == n_samples:
            break
        plant.u_alpha, plant.u_beta = foc.sample(y[0], y[1], y[4], T_e_ref)
        edges = _split([setup.friction], t, (n + 1) * T_s)
        for a, b in zip(edges, edges[1:]):
            plant.cond = setup.friction(a)
            y = integrate(y, a, b)
    return pd.DataFrame(rows)


class _HoldIntegrator:
    """Integrates y' = rhs(t, y) over one interval of held inputs with a stiff solver.

    Every call is a restart: the held inputs jump at the interval's start.
    """

    def __init__(self, rhs, jac, method: str, rtol: float, atol: float):
        self.rhs, self.jac = rhs, jac
        self.method, self.rtol, self.atol = method, rtol, atol
        if method == "LSODA":
            self._ode = ode(rhs, jac).set_integrator("lsoda", rtol=rtol, atol=atol, nsteps=100000)

    def __call__(self, y, a: float, b: float):
        if self.method == "LSODA":
            self._ode.set_initial_value(y, a)
            y = self._ode.integrate(b)
            ok, message = self._ode.successful(), f"LSODA status {self._ode.get_return_code()}"
        else:
            sol = solve_ivp(self.rhs, (a, b), y, method=self.method, jac=self.jac,
                            rtol=self.rtol, atol=self.atol)
            y, ok, message = sol.y[:, -1], sol.success, sol.message
        if not ok or not np.all(np.isfinite(y)):
            raise ArithmeticError(f"reference solver {self.method} failed at t={a:.9g} s: {message}")
        return y


def _split(schedules, t0: float, t1: float) -> list[float]:
    """[t0, ..., t1] with every breakpoint of the schedules inside (t0, t1)."""
    inner = sorted({t for s in schedules for t in s.breakpoints(t0, t1)})
    return [t0, *inner, t1]


def simulate_motor(T_e_ref: PiecewiseConstant, omega_motor: float, t_stop: float,
                   plant: PlantParams = PlantParams(), foc_params: FocParams = FocParams(),
                   magnetised: bool = True, rtol: float = 1e-10, atol: float = 1e-10,
                   output_interval: float = 1e-4) -> pd.DataFrame:
    """The motor part of the reference: machine + field-oriented control at a fixed shaft speed.

    T_e_ref is sampled by the current controller at its instants, as the drive does.
    """
    k = machine.MachineCoefficients.of(plant.machine)
    omega_r = k.pole_pairs * omega_motor
    u = [0.0, 0.0]

    def rhs(t, x):
        return machine.derivatives(k, *x, omega_r, *u)

    def jac(t, x):
        return np.array([[-k.a, 0.0, k.c * k.inv_tau_r, k.c * omega_r],
                         [0.0, -k.a, -k.c * omega_r, k.c * k.inv_tau_r],
                         [k.g, 0.0, -k.inv_tau_r, -omega_r],
                         [0.0, k.g, omega_r, -k.inv_tau_r]])

    T_s = foc_params.sample_time
    output_every = _ticks(output_interval, T_s, "output_interval")
    foc = FieldOrientedControl(plant.machine, foc_params)
    psi = foc_params.psi_r_ref
    x = np.array([psi / plant.machine.L_m, 0.0, psi, 0.0])
    if not magnetised:
        foc.reset_demagnetised()
        x = np.zeros(4)
    integrate = _HoldIntegrator(rhs, jac, "LSODA", rtol, atol)
    rows = []
    n_samples = round(t_stop / T_s)
    for n in range(n_samples + 1):
        t = n * T_s
        if n % output_every == 0:
            rows.append({"time": t, "i_alpha": x[0], "i_beta": x[1],
                         "psi_r": machine.flux_magnitude(x[2], x[3]),
                         "T_e": machine.torque(k, *x), "u_alpha": u[0], "u_beta": u[1]})
        if n == n_samples:
            break
        u[:] = foc.sample(x[0], x[1], omega_motor, T_e_ref(t))
        x = integrate(x, t, t + T_s)
    return pd.DataFrame(rows)


def simulate_rig(T_e: PiecewiseConstant, friction: PiecewiseConstant, t_stop: float,
                 omega_motor_start: float, plant: PlantParams = PlantParams(),
                 method: str = "Radau", rtol: float = 1e-10, atol: float = 1e-12,
                 output_interval: float = 1e-4) -> pd.DataFrame:
    """The rig part of the reference: mechanics and Polach contact under a torque schedule."""
    rig, contact = plant.rig, plant.contact
    state = {"T_e": 0.0, "cond": None}
    law = CreepLaw(contact, rig.F_N)

    def contact_force(y):
        v_w = rig.R_wheel * y[0] / rig.gear_ratio
        v_r = rig.R_roller * y[1]
        return law.partials(state["cond"], v_r - v_w, 0.5 * (v_r + v_w))[:3]

    def rhs(t, y):
        F, _, _ = contact_force(y)
        return [(state["T_e"] - 2.0 * rig.R_wheel * F / rig.gear_ratio) / rig.J_eqv,  # eq. 2-1
                2.0 * rig.R_roller * F / rig.J_roller]  # eq. 2-3

    def jac(t, y):
        _, s_dv, s_V = contact_force(y)
        r_w = rig.R_wheel / rig.gear_ratio
        dF = np.array([(-s_dv + 0.5 * s_V) * r_w, (s_dv + 0.5 * s_V) * rig.R_roller])
        return np.vstack([-2.0 * r_w / rig.J_eqv * dF, 2.0 * rig.R_roller / rig.J_roller * dF])

    integrate = _HoldIntegrator(rhs, jac, method, rtol, atol)
    ratio = rig.R_wheel / (rig.gear_ratio * rig.R_roller)
    y = np.array([omega_motor_start, omega_motor_start * ratio])
    n_rows = round(t_stop / output_interval)
    rows = []
    for n in range(n_rows + 1):
        t = n * output_interval
        r = rig_outputs(rig, contact, friction(t), y[0], y[1])
        rows.append({"time": t, "T_e": T_e(t), **r._asdict()})
        if n == n_rows:
            break
        edges = _split([T_e, friction], t, (n + 1) * output_interval)
        for a, b in zip(edges, edges[1:]):
            state["T_e"], state["cond"] = T_e(a), friction(a)
            y = integrate(y, a, b)
    return pd.DataFrame(rows)


def run_reference(reading: str, stop_time: float, output_interval: float, method: str, rtol: float,
                  out, plot: bool, echo: Callable[[str], None]) -> None:
    """``cosim reference``: the paper scenario (eq. 3-10, 3-11) to the CSV ``out``, with a progress
    bar, a quick-look figure beside it (``plot``) and its key figures."""
    import sys
    import time

    from tqdm import tqdm

    from cosim.analysis.csvio import write_csv_atomically
    from cosim.analysis.key_figures import phase_lines
    from cosim.analysis.quick_look import quick_look
    from cosim.scenario.schedules import paper_friction

    setup = ReferenceSetup(friction=paper_friction(reading), t_stop=stop_time, method=method,
                           rtol=rtol, atol=rtol / 10, output_interval=output_interval)
    started = time.perf_counter()
    with tqdm(total=stop_time, unit="s", unit_scale=True, desc="reference",
              bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}]",
              file=sys.stderr, disable=None) as bar:
        frame = simulate_closed_loop(setup, progress=lambda t: bar.update(t - bar.n))
    wall = time.perf_counter() - started
    write_csv_atomically(frame, out)
    echo(f"wrote {out} ({len(frame)} rows)")
    if plot:
        png = quick_look(frame, out.with_suffix(".png"),
                         f"Monolithic reference, paper scenario (Table 1, {reading} reading)")
        echo(f"wrote {png}")
    echo(f"wall time {wall:.1f} s, real-time factor {stop_time / wall:.2f}")
    for line in phase_lines(frame):
        echo(line)
