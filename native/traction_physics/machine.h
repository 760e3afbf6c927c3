/* Induction machine in the stationary alpha-beta frame, eq. 2-4 to 2-7 (machine.py).
 *
 *   di/dt   = -a i + c (1/t_r - j omega_r) psi + u / (sigma L_s)     (2-4, 2-5)
 *   dpsi/dt = (L_m / t_r) i - (1/t_r - j omega_r) psi                 (2-6, 2-7)
 */
#ifndef TRACTION_PHYSICS_MACHINE_H
#define TRACTION_PHYSICS_MACHINE_H

#include "cplx.h"
#include "parameters.h"

/* The constant coefficients of eq. 2-4 to 2-7 (MachineCoefficients). */
typedef struct {
    double a, c, b, g, inv_tau_r, k_T;
    int pole_pairs;
} MachineCoefficients;

/* What the exact zero-order-hold step needs of M for one (omega_r, h) (zoh_propagator):
 * m21, m22, det M and e^{Mh} = ((a11, a12), (a21, a22)). */
typedef struct {
    cplx m21, m22, det, a11, a12, a21, a22;
} ZohPropagator;

MachineCoefficients tp_machine_coefficients(const MachineParams* p);
ZohPropagator tp_zoh_propagator(const MachineCoefficients* k, double omega_r, double h);
/* (i_ss, psi_ss): the state the held voltage drives towards, M x_ss = -(b u, 0) */
void tp_steady_state(const MachineCoefficients* k, const ZohPropagator* pr, double u_alpha, double u_beta,
                     cplx* i_ss, cplx* psi_ss);
/* (i, psi) one propagator step later: x_ss + e^{Mh} (x - x_ss) */
void tp_relax(const ZohPropagator* pr, cplx i_ss, cplx psi_ss, cplx* i, cplx* psi);
/* T_e = 3/2 n_p L_m/L_r (psi_alpha i_beta - psi_beta i_alpha), eq. 3-12 */
double tp_torque(const MachineCoefficients* k, double i_alpha, double i_beta, double psi_alpha, double psi_beta);

#endif
