"""How low any controller can hold the creepage after an unannounced friction drop, given
how many samples its torque cut takes to reach the contact: the bound behind criterion (a).

The motor and rig FMU classes run in-process (Gauss-Seidel, motor then rig, 1e-4 s, the
paper scenario's settings) from rest at 2 pi rad/s on a rail already at the low friction.
The oracle (``traction_physics.oracle``, the OracleController FMU's logic; docs/robustness.md)
stands in for the controller: it commands ``torque`` (default: what a pi rad/s step asks of
the drive, 852 N.m) until it *knows* the true contact has saturated (Polach's epsilon 3:
0.2 % creepage at mu0 0.06), then 0 N.m until the wheel re-adheres, then the torque the rail
carries. ``lag`` is how many samples after the contact saturates the cut is commanded: 0 is a
controller that sees the slip in the very sample it begins and acts at once, which no
estimator from the motor's measurements can (the slip must first show in the speed);
Gauss-Seidel in the order controller-motor-rig gives a real controller lag 1 at best, Jacobi
and the orders that step the controller after the motor add a sample or two.
``tests/controller/test_oracle.py`` checks that the OracleController FMU in a scenario gives these peaks.

    python bench/oracle_bound.py [--mu0 0.06 --B 0.2] [--jacobi] [--torque 452]

prints the peak creepage for lags 0 to 3 (docs/estimator.md, "Loop delay").
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "pythonfmu_src"))

from RollerRig import RollerRig  # noqa: E402
from TractionMotor import TractionMotor  # noqa: E402
from traction_physics.oracle import CUT, Oracle, OracleParams  # noqa: E402
from traction_physics.parameters import ContactParams, RigParams  # noqa: E402

H_NS = 100_000  # the step [ns]: times on the master's grid, (k H_NS) / 1e9 (cosim.master.algorithm)
H = H_NS / 1e9
STEP_TORQUE = 852.0  # N.m: what the speed PI asks for a pi rad/s step (the drive's first samples)


def _slave(cls, name, **parameters):
    slave = cls(instance_name=name)
    slave.setup_experiment(0.0)
    slave.enter_initialization_mode()
    for key, value in parameters.items():
        setattr(slave, key, value)
    return slave


def peak_creepage(mu0: float, B: float, lag: int, jacobi: bool = False, torque: float = STEP_TORQUE,
                  duration: float = 0.01, brake: float = 0.0) -> float:
    """The largest |creepage| from 0 to ``duration`` of the oracle with this ``lag``; ``jacobi``:
    the exchanges of a Jacobi master (the motor takes the command of the step before, the
    rig the motor's torque of the step before); ``brake`` [N.m]: the cut's first sample commands
    -brake (against the slip) in place of 0 N.m."""
    omega0 = 2 * math.pi
    motor = _slave(TractionMotor, "motor", psi_r_ref=5.0)
    rig = _slave(RollerRig, "rig", torque_profile=1, omega_motor_start=omega0, mu0=mu0, B=B, A=0.4)
    motor.omega_motor = omega0
    motor.exit_initialization_mode()
    rig.exit_initialization_mode()
    oracle = Oracle(RigParams(), ContactParams(), OracleParams(lag=lag))
    peak, command, command_before, braked = 0.0, 0.0, 0.0, False
    for k in range(int(round(duration / H))):
        peak = max(peak, abs(rig.creepage))
        limit = oracle.sample(rig.creepage, rig.mu, command)
        command = max(-limit.torque, min(limit.torque, torque))  # the demand saturated at the limit, as the speed PI does
        if brake and limit.reason == CUT and not braked:
            command, braked = -math.copysign(brake, torque), True
        motor.T_e_ref = command_before if jacobi else command
        before = (motor.T_e, motor.T_e_mean, motor.T_e_start)  # the motor's outputs before its step
        motor.omega_motor = rig.omega_motor
        t = (k * H_NS) / 1e9
        motor.do_step(t, H)
        after = (motor.T_e, motor.T_e_mean, motor.T_e_start)
        rig.T_e, rig.T_e_mean, rig.T_e_start = before if jacobi else after
        rig.do_step(t, H)
        command_before = command
    return max(peak, abs(rig.creepage))  # (the end too, as a result table's last row)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mu0", type=float, default=0.06)
    parser.add_argument("--B", type=float, default=0.2)
    parser.add_argument("--jacobi", action="store_true", help="exchange as a Jacobi master does")
    parser.add_argument("--brake", type=float, default=0.0,
                        help="the cut's first sample commands this torque against the slip [N.m] (default 0: a cut to 0 N.m)")
    parser.add_argument("--torque", type=float, default=STEP_TORQUE,
                        help="command before the cut [N.m] (default: the drive's step; 452 is the wet phase's "
                             "remembered limit the paper scenario's 2.5 s step meets)")
    args = parser.parse_args()
    coupling = "Jacobi" if args.jacobi else "Gauss-Seidel controller-motor-rig"
    for lag in range(4):
        print(f"mu0 {args.mu0:g}, {coupling}: cut commanded {lag} sample(s) after the slip begins -> peak "
              f"creepage {100 * peak_creepage(args.mu0, args.B, lag, args.jacobi, args.torque, brake=args.brake):.2f} %")


if __name__ == "__main__":
    main()
