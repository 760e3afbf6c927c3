/* Traction motor FMU (TractionMotor.py's twin): induction machine (eq. 2-4 to 2-7),
 * indirect field-oriented current control and an ideal inverter (paper ref. [12]).
 *
 * Inputs T_e_ref and omega_motor are held over a communication step. The current
 * controller samples every sample_time (its own clock); between samples the machine
 * is advanced by the exact zero-order-hold solution. */
#include "traction_physics/unfused.h" /* first: no fused multiply-add in this file */
#include <math.h>

#include "TractionMotor_variables.h"
#include "fmu_shell.h"
#include "traction_physics/clarke.h"
#include "traction_physics/foc.h"
#include "traction_physics/machine.h"
#include "traction_physics/pyfloat.h"

#define V(name) (inst->v[VR_##name])

typedef struct {
    MachineCoefficients k;
    FieldOrientedControl foc;
    double clock_start, clock_period; /* SampleClock: instants t0 + k T_s, k counted */
    long long next_index;
    double x[4]; /* i_alpha, i_beta, psi_alpha, psi_beta */
    double u[2]; /* the voltage held since the last sample */
    double impulse, volt_seconds[2];
    int has_propagator;
    double propagator_omega_r, propagator_h;
    ZohPropagator propagator;
} MotorData;

static const char* const INTERNAL_NAMES[] = {"i_alpha", "i_beta", "psi_alpha", "psi_beta", "u_alpha", "u_beta",
                                             "flux_angle", "flux_estimate", "current_integrator_d",
                                             "current_integrator_q", "sample_index"};

static void update_outputs(tp_instance* inst)
{
    MotorData* m = inst->data;
    const double i_alpha = m->x[0], i_beta = m->x[1], psi_alpha = m->x[2], psi_beta = m->x[3];
    V(i_alpha) = i_alpha;
    V(i_beta) = i_beta;
    tp_alpha_beta_to_abc(i_alpha, i_beta, &V(i_a), &V(i_b), &V(i_c));
    V(T_e) = tp_torque(&m->k, i_alpha, i_beta, psi_alpha, psi_beta);
    V(psi_r) = py_hypot(psi_alpha, psi_beta);
    V(psi_r_cmd) = tp_foc_flux_reference(&m->foc, V(omega_motor));
    V(T_e_max) = tp_foc_torque_limit(&m->foc, V(omega_motor));
}

static int start(tp_instance* inst, tp_error* err)
{
    MotorData* m = inst->data;
    const MachineParams params = {.L_m = V(L_m), .L_s = V(L_s), .L_r = V(L_r), .R_s = V(R_s), .R_r = V(R_r),
                                  .pole_pairs = (int)V(pole_pairs)};
    const FocParams foc_params = {.psi_r_ref = V(psi_r_ref), .current_bandwidth = V(current_bandwidth),
                                  .sample_time = V(sample_time), .U_max = V(U_max), .I_max = V(I_max)};
    if (tp_machine_check(&params, err) || tp_foc_check(&foc_params, err)) return -1;
    m->k = tp_machine_coefficients(&params);
    const int weakened = V(field_weakening) != 0.0;
    const FieldWeakeningParams weakening = {.flux_voltage_share = V(flux_voltage_share),
                                            .voltage_margin = V(voltage_margin)};
    if (weakened && tp_field_weakening_check(&weakening, err)) return -1;
    tp_foc_init(&m->foc, &params, &foc_params, weakened ? &weakening : NULL);
    m->clock_start = inst->core->start_time;
    m->clock_period = foc_params.sample_time;
    m->next_index = 0;
    if (V(magnetised) != 0.0) { /* at the flux command of the start speed (psi_r_ref below base speed) */
        const double psi = tp_foc_flux_reference(&m->foc, V(omega_motor));
        tp_foc_reset_magnetised(&m->foc, psi);
        m->x[0] = psi / params.L_m;
        m->x[1] = 0.0;
        m->x[2] = psi;
        m->x[3] = 0.0;
    } else {
        tp_foc_reset_demagnetised(&m->foc);
        m->x[0] = m->x[1] = m->x[2] = m->x[3] = 0.0;
    }
    m->u[0] = m->u[1] = 0.0;
    m->has_propagator = 0;
    update_outputs(inst);
    V(T_e_mean) = V(T_e_start) = V(T_e);
    V(u_alpha) = V(u_beta) = V(u_a) = V(u_b) = V(u_c) = 0.0;
    return 0;
}

