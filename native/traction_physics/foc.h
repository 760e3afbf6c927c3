/* Indirect (rotor) field-oriented current control with an ideal inverter (foc.py;
 * Bose 2002, section 8.3): synchronous-frame PI current regulators with decoupling,
 * the inverter's voltage limit, back-calculation anti-windup, current-model flux
 * estimate and angle. One tp_foc_sample is one sample instant. */
#ifndef TRACTION_PHYSICS_FOC_H
#define TRACTION_PHYSICS_FOC_H

#include "parameters.h"

typedef struct {
    MachineParams machine;
    FocParams params;
    double K_p, K_i_d, K_i_q;
    double flux_drop, sigma_L_s, L_m, Lm_over_Lr, inv_tau_r, k_T;
    int n_p;
    double T_s, psi_floor, U_max, i_d_ref, i_q_max;
    /* the state (STATE): flux angle, flux estimate, PI integrators */
    double theta, psi_est, integ_d, integ_q;
} FieldOrientedControl;

void tp_foc_init(FieldOrientedControl* foc, const MachineParams* machine, const FocParams* params);
void tp_foc_reset_magnetised(FieldOrientedControl* foc);
void tp_foc_reset_demagnetised(FieldOrientedControl* foc);
/* One sample: measured currents [A], shaft speed [rad/s], T_e* [N.m] -> (u_alpha, u_beta) [V] */
void tp_foc_sample(FieldOrientedControl* foc, double i_alpha, double i_beta, double omega_motor,
                   double T_e_ref, double* u_alpha, double* u_beta);

#endif
