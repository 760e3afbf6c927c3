/* The oracle (oracle.py's twin, statement by statement). */
#include "unfused.h" /* first: no fused multiply-add in this file */
#include "oracle.h"

#include <math.h>
#include <string.h>

#include "pyfloat.h"
#include "elementary.h"

#define TP_PI 3.141592653589793

int tp_oracle_params_check(const OracleParams* p, tp_error* err)
{
    char text[40];
    if (!(0 <= p->lag && p->lag <= TP_ORACLE_MAX_LAG))
        return tp_fail(err, "ParameterError", "OracleParams.lag must be an integer from 0 to %d samples, got %d",
                       TP_ORACLE_MAX_LAG, p->lag);
    const char* const names[] = {"saturation_epsilon", "force_share", "creepage_cap", "k_A", "k_S"};
    const double values[] = {p->saturation_epsilon, p->force_share, p->creepage_cap, p->k_A, p->k_S};
    const int ok[] = {p->saturation_epsilon > 0, 0 < p->force_share && p->force_share < 1,
                      0 < p->creepage_cap && p->creepage_cap <= 1, p->k_A > 0, p->k_S > 0};
    const char* const expected[] = {"> 0", "in (0, 1)", "in (0, 1]", "> 0", "> 0"};
    for (int k = 0; k < 5; ++k)
        if (!(isfinite(values[k]) && ok[k]))
            return tp_fail(err, "ParameterError", "OracleParams.%s must be %s, got %s", names[k], expected[k],
                           tp_repr(values[k], text, sizeof text));
    return 0;
}

double tp_creep_shape(double k_A, double k_S, double eps)
{
    const double ka_eps = k_A * eps;
    return ka_eps / (1.0 + ka_eps * ka_eps) + tpm_atan(k_S * eps);
}

void tp_carried_epsilon(double k_A, double k_S, double force_share, double* eps, double* peak)
{
    const double lo = tpm_log(1e-3), hi = tpm_log(1e6);
    double a = lo, b = hi;
    const double golden = (sqrt(5.0) - 1.0) / 2.0;
    for (int k = 0; k < 60; ++k) {
        const double m1 = b - golden * (b - a), m2 = a + golden * (b - a);
        if (tp_creep_shape(k_A, k_S, tpm_exp(m1)) < tp_creep_shape(k_A, k_S, tpm_exp(m2)))
            a = m1;
        else
            b = m2;
    }
    const double peak_at = 0.5 * (a + b);
    *peak = tp_creep_shape(k_A, k_S, tpm_exp(peak_at));
    a = lo;
    b = peak_at;
    for (int k = 0; k < 60; ++k) {
        const double m = 0.5 * (a + b);
        if (tp_creep_shape(k_A, k_S, tpm_exp(m)) < force_share * *peak)
            a = m;
        else
            b = m;
    }
    *eps = tpm_exp(b);
}

void tp_rail_capacity_init(RailCapacity* c, const RigParams* rig, const ContactParams* contact,
                           const OracleParams* params)
{
    c->params = *params;
    c->eps_per_creepage_mu = tp_contact_stiffness(contact) / rig->F_N; /* eq. 2-9 */
    tp_carried_epsilon(params->k_A, params->k_S, params->force_share, &c->eps_carried, &c->peak_shape);
    const double rho = tp_rig_J_eqv(rig) / tp_rig_J_total(rig);
    c->torque_per_force = 2.0 * rig->R_wheel / rig->gear_ratio / (1.0 - rho); /* eq. 4-1 */
    c->force_per_mu = 2.0 * rig->F_N / TP_PI;                                  /* eq. 2-8 */
}

double tp_rail_capacity_epsilon(const RailCapacity* c, double creepage, double mu)
{
    return c->eps_per_creepage_mu * fabs(creepage) / mu;
}

double tp_rail_capacity_creepage(const RailCapacity* c, double mu)
{
    return py_min(c->eps_carried * mu / c->eps_per_creepage_mu, c->params.creepage_cap);
}

double tp_rail_capacity_torque(const RailCapacity* c, double mu)
{
    const double eps = tp_rail_capacity_epsilon(c, tp_rail_capacity_creepage(c, mu), mu);
    const double force = c->force_per_mu * mu * tp_creep_shape(c->params.k_A, c->params.k_S, eps); /* eq. 2-8 */
    return c->torque_per_force * force;
}

double tp_rail_capacity_peak_torque(const RailCapacity* c, double mu)
{
    return c->torque_per_force * c->force_per_mu * mu * c->peak_shape;
}

void tp_oracle_init(Oracle* o, const RigParams* rig, const ContactParams* contact, const OracleParams* params)
{
    memset(o, 0, sizeof *o);
    tp_rail_capacity_init(&o->capacity, rig, contact, params);
    o->lag = params->lag;
    o->memory = INFINITY;
    o->friction = TP_ORACLE_DRY_RAIL;
    for (int k = 0; k < TP_ORACLE_HISTORY; ++k) {
        o->history[k][0] = 0.0;
        o->history[k][1] = 1.0;
    }
}

OracleLimit tp_oracle_sample(Oracle* o, double creepage, double mu, double command)
{
    memmove(o->history[1], o->history[0], sizeof o->history[0] * (TP_ORACLE_HISTORY - 1));
    o->history[0][0] = creepage;
    o->history[0][1] = mu;
    o->count = o->count + 1 < TP_ORACLE_HISTORY ? o->count + 1 : TP_ORACLE_HISTORY;
    const int k = o->lag < o->count - 1 ? o->lag : o->count - 1; /* lag samples ago (at the start, the oldest) */
    const double gamma = o->history[k][0], mu_seen = o->history[k][1];
    const double before = k + 1 < o->count ? o->history[k + 1][0] : gamma;
    const RailCapacity* capacity = &o->capacity;
    if (tp_rail_capacity_epsilon(capacity, gamma, mu_seen) >= capacity->params.saturation_epsilon) {
        /* a command beyond the curve's peak makes the wheel run away at any creepage: cut it */
        o->cutting = o->cutting || fabs(command) > tp_rail_capacity_peak_torque(capacity, mu_seen);
        o->memory = tp_rail_capacity_torque(capacity, mu_seen);
        o->friction = mu_seen;
    }
    if (o->cutting && fabs(gamma) < fabs(before) && fabs(gamma) <= tp_rail_capacity_creepage(capacity, mu_seen))
        o->cutting = 0; /* re-adhering, back at the creepage the rail carries its load at */
    OracleLimit limit = {o->memory, isfinite(o->memory) ? TP_ORACLE_RAIL_LIMIT : TP_ORACLE_NO_LIMIT, gamma};
    if (o->cutting) {
        limit.torque = 0.0;
        limit.reason = TP_ORACLE_CUT;
    }
    return limit;
}