/* tp_zoh_propagator, computed again only when omega_r or h changes */
static const ZohPropagator* propagator(MotorData* m, double omega_r, double h)
{
    if (!m->has_propagator || m->propagator_omega_r != omega_r || m->propagator_h != h) {
        m->has_propagator = 1;
        m->propagator_omega_r = omega_r;
        m->propagator_h = h;
        m->propagator = tp_zoh_propagator(&m->k, omega_r, h);
    }
    return &m->propagator;
}

/* Exact step of the machine in two halves (u held), and the torque impulse over it by
 * Simpson's rule (eq. 3-12 at both ends and the middle, as k_T Im(conj(psi) i)). */
static void integrate(tp_instance* inst, double dt)
{
    MotorData* m = inst->data;
    const ZohPropagator* half = propagator(m, m->k.pole_pairs * V(omega_motor), 0.5 * dt);
    const double u_alpha = m->u[0], u_beta = m->u[1];
    cplx i_ss, psi_ss;
    tp_steady_state(&m->k, half, u_alpha, u_beta, &i_ss, &psi_ss);
    const cplx i0 = cplx_of(m->x[0], m->x[1]), psi0 = cplx_of(m->x[2], m->x[3]);
    cplx i1 = i0, psi1 = psi0;
    tp_relax(half, i_ss, psi_ss, &i1, &psi1);
    cplx i2 = i1, psi2 = psi1;
    tp_relax(half, i_ss, psi_ss, &i2, &psi2);
    m->x[0] = i2.re;
    m->x[1] = i2.im;
    m->x[2] = psi2.re;
    m->x[3] = psi2.im;
    const double torques = cplx_mul(cplx_conj(psi0), i0).im + 4.0 * cplx_mul(cplx_conj(psi1), i1).im +
                           cplx_mul(cplx_conj(psi2), i2).im;
    m->impulse += dt / 6.0 * m->k.k_T * torques;
    m->volt_seconds[0] += dt * u_alpha;
    m->volt_seconds[1] += dt * u_beta;
}

static int advance(tp_instance* inst, double t, double h, tp_error* err)
{
    (void)err;
    MotorData* m = inst->data;
    const double t_end = t + h;
    double now = t;
    m->impulse = 0.0;
    m->volt_seconds[0] = m->volt_seconds[1] = 0.0;
    V(T_e_start) = V(T_e);
    double instant;
    while (tp_sample_due(m->clock_start, m->next_index, m->clock_period, t_end, &instant)) {
        if (instant > now) {
            integrate(inst, instant - now);
            now = instant;
        }
        tp_foc_sample(&m->foc, m->x[0], m->x[1], V(omega_motor), V(T_e_ref), &m->u[0], &m->u[1]);
        m->next_index += 1;
    }
    if (t_end > now) integrate(inst, t_end - now);
    update_outputs(inst);
    V(T_e_mean) = m->impulse / h;
    V(u_alpha) = m->volt_seconds[0] / h;
    V(u_beta) = m->volt_seconds[1] / h;
    tp_alpha_beta_to_abc(V(u_alpha), V(u_beta), &V(u_a), &V(u_b), &V(u_c));
    return 0;
}

static void internal_state(const tp_instance* inst, double* values)
{
    const MotorData* m = inst->data;
    for (int k = 0; k < 4; ++k) values[k] = m->x[k];
    values[4] = m->u[0];
    values[5] = m->u[1];
    values[6] = m->foc.theta;
    values[7] = m->foc.psi_est;
    values[8] = m->foc.integ_d;
    values[9] = m->foc.integ_q;
    values[10] = (double)m->next_index;
}

const tp_model TP_MODEL = {.identifier = TP_MODEL_IDENTIFIER, .guid = TP_MODEL_GUID, .n_variables = TP_N_VARIABLES,
                           .variables = TP_VARIABLES, .data_size = sizeof(MotorData), .n_internal = 11,
                           .internal_names = INTERNAL_NAMES, .start = start, .advance = advance,
                           .internal_state = internal_state};
