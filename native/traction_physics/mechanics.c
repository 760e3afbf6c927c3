#include "unfused.h" /* first: no fused multiply-add in this file */

#include "mechanics.h"

#include <math.h>

#include "pyfloat.h"

#define TP_PI 3.141592653589793


RigOutputs tp_rig_outputs(const RigParams* rig, const ContactParams* contact, const PolachCondition* cond,
                          double omega_motor, double omega_roller, double force)
{
    RigOutputs r;
    r.omega_motor = omega_motor;
    r.omega_roller = omega_roller;
    r.omega_wheel = omega_motor / rig->gear_ratio; /* eq. 2-2 */
    r.v_wheel = rig->R_wheel * r.omega_wheel;
    r.v_roller = rig->R_roller * omega_roller;
    r.V = 0.5 * (r.v_roller + r.v_wheel); /* eq. 2-11 */
    r.creepage = tp_creepage(r.v_roller, r.v_wheel, contact->creep_speed_floor); /* eq. 2-12 */
    r.creep_force = force;
    r.mu = tp_traction_coefficient(cond, r.v_roller - r.v_wheel); /* eq. 2-10 */
    r.adhesion = force / rig->F_N;
    return r;
}

void tp_rig_integrator_init(RigIntegrator* integ, const RigParams* rig, const ContactParams* contact,
                            const LoadParams* load)
{
    integ->rig = *rig;
    integ->contact = *contact;
    integ->load = *load;
    integ->loaded = tp_load_is_loaded(load);
    integ->newton_tol = 1e-12;
    integ->max_iterations = 50;
    tp_creep_law_init(&integ->law, contact, rig->F_N);
    integ->has_last = 0;
    integ->M_w = tp_rig_M_wheel(rig);
    integ->M_r = tp_rig_M_roller(rig) + load->vehicle_mass; /* the vehicle at the roller surface */
    integ->M = integ->M_w + integ->M_r;
    integ->c = 2.0 * (1.0 / integ->M_r + 1.0 / integ->M_w); /* d(dv)/dt per unit F */
    integ->dV_ddv = (integ->M_w - integ->M_r) / (2.0 * integ->M);
    integ->wheel_speed_per_omega = rig->R_wheel / rig->gear_ratio;
    integ->force_per_torque = rig->gear_ratio / rig->R_wheel;
}

ContactState tp_rig_contact_state(const RigIntegrator* integ, const PolachCondition* cond, double omega_motor,
                                  double omega_roller)
{
    const double v_w = integ->wheel_speed_per_omega * omega_motor;
    const double v_r = integ->rig.R_roller * omega_roller;
    ContactState s;
    double unused;
    s.dv = v_r - v_w;
    s.V = 0.5 * (v_r + v_w); /* eq. 2-11 */
    tp_creep_law_partials(&integ->law, cond, s.dv, s.V, &s.F, &s.slope_dv, &s.slope_V, &unused);
    return s;
}

/* Solve x = base + gh (c F(x, V(x)) - forcing) for the creep velocity x: Newton,
 * bisection where a step leaves the bracket |F| < (1 + 1/pi) mu0 F_N; the first
 * guess the root with F linearised at near. */
