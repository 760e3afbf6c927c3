#include "unfused.h" /* first: no fused multiply-add in this file */

#include "foc.h"

#include <math.h>

#include "pyfloat.h"

#include "clarke.h"
#include "elementary.h"

#define TP_TWO_PI (2.0 * 3.141592653589793)

/* Python's max(a, b) returns a unless b > a (NaN-propagation as Python's). */

void tp_foc_init(FieldOrientedControl* foc, const MachineParams* machine, const FocParams* params,
                 const FieldWeakeningParams* weakening)
{
    foc->machine = *machine;
    foc->params = *params;
    foc->weakened = weakening != NULL;
    if (weakening) foc->weakening = *weakening;
    else foc->weakening.flux_voltage_share = foc->weakening.voltage_margin = 0.0;
    foc->has_weakened_at = 0;
    foc->weakened_omega = foc->weakened_value[0] = foc->weakened_value[1] = foc->weakened_value[2] = 0.0;
    const double alpha = params->current_bandwidth;
    const double sigma = tp_machine_sigma(machine);
    foc->K_p = alpha * sigma * machine->L_s;        /* internal-model design (Harnefors & Nee 1998) */
    foc->K_i_d = alpha * tp_machine_R_sigma(machine);
    foc->K_i_q = alpha * machine->R_s;
    foc->flux_drop = machine->L_m * machine->R_r / tpm_square(machine->L_r);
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
    foc->i_q_max = sqrt(py_max(tpm_square(params->I_max) - tpm_square(foc->i_d_ref), 0.0));
    tp_foc_reset_magnetised(foc, params->psi_r_ref);
}

/* A drive that has been magnetised: flux at psi, theta 0, the d integrator at R_sigma i_d*
 * of that steady state (the current loop starts without a transient). */
void tp_foc_reset_magnetised(FieldOrientedControl* foc, double psi)
{
    const double i_d_ref = psi / foc->L_m;
    foc->theta = 0.0;
    foc->psi_est = psi;
    foc->integ_d = tp_machine_R_sigma(&foc->machine) * i_d_ref;
    foc->integ_q = 0.0;
}

void tp_foc_reset_demagnetised(FieldOrientedControl* foc)
{
    foc->theta = foc->psi_est = foc->integ_d = foc->integ_q = 0.0;
}

/* The steady-state voltage of i_q = sign q (rotor-flux frame) against the limit: f(q) = |u|^2 -
 * (margin U_max)^2 and its slope df/dq (_voltage_limited's f_and_slope) */
typedef struct {
    double i_d, omega_r, sign, slip_per_amp, sigma_L_s, L_s, R_s, u_max_sq;
} VoltageLimit;

static void f_and_slope(const VoltageLimit* v, double q, double* f, double* slope)
{
    const double i_q = v->sign * q;
    const double omega_e = v->omega_r + v->slip_per_amp * i_q;
    const double u_d = v->R_s * v->i_d - omega_e * v->sigma_L_s * i_q;
    const double u_q = v->R_s * i_q + omega_e * v->L_s * v->i_d;
    const double du_d = -v->sigma_L_s * (omega_e + v->slip_per_amp * i_q); /* d u_d / d i_q */
    const double du_q = v->R_s + v->slip_per_amp * v->L_s * v->i_d;
    *f = u_d * u_d + u_q * u_q - v->u_max_sq;
    *slope = v->sign * 2.0 * (u_d * du_d + u_q * du_q);
}

/* The largest q in [0, q_max] whose i_q = sign q keeps the steady-state voltage within
 * margin U_max: safeguarded Newton on f(q) from q_max (at most 60 iterations). */
static double voltage_limited(const FieldOrientedControl* foc, double i_d, double psi, double omega_r, double sign,
                              double q_max)
{
    VoltageLimit v;
    v.i_d = i_d;
    v.omega_r = omega_r;
    v.sign = sign;
    v.slip_per_amp = foc->L_m * foc->inv_tau_r / psi;
    v.sigma_L_s = foc->sigma_L_s;
    v.L_s = foc->machine.L_s;
    v.R_s = foc->machine.R_s;
    v.u_max_sq = tpm_square(foc->weakening.voltage_margin * foc->U_max);
    double f, slope, f0, unused;
    f_and_slope(&v, q_max, &f, &slope);
    if (f <= 0.0) return q_max;
    f_and_slope(&v, 0.0, &f0, &unused);
    if (f0 >= 0.0) return 0.0; /* not even the flux fits (far beyond what share and margin allow) */
    double lo = 0.0, hi = q_max, q = q_max;
    for (int iteration = 0; iteration < 60; ++iteration) {
        double q_new = slope > 0.0 ? q - f / slope : 0.5 * (lo + hi);
        if (!(lo <= q_new && q_new <= hi)) q_new = 0.5 * (lo + hi);
        if (fabs(q_new - q) <= 1e-9 * (1.0 + q_max)) return q_new;
        f_and_slope(&v, q_new, &f, &slope);
        if (f > 0.0) hi = q_new;
        else lo = q_new;
        q = q_new;
    }
    return lo;
}

