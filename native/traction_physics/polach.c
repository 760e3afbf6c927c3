#include "polach.h"

#include <math.h>

#define TP_PI 3.141592653589793

static double py_max(double a, double b) { return b > a ? b : a; }

double tp_creepage(double v_roller, double v_wheel, double speed_floor)
{
    const double V = 0.5 * (v_roller + v_wheel); /* eq. 2-11 */
    return (v_roller - v_wheel) / py_max(fabs(V), speed_floor);
}

double tp_traction_coefficient(const PolachCondition* cond, double slip_velocity)
{
    return cond->mu0 * ((1.0 - cond->A) * exp(-cond->B * fabs(slip_velocity)) + cond->A);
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
    const double decay = exp(-cond->B * fabs(dv)); /* slip velocity w = |gamma| V = |dv| */
    const double shape_factor = (1.0 - A) * decay + A; /* mu / mu0, eq. 2-10 */
    const double mu = mu0 * shape_factor;
    const double eps = law->eps_scale * gamma / mu; /* eq. 2-9 */
    const double k_A = cond->k_A, k_S = cond->k_S;
    const double ka_eps = k_A * eps;
    const double ka_eps2 = ka_eps * ka_eps;
    const double ks_eps = k_S * eps;
    const double q = 1.0 + ka_eps2;
    const double h = ka_eps / q + atan(ks_eps); /* the bracket of eq. 2-8 */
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