static int solve_stage(RigIntegrator* integ, const PolachCondition* cond, double base, double P, double gh,
                       double forcing, double time, const ContactState* near, double* result, tp_error* err)
{
    const double F_N = integ->rig.F_N;
    const double bound = gh * integ->c * (1.0 + 1.0 / TP_PI) * cond->mu0 * F_N * 1.0001;
    double lo = base - gh * forcing - bound;
    double hi = base - gh * forcing + bound;
    const double P_over_M = P / integ->M;
    double x = base;
    if (near) {
        const double gain = gh * integ->c;
        const double dg = 1.0 - gain * (near->slope_dv + near->slope_V * integ->dV_ddv);
        if (dg > 0.0)
            x = (base - gh * forcing +
                 gain * (near->F - near->slope_dv * near->dv + near->slope_V * (P_over_M - near->V))) / dg;
    }
    x = py_min(py_max(x, lo), hi);
    for (int iteration = 0; iteration < integ->max_iterations; ++iteration) {
        const double V = P_over_M + x * integ->dV_ddv;
        double F, slope_dv, slope_V, unused;
        tp_creep_law_partials(&integ->law, cond, x, V, &F, &slope_dv, &slope_V, &unused);
        const double g = x - base - gh * (integ->c * F - forcing);
        if (g > 0.0) hi = x;
        else lo = x;
        const double dg = 1.0 - gh * integ->c * (slope_dv + slope_V * integ->dV_ddv);
        double x_new = dg > 0.0 ? x - g / dg : 0.5 * (lo + hi);
        if (!(lo <= x_new && x_new <= hi)) x_new = 0.5 * (lo + hi);
        if (fabs(x_new - x) <= integ->newton_tol * (1.0 + fabs(P_over_M))) {
            ContactState last = {x, V, F, slope_dv, slope_V};
            integ->last = last;
            integ->has_last = 1;
            *result = x_new;
            return 0;
        }
        x = x_new;
    }
    char t[40], a[40], b[40], c[40];
    tp_format_g(time, 9, t, sizeof t);
    return tp_fail(err, "SolverError", "rig creep velocity Newton solve did not converge at t=%s s "
                   "(dv=%s m/s, bracket [%s, %s])", t, tp_repr(x, a, sizeof a), tp_repr(lo, b, sizeof b),
                   tp_repr(hi, c, sizeof c));
}

#define GAMMA_SDIRK (1.0 - 1.0 / sqrt(2.0)) /* Alexander's SDIRK2 diagonal, 1 - 1/sqrt(2) */

int tp_rig_step(RigIntegrator* integ, const PolachCondition* cond, double T_e, double* omega_motor,
                double* omega_roller, double h, double time, double T_rate, double T_curvature,
                const ContactState* near, tp_error* err)
{
    const double v_w = integ->wheel_speed_per_omega * *omega_motor;
    const double v_r = integ->rig.R_roller * *omega_roller;
    const double P0 = integ->M_w * v_w + integ->M_r * v_r;
    const double dv0 = v_r - v_w;
    const double k_T = integ->force_per_torque; /* dP/dt = (i / R_wheel) T_e - F_res */
    /* the running resistance, held at its value at the step's start (it changes over hundreds
     * of seconds, a step lasts microseconds: docs/physics.md) */
    const double F_res = integ->loaded ? tp_load_resistance(&integ->load, v_r) : 0.0;
    const double roller_decel = F_res / integ->M_r;
    const double gamma = GAMMA_SDIRK;
    const double gh = gamma * h;
#define IMPULSE(s) (k_T * (s) * (T_e + (s) * (0.5 * T_rate + (s) * T_curvature / 3.0)) - F_res * (s))
#define FORCING(s) (k_T * (T_e + (s) * (T_rate + (s) * T_curvature)) / integ->M_w + roller_decel)
    /* stage 1 at t + gamma h */
    double dv1, dv2;
    if (solve_stage(integ, cond, dv0, P0 + IMPULSE(gh), gh, FORCING(gh), time, near, &dv1, err)) return -1;
    const double k1 = (dv1 - dv0) / gh;
    /* stage 2 at t + h (stiffly accurate: the stage value is the result) */
    const double base = dv0 + (1.0 - gamma) * h * k1;
    const double P1 = P0 + IMPULSE(h);
    const ContactState last = integ->last;
    if (solve_stage(integ, cond, base, P1, gh, FORCING(h), time, &last, &dv2, err)) return -1;
#undef IMPULSE
#undef FORCING
    const double v_w1 = (P1 - integ->M_r * dv2) / integ->M;
    const double v_r1 = v_w1 + dv2;
    *omega_motor = v_w1 / integ->wheel_speed_per_omega;
    *omega_roller = v_r1 / integ->rig.R_roller;
    return 0;
}
