#include "unfused.h" /* first: no fused multiply-add in this file */

#include "polach.h"

#include <math.h>

#include "pyfloat.h"
#include "elementary.h"

#define TP_PI 3.141592653589793


double tp_creepage(double v_roller, double v_wheel, double speed_floor)
{
    const double V = 0.5 * (v_roller + v_wheel); /* eq. 2-11 */
    return (v_roller - v_wheel) / py_max(fabs(V), speed_floor);
}

double tp_traction_coefficient(const PolachCondition* cond, double slip_velocity)
{
    return cond->mu0 * ((1.0 - cond->A) * tpm_exp(-cond->B * fabs(slip_velocity)) + cond->A);
}

void tp_creep_law_init(CreepLaw* law, const ContactParams* contact, double F_N)
{
    law->F_N = F_N;
    law->stiffness = tp_contact_stiffness(contact); /* k_c of eq. 2-9 */
    law->speed_floor = contact->creep_speed_floor;
    law->eps_scale = law->stiffness / F_N; /* eq. 2-9: eps = (k_c / F_N) gamma / mu */
    law->force_scale = -2.0 * F_N / TP_PI; /* eq. 2-8, the force on the roller */
    law->slope_scale = -2.0 * law->stiffness / TP_PI;
}

void tp_creep_law_partials(const CreepLaw* law, const PolachCondition* cond, double dv, double V, double* force,
                           double* slope_dv, double* slope_V, double* slope_mu0)
{
    const double floor_ = law->speed_floor;
    const double V_eff = py_max(fabs(V), floor_);
    const double gamma = dv / V_eff;
    const double A = cond->A, mu0 = cond->mu0;
    const double decay = tpm_exp(-cond->B * fabs(dv)); /* slip velocity w = |gamma| V = |dv| */
    const double shape_factor = (1.0 - A) * decay + A; /* mu / mu0, eq. 2-10 */
    const double mu = mu0 * shape_factor;
    const double eps = law->eps_scale * gamma / mu; /* eq. 2-9 */
    const double k_A = cond->k_A, k_S = cond->k_S;
    const double ka_eps = k_A * eps;
    const double ka_eps2 = ka_eps * ka_eps;
    const double ks_eps = k_S * eps;
    const double q = 1.0 + ka_eps2;
    const double h = ka_eps / q + tpm_atan(ks_eps); /* the bracket of eq. 2-8 */
    const double h_slope = k_A * (1.0 - ka_eps2) / (q * q) + k_S / (1.0 + ks_eps * ks_eps);
    *force = law->force_scale * mu * h; /* eq. 2-8 */
    const double dforce_dgamma = law->slope_scale * h_slope;
    const double dforce_dmu = law->force_scale * (h - eps * h_slope);
    const double dmu_ddv = -mu0 * (1.0 - A) * cond->B * decay * copysign(1.0, dv);
    *slope_dv = dforce_dgamma / V_eff + dforce_dmu * dmu_ddv;
    double sV = fabs(V) > floor_ ? -dforce_dgamma * gamma / V_eff : 0.0;
    if (V < 0.0) sV = -sV;
    *slope_V = sV;
    *slope_mu0 = dforce_dmu * shape_factor;
}

/* the bracket of eq. 2-8: k_A eps / (1 + (k_A eps)^2) + arctan(k_S eps) (_shape) */
static double shape(const PolachCondition* cond, double eps)
{
    const double ka_eps = cond->k_A * eps;
    return ka_eps / (1.0 + ka_eps * ka_eps) + tpm_atan(cond->k_S * eps);
}

double tp_polach_force(const PolachCondition* cond, const ContactParams* contact, double F_N, double gamma, double V)
{
    const double mu = tp_traction_coefficient(cond, gamma * V);
    const double eps = tp_contact_stiffness(contact) * gamma / (F_N * mu); /* eq. 2-9 */
    return 2.0 * F_N * mu / TP_PI * shape(cond, eps);                      /* eq. 2-8 */
}

double tp_creep_law_optimum_force(const CreepLaw* law, const PolachCondition* cond, double mu, double gamma_opt)
{
    const double eps = law->stiffness * gamma_opt / (law->F_N * mu); /* eq. 2-9 at gamma_opt */
    return 2.0 * law->F_N * mu / TP_PI * shape(cond, eps);
}

/* TABLE1 of polach.py, mu0 ascending: very_low, low, wet, dry (k_A 1, k_S 0.4: the defaults) */
const PolachCondition TP_TABLE1_BY_MU0[TP_TABLE1_SIZE] = {
    {0.03, 0.40, 0.10, 1.0, 0.4},
    {0.06, 0.40, 0.20, 1.0, 0.4},
    {0.30, 0.40, 0.20, 1.0, 0.4},
    {0.55, 0.40, 0.60, 1.0, 0.4},
};

void tp_friction_interpolation_init(FrictionInterpolation* f, const PolachCondition* by_mu0, int n)
{
    f->n_segments = n - 1;
    f->first = by_mu0[0];
    f->last = by_mu0[n - 1];
    for (int k = 0; k + 1 < n; ++k) {
        const PolachCondition *lo = &by_mu0[k], *hi = &by_mu0[k + 1];
        const double span = hi->mu0 - lo->mu0;
        const double a[4] = {lo->A, lo->B, lo->k_A, lo->k_S}, b[4] = {hi->A, hi->B, hi->k_A, hi->k_S};
        f->upper[k] = hi->mu0;
        f->lower[k] = lo->mu0;
        for (int j = 0; j < 4; ++j) {
            f->values[k][j] = a[j];
            f->slopes[k][j] = (b[j] - a[j]) / span;
        }
    }
    f->has_last = 0;
    f->refused = 0;
}

static PolachCondition held(double mu0, const PolachCondition* end)
{
    const PolachCondition c = {.mu0 = mu0, .A = end->A, .B = end->B, .k_A = end->k_A, .k_S = end->k_S};
    return c;
}

static PolachCondition interpolate(const FrictionInterpolation* f, double mu0)
{
    if (!(mu0 > 0.0 && isfinite(mu0)) || mu0 <= f->first.mu0) return held(mu0, &f->first);
    for (int k = 0; k < f->n_segments; ++k) {
        if (mu0 <= f->upper[k]) {
            const double w = mu0 - f->lower[k];
            const double* v = f->values[k];
            const double* d = f->slopes[k];
            const PolachCondition c = {.mu0 = mu0, .A = v[0] + w * d[0], .B = v[1] + w * d[1],
                                       .k_A = v[2] + w * d[2], .k_S = v[3] + w * d[3]};
            return c;
        }
    }
    return held(mu0, &f->last);
}

PolachCondition tp_friction_interpolation(FrictionInterpolation* f, double mu0)
{
    if (!f->has_last || mu0 != f->last_mu0) {
        f->last_answer = interpolate(f, mu0);
        f->last_mu0 = mu0;
        f->has_last = 1;
        if (!(mu0 > 0.0 && isfinite(mu0)) && !f->refused) {
            f->refused = 1;
            f->refused_condition = f->last_answer;
        }
    }
    return f->last_answer;
}
