#include "unfused.h" /* first: no fused multiply-add in this file */

#include "flux_observer.h"

#include <math.h>

void tp_flux_observer_init(FluxObserver* f, const MachineParams* params)
{
    const double tau_r = tp_machine_tau_r(params);
    f->gain = params->L_m / tau_r; /* L_m / t_r */
    f->inv_tau_r = 1.0 / tau_r;
    f->pole_pairs = params->pole_pairs;
    f->k_T = tp_machine_torque_constant(params);
    f->L_m = params->L_m;
    f->stator = tp_machine_coefficients(params);
    f->psi = f->i = f->psi_before = f->i_before = cplx_of(0.0, 0.0);
    f->has_key = 0;
    f->key_omega_r = f->key_h = 0.0;
    f->decay = f->w0 = f->w1 = cplx_of(0.0, 0.0);
}

void tp_flux_observer_start(FluxObserver* f, double i_alpha, double i_beta)
{
    f->i = cplx_of(i_alpha, i_beta);
    f->psi = cplx_mul(cplx_real(f->L_m), f->i);
}

/* (e^{zh}, (L_m/t_r) phi_1, (L_m/t_r) phi_2 / h), computed again only when omega_r or h change */
static void coefficients(FluxObserver* f, double omega_r, double h)
{
    if (f->has_key && omega_r == f->key_omega_r && h == f->key_h) return;
    const cplx z = cplx_of(-f->inv_tau_r, omega_r);
    const cplx zh = cplx_mul(z, cplx_real(h));
    const cplx decay = cplx_exp(zh);
    const cplx decay_1 = cplx_sub(decay, cplx_real(1.0));
    const cplx phi_1 = cplx_div(decay_1, z);
    const cplx phi_2 = cplx_div(cplx_sub(decay_1, zh), cplx_mul(z, z));
    f->has_key = 1;
    f->key_omega_r = omega_r;
    f->key_h = h;
    f->decay = decay;
    f->w0 = cplx_mul(cplx_real(f->gain), phi_1);
    f->w1 = cplx_div(cplx_mul(cplx_real(f->gain), phi_2), cplx_real(h));
}

void tp_flux_observer_step(FluxObserver* f, double i_alpha, double i_beta, double omega_motor, double h)
{
    const cplx i1 = cplx_of(i_alpha, i_beta);
    coefficients(f, f->pole_pairs * omega_motor, h);
    const cplx i0 = f->i;
    f->psi_before = f->psi;
    f->i_before = i0;
    /* the current model of eq. 2-6, 2-7 over the interval */
    f->psi = cplx_add(cplx_add(cplx_mul(f->decay, f->psi), cplx_mul(f->w0, i0)),
                      cplx_mul(f->w1, cplx_sub(i1, i0)));
    f->i = i1;
}

double tp_flux_observer_torque(const FluxObserver* f, double i_alpha, double i_beta)
{
    return f->k_T * (f->psi.re * i_beta - f->psi.im * i_alpha); /* eq. 3-12 */
}

double tp_flux_observer_interval_torque(const FluxObserver* f, double u_alpha, double u_beta, double omega_motor,
                                        double h)
{
    const MachineCoefficients* k = &f->stator;
    const cplx psi_mean = cplx_mul(cplx_real(0.5), cplx_add(f->psi_before, f->psi));
    const cplx rotor = cplx_of(k->inv_tau_r, -k->pole_pairs * omega_motor);
    /* eq. 2-4, 2-5 integrated over the interval: the mean current */
    const cplx volts = cplx_mul(cplx_real(k->b), cplx_of(u_alpha, u_beta));
    const cplx back = cplx_mul(cplx_mul(cplx_real(k->c), rotor), psi_mean);
    const cplx rise = cplx_div(cplx_sub(f->i, f->i_before), cplx_real(h));
    const cplx i_mean = cplx_div(cplx_sub(cplx_add(volts, back), rise), cplx_real(k->a));
    return f->k_T * (psi_mean.re * i_mean.im - psi_mean.im * i_mean.re); /* eq. 3-12 */
}

void tp_flux_observer_get_state(const FluxObserver* f, double* values)
{
    values[0] = f->psi.re;
    values[1] = f->psi.im;
    values[2] = f->i.re;
    values[3] = f->i.im;
}

void tp_torque_scale_init(TorqueScale* s)
{
    s->value = 1.0;
    s->rate = 0.02;
    s->least_torque = 50.0;
    s->count = 0;
    for (int k = 0; k <= TP_TORQUE_SCALE_STEADY_SAMPLES; ++k) {
        s->commands[k] = 0.0;
        s->held[k] = 0;
    }
}

double tp_torque_scale_observe(TorqueScale* s, double estimate, double command, int held)
{
    enum { N = TP_TORQUE_SCALE_STEADY_SAMPLES };
    /* recent = the last N entries */
    const int first = s->count > N ? s->count - N : 0;
    const int n = s->count - first;
    const double* recent = s->commands + first;
    const int* recent_held = s->held + first;
    const double old = s->value;
    int steady = n == N;
    for (int k = 0; k < n && steady; ++k)
        if (!recent_held[k]) steady = 0; /* None in recent */
    if (steady && fabs(recent[0]) >= s->least_torque) {
        double high = recent[0], low = recent[0]; /* max(recent), min(recent) as Python's */
        for (int k = 1; k < n; ++k) {
            if (recent[k] > high) high = recent[k];
            if (recent[k] < low) low = recent[k];
        }
        if (high - low <= 0.01 * fabs(recent[0])) {
            const double ratio = estimate / recent[n - 1];
            if (0.5 < ratio && ratio < 1.5) s->value += s->rate * (ratio - s->value);
        }
    }
    /* commands = [*recent, command if held else None] */
    double commands[N + 1];
    int flags[N + 1];
    for (int k = 0; k < n; ++k) {
        commands[k] = recent[k];
        flags[k] = recent_held[k];
    }
    commands[n] = held ? command : 0.0;
    flags[n] = held ? 1 : 0;
    for (int k = 0; k <= n; ++k) {
        s->commands[k] = commands[k];
        s->held[k] = flags[k];
    }
    s->count = n + 1;
    return s->value / old;
}
