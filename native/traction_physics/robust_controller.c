#include "unfused.h" /* first: no fused multiply-add in this file */

#include "robust_controller.h"

#include <math.h>

#include "pyfloat.h"

int tp_robust_controller_init(RobustController* c, const MachineParams* machine, const RigParams* rig,
                              const ContactParams* contact, const SpeedLoopParams* speed,
                              const SlipObserverTuning* tuning, const AdhesionLimitParams* limit,
                              const RigidBodyTuning* rigid, tp_error* err)
{
    if (tp_machine_check(machine, err) || tp_rig_check(rig, err) || tp_contact_check(contact, err) ||
        tp_slip_observer_tuning_check(tuning, err) || tp_adhesion_limit_params_check(limit, err))
        return -1;
    RigidBodyTuning rigid_tuning = tp_rigid_body_tuning_default();
    if (rigid) rigid_tuning = *rigid;
    else rigid_tuning.speed_variance = tuning->r_speed;
    if (tp_rigid_body_tuning_check(&rigid_tuning, err)) return -1;
    tp_speed_controller_init(&c->speed, speed);
    tp_flux_observer_init(&c->flux, machine);
    tp_torque_scale_init(&c->scale);
    tp_rigid_body_init(&c->rigid, tp_rig_J_total(rig), &rigid_tuning);
    if (tp_slip_observer_init(&c->observer, rig, contact, speed->sample_time, tuning, err)) return -1;
    tp_adhesion_limit_init(&c->limiter, rig, contact, limit, speed->sample_time);
    c->T_max = speed->T_max;
    c->h = speed->sample_time;
    c->started = 0;
    c->waited = 0.0;
    c->limited = 0;
    c->last_omega = 0.0;
    return 0;
}

static void start(RobustController* c, double i_alpha, double i_beta, double omega_motor)
{
    tp_flux_observer_start(&c->flux, i_alpha, i_beta);
    tp_rigid_body_start(&c->rigid, tp_flux_observer_torque(&c->flux, i_alpha, i_beta));
    tp_slip_observer_reset(&c->observer, omega_motor);
    c->last_omega = omega_motor;
    c->started = 1;
    c->waited = 0.0;
}

/* the limit as it stands, reported as not limiting (_unlimited(limit)) */
static Limit unlimited(Limit limit)
{
    limit.reason = TP_NO_LIMIT;
    return limit;
}

Decision tp_robust_controller_sample(RobustController* c, double omega_ref, double omega_motor, double i_alpha,
                                     double i_beta, double u_alpha, double u_beta, int fresh, int enabled)
{
    return tp_robust_controller_sample_with_reference(c, omega_ref, omega_motor, i_alpha, i_beta, u_alpha, u_beta,
                                                      fresh, enabled, NULL);
}

Decision tp_robust_controller_sample_with_reference(RobustController* c, double omega_ref, double omega_motor,
                                                    double i_alpha, double i_beta, double u_alpha, double u_beta,
                                                    int fresh, int enabled, const double* reference)
{
    SlipObserver* o = &c->observer;
    c->waited += c->h;
    if (!c->started) {
        start(c, i_alpha, i_beta, omega_motor);
    } else if (fresh) {
        tp_flux_observer_step(&c->flux, i_alpha, i_beta, omega_motor, c->waited);
        const double torque = tp_flux_observer_torque(&c->flux, i_alpha, i_beta) / c->scale.value;
        const double interval_torque =
            tp_flux_observer_interval_torque(&c->flux, u_alpha, u_beta, c->last_omega, c->waited) / c->scale.value;
        c->last_omega = omega_motor;
        const double gain = tp_rigid_body_gain(&c->rigid, torque, c->waited, interval_torque);
        o->J = tp_rigid_body_J(&c->rigid);
        double gain_variance = tp_rigid_body_gain_variance(&c->rigid);
        if (reference) { /* the momentum speed is measured: it may follow an inertia the model has wrong,
                          * learnt or not */
            const double spread = c->rigid.tuning.inertia_sigma * gain;
            gain_variance = py_max(gain_variance, spread * spread);
        }
        tp_slip_observer_predict(o, gain, c->waited, gain_variance, torque); /* eq. 3-5, 3-6 */
        tp_slip_observer_update(o, omega_motor); /* eq. 3-7 to 3-9 */
        if (reference) tp_slip_observer_update_reference(o, reference[0], reference[1]);
        const int settled = fabs(tp_slip_observer_estimates(o).creepage) < TP_SETTLED_CREEPAGE && !o->refitted;
        tp_rigid_body_observe(&c->rigid, omega_motor, settled, c->waited);
        c->waited = 0.0;
    }
    Decision d;
    const double torque = tp_flux_observer_torque(&c->flux, i_alpha, i_beta) / c->scale.value;
    const SlipEstimates est = tp_slip_observer_estimates(o);
    const double slip = o->x[TP_SLIP_S];
    const int saturated = est.epsilon >= o->tuning.saturation_eps || o->refitted;
    const Limit limit = tp_adhesion_limit_limit(&c->limiter, est.creepage, slip, est.V, est.mu0, saturated,
                                                c->limited, est.omega_motor, est.inertia, torque, c->T_max);
    d.torque = torque;
    d.estimates = est;
    if (!enabled) { /* plain field-oriented control: the estimates run, nothing limits */
        d.command = tp_speed_controller_sample(&c->speed, omega_ref, omega_motor, c->T_max, c->T_max);
        d.limit = unlimited(limit);
        d.limit.positive = d.limit.negative = c->T_max;
        d.limited = 0;
        return d;
    }
    const double command = tp_speed_controller_sample(&c->speed, omega_ref, omega_motor, limit.negative,
                                                      limit.positive);
    c->limited = command != c->speed.unlimited;
    if (fresh) { /* the learnt inertia is in the scale's torque units: it moves with it */
        /* held at the adhesion limit only: at the drive's own limit the machine may give less
         * than the command (its voltage at speed), which is not a scale */
        const int held = c->limited && limit.reason == TP_ADHESION_LIMIT;
        tp_rigid_body_rescale(&c->rigid, tp_torque_scale_observe(&c->scale, torque * c->scale.value, command, held));
    }
    d.command = command;
    d.limit = c->limited ? limit : unlimited(limit);
    d.limited = c->limited;
    return d;
}

double tp_robust_controller_initial_target(RobustController* c, double V, double mu0)
{
    double gamma, F_opt;
    tp_adhesion_limit_target(&c->limiter, V, mu0, &gamma, &F_opt);
    return gamma;
}

void tp_robust_controller_get_state(const RobustController* c, double* values)
{
    values[0] = c->speed.integ;
    values[1] = (double)c->started;
    values[2] = c->waited;
    values[3] = (double)c->limited;
    values[4] = isfinite(c->limiter.memory) ? c->limiter.memory : -1.0; /* -1: no memory */
    values[5] = c->last_omega;
    values[6] = c->scale.value;
    tp_flux_observer_get_state(&c->flux, values + 7);
    tp_rigid_body_get_state(&c->rigid, values + 11);
    tp_slip_observer_get_state(&c->observer, values + 11 + TP_RIGID_BODY_STATE_SIZE);
}

int tp_robust_controller_is_finite(const RobustController* c)
{
    double flux[4];
    tp_flux_observer_get_state(&c->flux, flux);
    const double flux_sum = flux[0] + flux[1] + flux[2] + flux[3];
    return isfinite(c->speed.integ + c->waited + flux_sum) && tp_slip_observer_is_finite(&c->observer);
}