/* (i_d*, driving i_q limit, braking i_q limit) [A] at this shaft speed, computed again only
 * when it changes (_field_weakening): psi_r* = min(psi_rated, share U_max L_m / (L_s |omega_r|)),
 * each i_q limit the largest |i_q| within the current limit whose steady-state stator voltage is
 * at most margin U_max. */
static const double* field_weakening(FieldOrientedControl* foc, double omega_motor)
{
    if (foc->has_weakened_at && foc->weakened_omega == omega_motor) return foc->weakened_value;
    const double omega_r = foc->n_p * omega_motor;
    const double no_load_volts_per_wb = fabs(omega_r) * foc->machine.L_s / foc->L_m;
    const double budget = foc->weakening.flux_voltage_share * foc->U_max;
    double psi = foc->params.psi_r_ref;
    if (no_load_volts_per_wb * psi > budget) psi = budget / no_load_volts_per_wb;
    const double i_d = psi / foc->L_m;
    const double i_q_current = sqrt(py_max(tpm_square(foc->params.I_max) - tpm_square(i_d), 0.0));
    const double driving = voltage_limited(foc, i_d, psi, omega_r, 1.0, i_q_current);
    const double braking = voltage_limited(foc, i_d, psi, omega_r, -1.0, i_q_current);
    foc->weakened_value[0] = i_d;
    foc->weakened_value[1] = driving;
    foc->weakened_value[2] = braking;
    foc->weakened_omega = omega_motor;
    foc->has_weakened_at = 1;
    return foc->weakened_value;
}

/* (i_d*, i_q*) from psi_r* and T_e*, i_q* limited by the current limit (and in field
 * weakening psi_r* and the limits at the shaft speed omega_motor) */
static void current_references(FieldOrientedControl* foc, double T_e_ref, double omega_motor, double* i_d_ref,
                               double* i_q_ref)
{
    const double psi = py_max(foc->psi_est, foc->psi_floor);
    const double i_q = T_e_ref / (foc->k_T * psi);
    if (!foc->weakened) {
        *i_d_ref = foc->i_d_ref;
        *i_q_ref = py_max(-foc->i_q_max, py_min(foc->i_q_max, i_q));
        return;
    }
    const double* weakening = field_weakening(foc, omega_motor);
    *i_d_ref = weakening[0];
    *i_q_ref = py_max(-weakening[2], py_min(weakening[1], i_q));
}

double tp_foc_torque_limit(FieldOrientedControl* foc, double omega_motor)
{
    const double psi = py_max(foc->psi_est, foc->psi_floor);
    if (!foc->weakened) return foc->k_T * psi * foc->i_q_max;
    return foc->k_T * psi * field_weakening(foc, omega_motor)[1];
}

double tp_foc_flux_reference(FieldOrientedControl* foc, double omega_motor)
{
    if (!foc->weakened) return foc->params.psi_r_ref;
    return foc->L_m * field_weakening(foc, omega_motor)[0];
}

void tp_foc_sample(FieldOrientedControl* foc, double i_alpha, double i_beta, double omega_motor,
                   double T_e_ref, double* u_alpha, double* u_beta)
{
    const double T_s = foc->T_s;
    double i_d_ref, i_q_ref, i_d, i_q;
    current_references(foc, T_e_ref, omega_motor, &i_d_ref, &i_q_ref);
    const double psi = py_max(foc->psi_est, foc->psi_floor);
    const double omega_slip = foc->L_m * foc->inv_tau_r * i_q_ref / psi; /* L_m R_r i_q* / (L_r psi_r) */
    const double omega_e = foc->n_p * omega_motor + omega_slip;
    double cos_t, sin_t;
    tpm_cos_sin(foc->theta, &cos_t, &sin_t);
    tp_park(i_alpha, i_beta, cos_t, sin_t, &i_d, &i_q);
    const double e_d = i_d_ref - i_d, e_q = i_q_ref - i_q;
    /* PI plus decoupling of the cross-coupling and back-EMF terms */
    const double u_d_pi = foc->K_p * e_d + foc->integ_d;
    const double u_q_pi = foc->K_p * e_q + foc->integ_q;
    const double u_d = u_d_pi - omega_e * foc->sigma_L_s * i_q - foc->flux_drop * psi;
    const double u_q = u_q_pi + omega_e * (foc->sigma_L_s * i_d + foc->Lm_over_Lr * psi);
    /* inverter voltage limit, then back-calculation anti-windup (gain 1/K_p) */
    const double magnitude = py_hypot(u_d, u_q);
    const double scale = magnitude > 0.0 ? py_min(1.0, foc->U_max / magnitude) : 1.0;
    const double u_d_lim = scale * u_d, u_q_lim = scale * u_q;
    foc->integ_d += foc->K_i_d * T_s * (e_d + (u_d_lim - u_d) / foc->K_p);
    foc->integ_q += foc->K_i_q * T_s * (e_q + (u_q_lim - u_q) / foc->K_p);
    tp_inverse_park(u_d_lim, u_q_lim, cos_t, sin_t, u_alpha, u_beta);
    /* current-model flux estimate (t_r dpsi/dt = L_m i_d* - psi) and angle update */
    foc->psi_est += T_s * foc->inv_tau_r * (foc->L_m * i_d_ref - foc->psi_est);
    foc->theta = remainder(foc->theta + omega_e * T_s, TP_TWO_PI);
}
