/* Indirect (rotor) field-oriented current control with an ideal inverter (foc.py;
 * Bose 2002, section 8.3): synchronous-frame PI current regulators with decoupling,
 * the inverter's voltage limit, back-calculation anti-windup, current-model flux
 * estimate and angle. One tp_foc_sample is one sample instant. Above base speed, with
 * field weakening, the flux command falls as 1/omega and the torque current is limited
 * by the voltage the inverter has left at that speed as well as by the current limit. */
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
    int weakened; /* field weakening on (foc.py: weakening is not None) */
    FieldWeakeningParams weakening;
    /* _weakened_at: the field weakening of one shaft speed, (i_d*, driving, braking i_q limits) */
    int has_weakened_at;
    double weakened_omega, weakened_value[3];
    /* the state (STATE): flux angle, flux estimate, PI integrators */
    double theta, psi_est, integ_d, integ_q;
} FieldOrientedControl;

/* weakening: the field weakening parameters, or NULL (the paper's constant flux) */
void tp_foc_init(FieldOrientedControl* foc, const MachineParams* machine, const FocParams* params,
                 const FieldWeakeningParams* weakening);
/* A drive magnetised at the flux psi [Wb] (reset_magnetised(psi); psi_r* its default) */
void tp_foc_reset_magnetised(FieldOrientedControl* foc, double psi);
void tp_foc_reset_demagnetised(FieldOrientedControl* foc);
/* The largest driving torque [N.m] the drive gives now: k_T psi i_q limit (eq. 3-12) */
double tp_foc_torque_limit(FieldOrientedControl* foc, double omega_motor);
/* psi_r* [Wb]: the parameter, or in field weakening L_m i_d* at this speed */
double tp_foc_flux_reference(FieldOrientedControl* foc, double omega_motor);
/* One sample: measured currents [A], shaft speed [rad/s], T_e* [N.m] -> (u_alpha, u_beta) [V] */
void tp_foc_sample(FieldOrientedControl* foc, double i_alpha, double i_beta, double omega_motor,
                   double T_e_ref, double* u_alpha, double* u_beta);

#endif
