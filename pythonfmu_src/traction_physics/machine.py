"""Induction machine in the stationary alpha-beta frame, eq. 2-4 to 2-7.

States: stator current i_s = (i_alpha, i_beta) [A] and rotor flux
psi_r = (psi_alpha, psi_beta) [Wb]; input: stator voltage (u_alpha, u_beta) [V]
and electrical rotor speed omega_r = n_p omega_motor [rad/s].

Written in complex form, i = i_alpha + j i_beta, psi = psi_alpha + j psi_beta:

    di/dt   = -a i + c (1/t_r - j omega_r) psi + u / (sigma L_s)     (2-4, 2-5)
    dpsi/dt = (L_m / t_r) i - (1/t_r - j omega_r) psi                 (2-6, 2-7)

with a = R_s/(sigma L_s) + (1 - sigma)/(sigma t_r) and c = L_m/(sigma L_s L_r).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .elementary import complex_exp, complex_sqrt
from .parameters import MachineParams


@dataclass(frozen=True)
class MachineCoefficients:
    """The constant coefficients of eq. 2-4 to 2-7, computed once from MachineParams."""

    a: float  # R_s/(sigma L_s) + (1-sigma)/(sigma t_r) [1/s]
    c: float  # L_m/(sigma L_s L_r) [1/(H)]
    b: float  # 1/(sigma L_s) [1/H]
    g: float  # L_m / t_r [ohm]
    inv_tau_r: float  # 1/t_r [1/s]
    k_T: float  # 3/2 n_p L_m/L_r [N.m/(Wb.A)]
    pole_pairs: int

    @classmethod
    def of(cls, p: MachineParams) -> "MachineCoefficients":
        sigma, tau_r = p.sigma, p.tau_r
        return cls(
            a=p.R_s / (sigma * p.L_s) + (1.0 - sigma) / (sigma * tau_r),
            c=p.L_m / (sigma * p.L_s * p.L_r),
            b=1.0 / (sigma * p.L_s),
            g=p.L_m / tau_r,
            inv_tau_r=1.0 / tau_r,
            k_T=p.torque_constant,
            pole_pairs=p.pole_pairs,
        )


def derivatives(k: MachineCoefficients, i_alpha: float, i_beta: float,
                psi_alpha: float, psi_beta: float, omega_r: float,
                u_alpha: float, u_beta: float) -> tuple[float, float, float, float]:
    """Right-hand side of eq. 2-4 to 2-7; omega_r is the electrical rotor speed."""
    di_alpha = (-k.a * i_alpha + k.c * k.inv_tau_r * psi_alpha + k.c * omega_r * psi_beta
                + k.b * u_alpha)  # eq. 2-4
    di_beta = (-k.a * i_beta - k.c * omega_r * psi_alpha + k.c * k.inv_tau_r * psi_beta
               + k.b * u_beta)  # eq. 2-5
    dpsi_alpha = k.g * i_alpha - k.inv_tau_r * psi_alpha - omega_r * psi_beta  # eq. 2-6
    dpsi_beta = k.g * i_beta + omega_r * psi_alpha - k.inv_tau_r * psi_beta  # eq. 2-7
    return di_alpha, di_beta, dpsi_alpha, dpsi_beta


def torque(k: MachineCoefficients, i_alpha: float, i_beta: float,
           psi_alpha: float, psi_beta: float) -> float:
    """Electromagnetic torque T_e = 3/2 n_p L_m/L_r (psi_alpha i_beta - psi_beta i_alpha) [N.m].

    This is eq. 3-12 with the paper's P read as 3/2 n_p (amplitude-invariant Clarke).
    """
    return k.k_T * (psi_alpha * i_beta - psi_beta * i_alpha)


def step_exact(k: MachineCoefficients, i_alpha: float, i_beta: float,
               psi_alpha: float, psi_beta: float, omega_r: float,
               u_alpha: float, u_beta: float, h: float) -> tuple[float, float, float, float]:
    """Advance eq. 2-4 to 2-7 by h with u and omega_r held: the exact zero-order-hold solution.

    With u and omega_r constant the model is linear and time invariant,
    x' = M x + N u with x = (i, psi) complex, so x(h) = x_ss + e^{M h} (x(0) - x_ss)
    where x_ss = -M^-1 N u. The 2x2 complex exponential is evaluated in closed
    form from the eigenvalues of M (Sylvester's formula). No truncation error:
    the only approximation is holding omega_r over the step.
    """
    return propagate(k, zoh_propagator(k, omega_r, h), i_alpha, i_beta, psi_alpha, psi_beta,
                     u_alpha, u_beta)


def zoh_propagator(k: MachineCoefficients, omega_r: float, h: float) -> tuple:
    """What ``step_exact`` needs of M for one (omega_r, h), computed once for many steps:
    (m21, m22, det M, and e^{Mh} = ((a11, a12), (a21, a22)), all complex)."""
    rot = complex(k.inv_tau_r, -omega_r)  # 1/t_r - j omega_r
    m11, m12 = -k.a, k.c * rot
    m21, m22 = k.g, -rot
    det = m11 * m22 - m12 * m21
    # Eigenvalues of M
    half_tr = 0.5 * (m11 + m22)
    root = complex_sqrt(half_tr * half_tr - det)
    lam1, lam2 = half_tr + root, half_tr - root
    exp1, exp2 = complex_exp(lam1 * h), complex_exp(lam2 * h)
    # e^{Mh} = f0 I + f1 M with f1 = (e1 - e2)/(l1 - l2), f0 = (l1 e2 - l2 e1)/(l1 - l2)
    diff = lam1 - lam2
    f1 = (exp1 - exp2) / diff
    f0 = (lam1 * exp2 - lam2 * exp1) / diff
    return m21, m22, det, f0 + f1 * m11, f1 * m12, f1 * m21, f0 + f1 * m22


def propagate(k: MachineCoefficients, propagator: tuple, i_alpha: float, i_beta: float,
              psi_alpha: float, psi_beta: float, u_alpha: float,
              u_beta: float) -> tuple[float, float, float, float]:
    """x(h) = x_ss + e^{Mh} (x(0) - x_ss) with a ``zoh_propagator`` of M."""
    i_ss, psi_ss = steady_state(k, propagator, u_alpha, u_beta)
    i1, psi1 = relax(propagator, i_ss, psi_ss, complex(i_alpha, i_beta), complex(psi_alpha, psi_beta))
    return i1.real, i1.imag, psi1.real, psi1.imag


def steady_state(k: MachineCoefficients, propagator: tuple, u_alpha: float,
                 u_beta: float) -> tuple[complex, complex]:
    """(i_ss, psi_ss): the state the held voltage drives towards, M x_ss = -(b u, 0)."""
    m21, m22, det = propagator[:3]
    bu = k.b * complex(u_alpha, u_beta)
    return -bu * m22 / det, bu * m21 / det


def relax(propagator: tuple, i_ss: complex, psi_ss: complex, i: complex,
          psi: complex) -> tuple[complex, complex]:
    """The complex state (i, psi) one propagator step later: x_ss + e^{Mh} (x - x_ss)."""
    a11, a12, a21, a22 = propagator[3:]
    e_i, e_psi = i - i_ss, psi - psi_ss
    return i_ss + a11 * e_i + a12 * e_psi, psi_ss + a21 * e_i + a22 * e_psi


def speed_sensitivity(k: MachineCoefficients, propagator: tuple, psi_start: complex,
                      psi_end: complex, h: float) -> tuple[complex, complex]:
    """d(i, psi)(h) / d(omega_r) of one ``propagate`` step, held u, to third order in h.

    The sensitivity s = dx/d(omega_r) obeys the variational equation of eq. 2-4 to 2-7,
    s' = M s + (dM/d(omega_r)) x, s(0) = 0, where omega_r enters only as -j omega_r psi,
    so (dM/d(omega_r)) (i, psi) = (-j c psi, j psi). The trapezoidal rule on its
    solution s(h) = integral of e^{M(h-t)} (dM/d(omega_r)) x(t) dt gives
    s(h) = h/2 (e^{Mh} (dM/d(omega_r)) x(0) + (dM/d(omega_r)) x(h)).
    """
    _, _, _, a11, a12, a21, a22 = propagator
    w_i, w_psi = -1j * k.c * psi_start, 1j * psi_start
    half = 0.5 * h
    return (half * (a11 * w_i + a12 * w_psi - 1j * k.c * psi_end),
            half * (a21 * w_i + a22 * w_psi + 1j * psi_end))


def steady_state_torque(p: MachineParams, u_peak: float, omega_e: float,
                        omega_slip: float) -> float:
    """Torque of the T-equivalent circuit fed with a balanced voltage of peak u_peak [V].

    Stator frequency omega_e, slip frequency omega_slip = omega_e - n_p omega_motor
    [rad/s]. T = 3/2 n_p |I_r|^2 R_r / omega_slip with peak-value phasors.
    """
    X_m = omega_e * p.L_m
    Z_rotor = complex(p.R_r * omega_e / omega_slip, omega_e * (p.L_r - p.L_m))
    Z_m = complex(0.0, X_m)
    Z = complex(p.R_s, omega_e * (p.L_s - p.L_m)) + Z_m * Z_rotor / (Z_m + Z_rotor)
    I_s = u_peak / Z
    I_r = I_s * Z_m / (Z_m + Z_rotor)
    return 1.5 * p.pole_pairs * abs(I_r) ** 2 * p.R_r / omega_slip


def flux_magnitude(psi_alpha: float, psi_beta: float) -> float:
    """|psi_r| [Wb]."""
    return math.hypot(psi_alpha, psi_beta)
