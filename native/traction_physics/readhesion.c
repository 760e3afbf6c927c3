#include "unfused.h" /* first: no fused multiply-add in this file */

#include "readhesion.h"

#include <math.h>

#include "pyfloat.h"

#include "optimum.h"
#include "elementary.h"

/* Python's min(a, b) and max(a, b): the first argument unless the second is smaller / larger */

ReadhesionParams tp_readhesion_params_default(void)
{
    const ReadhesionParams p = {10.0, 0.0, 20.0, 0.0, 1e-4};
    return p;
}

int tp_readhesion_params_check(const ReadhesionParams* p, tp_error* err)
{
    char a[40], b[40];
    if (!(p->reference_speed > 0))
        return tp_fail(err, "ParameterError", "ReadhesionParams.reference_speed must be > 0 m/s, got %s",
                       tp_repr(p->reference_speed, a, sizeof a));
    if (!(isfinite(p->torque_rate) && p->torque_rate >= 0))
        return tp_fail(err, "ParameterError", "ReadhesionParams.torque_rate must be >= 0 N.m/s (0: no ramp), got %s",
                       tp_repr(p->torque_rate, a, sizeof a));
    if (!(p->torque_kp >= 0 && p->torque_ki >= 0))
        return tp_fail(err, "ParameterError", "ReadhesionParams.torque_kp and torque_ki must be >= 0, got %s, %s",
                       tp_repr(p->torque_kp, a, sizeof a), tp_repr(p->torque_ki, b, sizeof b));
    if (!(p->sample_time > 0))
        return tp_fail(err, "ParameterError", "ReadhesionParams.sample_time must be > 0 s, got %s",
                       tp_repr(p->sample_time, a, sizeof a));
    return 0;
}

int tp_torque_limit_init(TorqueLimit* t, const RigParams* rig, const ContactParams* contact,
                         const ReadhesionParams* params, tp_error* err)
{
    if (tp_readhesion_params_check(params, err)) return -1;
    tp_friction_interpolation_init(&t->friction, TP_TABLE1_BY_MU0, TP_TABLE1_SIZE);
    tp_creep_law_init(&t->law, contact, rig->F_N);
    /* (mu0, gamma_opt) of each condition, sorted by mu0: Table 1 is kept in that order */
    for (int k = 0; k < TP_TABLE1_SIZE; ++k) {
        double F_max;
        t->mu0_points[k] = TP_TABLE1_BY_MU0[k].mu0;
        if (tp_optimum_creepage(&TP_TABLE1_BY_MU0[k], contact, rig->F_N, params->reference_speed, 1.0,
                                &t->gamma_points[k], &F_max, err))
            return -1;
    }
    for (int k = 0; k + 1 < TP_TABLE1_SIZE; ++k) {
        const double x0 = t->mu0_points[k], y0 = t->gamma_points[k];
        const double x1 = t->mu0_points[k + 1], y1 = t->gamma_points[k + 1];
        t->upper[k] = x1, t->lower[k] = x0, t->gamma[k] = y0, t->slope[k] = (y1 - y0) / (x1 - x0);
    }
    const RigParams* r = rig;
    t->torque_per_force = 2.0 * (r->R_wheel / r->gear_ratio + tp_rig_J_eqv(r) * r->gear_ratio * tpm_square(r->R_roller) /
                                                                  (r->R_wheel * r->J_roller)); /* eq. 4-1 */
    return 0;
}

double tp_torque_limit_gamma_opt(const TorqueLimit* t, double mu0)
{
    if (mu0 <= t->mu0_points[0]) return t->gamma_points[0];
    for (int k = 0; k + 1 < TP_TABLE1_SIZE; ++k)
        if (mu0 <= t->upper[k]) return t->gamma[k] + t->slope[k] * (mu0 - t->lower[k]);
    return t->gamma_points[TP_TABLE1_SIZE - 1];
}

/* Beyond the optimum creepage the limit is also held at the torque the estimated creep force
 * carries (eq. 4-1 with |F| for F_opt): a wheel that slips further than gamma_opt gets no more
 * torque than the rail is giving, whatever mu0 the estimator has learnt so far. */
int tp_torque_limit_limit(TorqueLimit* t, double mu, double mu0, double creepage, double creep_force,
                          double* T_limit, double* F_opt, double* gamma_opt, tp_error* err)
{
    const double g = tp_torque_limit_gamma_opt(t, mu0);
    const PolachCondition cond = tp_friction_interpolation(&t->friction, mu0);
    if (!(mu0 > 0.0 && isfinite(mu0)) && tp_polach_condition_check(&cond, err)) return -1;
    double F = tp_creep_law_optimum_force(&t->law, &cond, mu, g); /* eq. 4-2 */
    if (fabs(creepage) > g) F = py_min(F, fabs(creep_force));
    *T_limit = t->torque_per_force * F; /* eq. 4-1 */
    *F_opt = F;
    *gamma_opt = g;
    return 0;
}

void tp_torque_trim_init(TorqueTrim* t, const ReadhesionParams* params)
{
    t->params = *params;
    t->integ = 0.0;
    t->last = 0.0;
}

double tp_torque_trim_sample(TorqueTrim* t, double command, double estimated, double limit)
{
    const ReadhesionParams* p = &t->params;
    const double error = command - estimated;
    const double unlimited = command + p->torque_kp * error + t->integ;
    double limited = py_max(-limit, py_min(limit, unlimited));
    if (limited == unlimited) t->integ += p->torque_ki * p->sample_time * error; /* integrate only inside the limit (anti-windup) */
    const double rise = p->torque_rate * p->sample_time;
    if (rise != 0.0 && fabs(limited) > fabs(t->last) + rise) /* a larger magnitude, at most one ramp step */
        limited = limited * t->last >= 0 ? copysign(fabs(t->last) + rise, limited) : copysign(rise, limited);
    t->last = limited;
    return limited;
}
