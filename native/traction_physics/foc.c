#include "foc.h"

#include <math.h>

#include "pyfloat.h"

#include "clarke.h"

#define TP_TWO_PI (2.0 * 3.141592653589793)

/* Python's max(a, b) returns a unless b > a (NaN-propagation as Python's). */

void tp_foc_init(FieldOrientedControl* foc, const MachineParams* machine, const FocParams* params)
{
    foc->machine = *machine;
    foc->params = *params;
    const double alpha = params->current_bandwidth;
    const double sigma = tp_machine_sigma(machine);
    foc->K_p = alpha * sigma * machine->L_s;        /* internal-model design (Harnefors & Nee 1998) */
    foc->K_i_d = alpha * tp_machine_R_sigma(machine);
    foc->K_i_q = alpha * machine->R_s;
    foc->flux_drop = machine->L_m * machine->R_r / py_pow(machine->L_r, 2);
    foc->sigma_L_s = sigma * machine->L_s;
    foc->L_m = machine->L_m;
    foc->Lm_over_Lr = machine->L_m / machine->L_r;
    foc->inv_tau_r = 1.0 / tp_machine_tau_r(machine);
    foc->k_T = tp_machine_torque_constant(machine);
    foc->n_p = machine->pole_pairs;
    foc->T_s = params->sample_time;
    foc->psi_floor = 0.05 * params->psi_r_ref;
    foc->U_max = params->U_max;
    foc->i_d_ref = params->psi_r_ref / foc->L_m; /* the flux current of psi_r* */
    foc->i_q_max = sqrt(py_max(py_pow(params->I_max, 2) - py_pow(foc->i_d_ref, 2), 0.0));
    tp_foc_reset_magnetised(foc);
}

/* A drive magnetised at rest: flux at psi_r*, theta 0, the d integrator at R_sigma i_d*. */
void tp_foc_reset_magnetised(FieldOrientedControl* foc)
{
    const double i_d_ref = foc->params.psi_r_ref / foc->L_m;
    foc->theta = 0.0;
    foc->psi_est = foc->params.psi_r_ref;
    foc->integ_d = tp_machine_R_sigma(&foc->machine) * i_d_ref;
    foc->integ_q = 0.0;
}

void tp_foc_reset_demagnetised(FieldOrientedControl* foc)
{
    foc->theta = foc->psi_est = foc->integ_d = foc->integ_q = 0.0;
}

/* (i_d*, i_q*) from psi_r* and T_e*, i_q* limited by the current limit */
static void current_references(const FieldOrientedControl* foc, double T_e_ref, double* i_d_ref, double* i_q_ref)
{
    const double psi = py_max(foc->psi_est, foc->psi_floor);
    const double i_q = T_e_ref / (foc->k_T * psi);
    *i_d_ref = foc->i_d_ref;
    *i_q_ref = py_max(-foc->i_q_max, py_min(foc->i_q_max, i_q));
}

void tp_foc_sample(FieldOrientedControl* foc, double i_alpha, double i_beta, double omega_motor,
                   double T_e_ref, double* u_alpha, double* u_beta)
{
    const double T_s = foc->T_s;
    double i_d_ref, i_q_ref, i_d, i_q;
    current_references(foc, T_e_ref, &i_d_ref, &i_q_ref);
    const double psi = py_max(foc->psi_est, foc->psi_floor);
    const double omega_slip = foc->L_m * foc->inv_tau_r * i_q_ref / psi; /* L_m R_r i_q* / (L_r psi_r) */
    const double omega_e = foc->n_p * omega_motor + omega_slip;
    const double cos_t = cos(foc->theta), sin_t = sin(foc->theta);
    tp_park(i_alpha, i_beta, cos_t, sin_t, &i_d, &i_q);
    const double e_d = i_d_ref - i_d, e_q = i_q_ref - i_q;
    /* PI plus decoupling of the cross-coupling and back-EMF terms */
    const double u_d_pi = foc->K_p * e_d + foc->integ_d;
    const double u_q_pi = foc->K_p * e_q + foc->integ_q;
    const double u_d = u_d_pi - omega_e * foc->sigma_L_s * i_q - foc->flux_drop * psi;
    const double u_q = u_q_pi + omega_e * (foc->sigma_L_s * i_d + foc->Lm_over_Lr * psi);
    /* inverter voltage limit, then back-calculation anti-windup (gain 1/K_p) */
    const double magnitude = hypot(u_d, u_q);
    const double scale = magnitude > 0.0 ? py_min(1.0, foc->U_max / magnitude) : 1.0;
    const double u_d_lim = scale * u_d, u_q_lim = scale * u_q;
    foc->integ_d += foc->K_i_d * T_s * (e_d + (u_d_lim - u_d) / foc->K_p);
    foc->integ_q += foc->K_i_q * T_s * (e_q + (u_q_lim - u_q) / foc->K_p);
    tp_inverse_park(u_d_lim, u_q_lim, cos_t, sin_t, u_alpha, u_beta);
    /* current-model flux estimate (t_r dpsi/dt = L_m i_d* - psi) and angle update */
    foc->psi_est += T_s * foc->inv_tau_r * (foc->L_m * i_d_ref - foc->psi_est);
    foc->theta = remainder(foc->theta + omega_e * T_s, TP_TWO_PI);
}
