#include "unfused.h" /* first: no fused multiply-add in this file */

#include "adhesion_limit.h"

#include <math.h>

#include "pyfloat.h"
#include "elementary.h"


AdhesionLimitParams tp_adhesion_limit_params_default(void)
{
    const AdhesionLimitParams p = {0.97, 0.03, 2.0, 0.5, 3.0};
    return p;
}

int tp_adhesion_limit_params_check(const AdhesionLimitParams* p, tp_error* err)
{
    static const char* const shares[] = {"force_share", "creepage_cap", "probe_share"};
    const double share_values[] = {p->force_share, p->creepage_cap, p->probe_share};
    char text[40];
    for (int k = 0; k < 3; ++k) {
        const double value = share_values[k];
        if (!(0.0 < value && value <= 1.0) || (k == 0 && value == 1.0))
            return tp_fail(err, "ParameterError", "AdhesionLimitParams.%s must be in (0, 1), got %s", shares[k],
                           tp_repr(value, text, sizeof text));
    }
    static const char* const growths[] = {"response_samples", "probe_growth"};
    const double growth_values[] = {p->response_samples, p->probe_growth};
    for (int k = 0; k < 2; ++k)
        if (!(isfinite(growth_values[k]) && growth_values[k] >= 1))
            return tp_fail(err, "ParameterError", "AdhesionLimitParams.%s must be >= 1, got %s", growths[k],
                           tp_repr(growth_values[k], text, sizeof text));
    return 0;
}

void tp_adhesion_limit_init(AdhesionLimit* a, const RigParams* rig, const ContactParams* contact,
                            const AdhesionLimitParams* params, double h)
{
    a->rig = *rig;
    a->contact = *contact;
    a->params = *params;
    a->h = h;
    tp_friction_interpolation_init(&a->friction, TP_TABLE1_BY_MU0, TP_TABLE1_SIZE);
    a->rho = tp_rig_J_eqv(rig) / tp_rig_J_total(rig);
    a->torque_per_force = 2.0 * rig->R_wheel / rig->gear_ratio / (1.0 - a->rho); /* eq. 4-1 */
    a->bin = tpm_log(1.02);
    a->has_cache = 0;
    a->cache_V_bin = a->cache_mu0_bin = a->cache_gamma = 0.0;
    a->memory = INFINITY;
}

/* the creep force at log gamma, at V and the condition (_target_creepage's force) */
static double force_at(const AdhesionLimit* a, const PolachCondition* cond, double V, double log_gamma)
{
    return tp_polach_force(cond, &a->contact, a->rig.F_N, tpm_exp(log_gamma), V); /* eq. 2-8 to 2-10 */
}

/* The smallest creepage with force_share of the peak force, at most creepage_cap: golden section
 * for the peak (the curve is unimodal in log gamma), then bisection on the rising side. Fixed
 * iteration counts: 40 + 40 (about 125 force evaluations). */
static double target_creepage(AdhesionLimit* a, double V, double mu0)
{
    const PolachCondition cond = tp_friction_interpolation(&a->friction, mu0);
    const double lo = tpm_log(1e-5), hi = 0.0; /* gamma in (1e-5, 1] */
    double x = lo, y = hi;
    const double golden = (sqrt(5.0) - 1.0) / 2.0;
    for (int k = 0; k < 40; ++k) {
        const double m1 = y - golden * (y - x), m2 = x + golden * (y - x);
        if (force_at(a, &cond, V, m1) < force_at(a, &cond, V, m2)) x = m1;
        else y = m2;
    }
    const double peak_at = 0.5 * (x + y);
    const double wanted = a->params.force_share * force_at(a, &cond, V, peak_at);
    x = lo;
    y = peak_at;
    for (int k = 0; k < 40; ++k) {
        const double m = 0.5 * (x + y);
        if (force_at(a, &cond, V, m) < wanted) x = m;
        else y = m;
    }
    return py_min(tpm_exp(y), a->params.creepage_cap);
}

void tp_adhesion_limit_target(AdhesionLimit* a, double V, double mu0, double* gamma, double* F_opt)
{
    V = py_max(fabs(V), a->contact.creep_speed_floor);
    /* Python's round(): half to even, as rint in the default rounding mode */
    const double V_bin = rint(tpm_log(V) / a->bin), mu0_bin = rint(tpm_log(mu0) / a->bin);
    if (!a->has_cache || V_bin != a->cache_V_bin || mu0_bin != a->cache_mu0_bin) {
        a->cache_gamma = target_creepage(a, tpm_exp(V_bin * a->bin), tpm_exp(mu0_bin * a->bin));
        a->cache_V_bin = V_bin;
        a->cache_mu0_bin = mu0_bin;
        a->has_cache = 1;
    }
    *gamma = a->cache_gamma;
    const PolachCondition cond = tp_friction_interpolation(&a->friction, mu0);
    *F_opt = tp_polach_force(&cond, &a->contact, a->rig.F_N, *gamma, V); /* eq. 4-2 */
}

static void remember(AdhesionLimit* a, double T_adh, int saturated, int probing, double T_max)
{
    if (saturated) a->memory = T_adh;
    else if (probing) a->memory *= a->params.probe_growth;
    if (a->memory >= T_max) a->memory = INFINITY;
}

Limit tp_adhesion_limit_limit(AdhesionLimit* a, double creepage, double slip, double V, double mu0, int saturated,
                              int limited, double omega_motor, double inertia, double torque, double T_max)
{
    const AdhesionLimitParams* p = &a->params;
    double gamma_target, F_opt;
    tp_adhesion_limit_target(a, V, mu0, &gamma_target, &F_opt);
    const double T_adh = a->torque_per_force * F_opt; /* eq. 4-1 with eq. 4-2 */
    const int probing = limited && fabs(torque) >= 0.9 * a->memory && fabs(creepage) < p->probe_share * gamma_target;
    remember(a, T_adh, saturated, probing, T_max);
    Limit out;
    out.positive = out.negative = py_min(a->memory, T_max);
    out.reason = a->memory < T_max ? TP_ADHESION_LIMIT : TP_DRIVE_LIMIT;
    const double scale = a->rho * inertia * py_max(fabs(omega_motor), 1e-3); /* rho J omega: torque per creepage rate */
    const double driving = slip > 0.0 ? torque : -torque;
    /* gamma_ahead - gamma*: the creepage one sample ahead at the torque the motor gives now */
    const double excess = fabs(creepage) + py_max(driving - T_adh, 0.0) * a->h / scale - gamma_target;
    if (excess > 0.0) {
        const double cut = scale / (p->response_samples * a->h) * excess; /* K (gamma_ahead - gamma*) */
        if (slip > 0.0) out.positive = py_max(out.positive - cut, 0.0);
        else out.negative = py_max(out.negative - cut, 0.0);
        out.reason = TP_CREEPAGE_FEEDBACK;
    }
    out.creepage_target = gamma_target;
    out.adhesion_torque = T_adh;
    return out;
}
