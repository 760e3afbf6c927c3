/* Re-adhesion controller FMU (ReadhesionController.py's twin): speed loop, extended
 * Kalman filter and re-adhesion limiter (Zhao & Liang, Fig. 8 and 9; section 3.1 and 4.1).
 *
 * It takes what a drive measures: the phase currents and voltages (Clarke-transformed
 * here) and the motor speed, and the speed command; it gives the torque command
 * T_e_ref. Every sample_time (its own clock) it reads the measurements through an
 * optional sensor model (seeded Gaussian noise, then quantisation; the generator is
 * CPython's, random.c, so both builds draw the same noise), then by method:
 *
 * - robust (1, the default, robust_controller.c): the flux by the current model, the
 *   slip by the momentum-coordinate EKF, the limit of eq. 4-1, 4-2 at a creepage
 *   target read off the creep curve with a creepage feedback past it; with
 *   speed_reference, the measured roller speed omega_roller (through the speed sensor's
 *   model, drawn after the motor speed's noise) is the EKF's second measurement;
 * - paper (0): the published algorithm: the EKF of section 3.1 (estimator.c), the limit
 *   of eq. 4-1, 4-2 at the 10 m/s optimum creepage (readhesion.c), the speed PI with
 *   that limit and the torque PI of Fig. 9.
 *
 * Written as drive code: no allocation after instantiation (the shell allocates the
 * instance once), fixed-size state, no global state, bounded work per sample. */
#include "traction_physics/unfused.h" /* first: no fused multiply-add in this file */
#include <math.h>
#include <string.h>

#include "ReadhesionController_variables.h"
#include "fmu_shell.h"
#include "traction_physics/clarke.h"
#include "traction_physics/estimator.h"
#include "traction_physics/pyfloat.h"
#include "traction_physics/random.h"
#include "traction_physics/readhesion.h"
#include "traction_physics/robust_controller.h"
#include "traction_physics/speed_control.h"

#define V(name) (inst->v[VR_##name])
#define PAPER 0
#define ROBUST 1
#define N_INPUTS 7 /* omega_motor, i_a, i_b, i_c, u_a, u_b, u_c: a repeat of them is no measurement */

typedef struct {
    int method, enabled, sensor_model, started_filter, has_last_inputs;
    int speed_reference; /* omega_roller read as the robust EKF's second measurement */
    double sample_time, T_max, L_m;
    double clock_start; /* SampleClock: instants t0 + k T_s, k counted */
    long long next_index;
    double last_inputs[N_INPUTS];
    double noise_current, noise_voltage, noise_speed, quantum_current, quantum_speed;
    double r_speed; /* the speed measurement's variance, the speed reference's too */
    RandomGenerator rng;
    SpeedController speed;
    ExtendedKalmanFilter ekf;
    TorqueLimit limit;
    TorqueTrim trim;
    RobustController robust;
} ControllerData;

static const char* const INTERNAL_NAMES[] = {"speed_integrator", "torque_integrator", "torque_last", "sample_index",
                                             "started", "ekf", "robust"};

/* ---- set-up ------------------------------------------------------------------------ */
static int check_sensor_model(tp_instance* inst, tp_error* err)
{
    static const char* const names[] = {"noise_current", "noise_voltage", "noise_speed", "quantum_current",
                                        "quantum_speed"};
    const double values[] = {V(noise_current), V(noise_voltage), V(noise_speed), V(quantum_current),
                             V(quantum_speed)};
    char text[40];
    for (int k = 0; k < 5; ++k)
        if (!(isfinite(values[k]) && values[k] >= 0))
            return tp_fail(err, "ParameterError", "parameter %s must be >= 0, got %s", names[k],
                           tp_repr(values[k], text, sizeof text));
    return 0;
}

/* The estimates' values before the first sample: the friction prior, no slip (_initial_outputs). */
static void initial_outputs(tp_instance* inst, const RigParams* rig)
{
    ControllerData* c = inst->data;
    V(inertia_est) = tp_rig_J_total(rig);
    V(mu0_est) = V(mu0_start);
    V(mu0_std) = c->robust.observer.tuning.mu0_std;
    V(omega_roller_est) = V(omega_motor) * rig->R_wheel / (rig->gear_ratio * rig->R_roller);
    const double surface_speed = V(omega_motor) * rig->R_wheel / rig->gear_ratio;
    if (c->method == ROBUST) {
        double gamma, F_opt;
        tp_adhesion_limit_target(&c->robust.limiter, surface_speed, V(mu0_start), &gamma, &F_opt);
        V(creepage_opt) = gamma;
    } else {
        V(creepage_opt) = tp_torque_limit_gamma_opt(&c->limit, V(mu0_start));
    }
}

static int start(tp_instance* inst, tp_error* err)
{
    ControllerData* c = inst->data;
    const int method = (int)V(method);
    if (method != PAPER && method != ROBUST)
        return tp_fail(err, "ParameterError", "parameter method must be %d (paper) or %d (robust), got %d", PAPER,
                       ROBUST, method);
    const double h = V(sample_time);
    const ReadhesionParams readhesion = {.reference_speed = V(reference_speed), .torque_kp = V(torque_kp),
                                         .torque_ki = V(torque_ki), .torque_rate = V(torque_rate), .sample_time = h};
    const MachineParams machine = {.L_m = V(model_L_m), .L_s = V(model_L_s), .L_r = V(model_L_r),
                                   .R_s = V(model_R_s), .R_r = V(model_R_r),
                                   .pole_pairs = (int)V(model_pole_pairs)};
    const RigParams rig = {.R_wheel = V(model_R_wheel), .R_roller = V(model_R_roller),
                           .gear_ratio = V(model_gear_ratio), .J_motor = V(model_J_motor),
                           .J_wheel = V(model_J_wheel), .J_roller = V(model_J_roller), .F_N = V(model_F_N)};
    const ContactParams contact = {.G = V(model_G), .a = V(model_a), .b = V(model_b), .C11 = V(model_C11),
                                   .creep_speed_floor = TP_CREEP_SPEED_FLOOR}; /* the physics' default floor */
    if (tp_readhesion_params_check(&readhesion, err) || tp_machine_check(&machine, err) ||
        tp_rig_check(&rig, err) || tp_contact_check(&contact, err))
        return -1;
    SpeedLoopParams speed;
    if (tp_speed_loop(h, V(T_max), tp_rig_J_total(&rig), V(speed_bandwidth), V(K_p), V(K_i), &speed, err) ||
        check_sensor_model(inst, err))
        return -1;
    const double noise_i = V(noise_current), noise_w = V(noise_speed);
    const double r_current = V(r_current) != 0.0 ? V(r_current)
                                                 : py_max(noise_i * noise_i + V(quantum_current) *
                                                              V(quantum_current) / 12, 1e-2);
    const double r_speed = V(r_speed) != 0.0 ? V(r_speed)
                                             : py_max(noise_w * noise_w + V(quantum_speed) *
                                                          V(quantum_speed) / 12, 1e-6);
    EkfTuning tuning = tp_ekf_tuning_default();
    const double q[TP_EKF_N] = {V(q_current), V(q_current), V(q_flux), V(q_flux), V(q_speed), V(q_roller),
                                V(q_force),   V(q_mu0)};
    memcpy(tuning.q, q, sizeof q);
    tuning.r[0] = tuning.r[1] = r_current;
    tuning.r[2] = r_speed;
    tuning.r_creep_law = V(r_creep_law);
    tuning.saturation_gate = V(saturation_gate);
    tuning.gate_sigmas = V(gate_sigmas);
    tuning.mu0_start = V(mu0_start);
    if (tp_ekf_tuning_check(&tuning, err)) return -1;
    tp_speed_controller_init(&c->speed, &speed);
    if (tp_ekf_init(&c->ekf, &machine, &rig, &contact, &tuning, err) ||
        tp_torque_limit_init(&c->limit, &rig, &contact, &readhesion, err))
        return -1;
    tp_torque_trim_init(&c->trim, &readhesion);
    c->method = method;
    c->enabled = V(readhesion_enabled) != 0.0;
    c->speed_reference = V(speed_reference) != 0.0;
    c->r_speed = r_speed; /* the speed reference's too: the same kind of sensor */
    c->sample_time = h;
    c->T_max = speed.T_max;
    c->L_m = machine.L_m;
    c->clock_start = inst->core->start_time;
    c->next_index = 0;
    tp_random_seed(&c->rng, (long long)V(noise_seed));
    c->noise_current = V(noise_current);
    c->noise_voltage = V(noise_voltage);
    c->noise_speed = V(noise_speed);
    c->quantum_current = V(quantum_current);
    c->quantum_speed = V(quantum_speed);
    c->sensor_model = c->noise_current != 0.0 || c->noise_voltage != 0.0 || c->noise_speed != 0.0 ||
                      c->quantum_current != 0.0 || c->quantum_speed != 0.0; /* else ideal sensors */
    c->started_filter = 0;
    V(T_e_limit) = speed.T_max;
    const double q_momentum = V(q_momentum) != 0.0 ? V(q_momentum) : py_max(noise_i * noise_i * 1e-4, 1e-8);
    SlipObserverTuning observer = tp_slip_observer_tuning_default();
    observer.q_slip = V(q_slip);
    observer.mu0_relax_time = V(mu0_relax_time);
    observer.q_momentum = q_momentum;
    observer.r_speed = r_speed;
    observer.mu0_start = V(mu0_start);
    AdhesionLimitParams limit = tp_adhesion_limit_params_default();
    limit.force_share = V(force_share);
    limit.creepage_cap = V(creepage_cap);
    limit.response_samples = V(response_samples);
    if (tp_slip_observer_tuning_check(&observer, err) || tp_adhesion_limit_params_check(&limit, err) ||
        tp_robust_controller_init(&c->robust, &machine, &rig, &contact, &speed, &observer, &limit, NULL, err))
        return -1;
    c->has_last_inputs = 0;
    initial_outputs(inst, &rig);
    return 0;
}

/* ---- one sample ---------------------------------------------------------------------- */
static double measure(ControllerData* c, double value, double noise, double quantum)
{
    if (noise != 0.0) value += tp_random_gauss(&c->rng, 0.0, noise);
    if (quantum != 0.0) value = quantum * nearbyint(value / quantum); /* round(): half to even */
    return value;
}

static void sample_robust(tp_instance* inst, double omega, double i_alpha, double i_beta, double u_alpha,
                          double u_beta, int fresh, const double* reference)
{
    ControllerData* c = inst->data;
    const Decision d = tp_robust_controller_sample_with_reference(&c->robust, V(omega_ref), omega, i_alpha, i_beta,
                                                                  u_alpha, u_beta, fresh, c->enabled, reference);
    const SlipEstimates* est = &d.estimates;
    V(T_e_ref) = d.command;
    V(T_e_est) = d.torque;
    V(creepage_est) = est->creepage;
    V(creep_force_est) = est->creep_force;
    V(mu_est) = est->mu;
    V(mu0_est) = est->mu0;
    V(mu0_std) = est->mu0_std;
    V(omega_roller_est) = est->omega_roller;
    V(inertia_est) = est->inertia;
    V(creepage_opt) = d.limit.creepage_target;
    V(T_e_limit) = d.command < 0 ? d.limit.negative : d.limit.positive;
    V(readhesion_active) = d.limited ? 1.0 : 0.0;
    V(limit_reason) = d.limit.reason;
    V(slip_detected) = fabs(est->creepage) > d.limit.creepage_target ? 1.0 : 0.0;
}

/* The robust method's physics has no error path where the Python raises: a friction
 * estimate that is not positive and finite (PolachCondition's check); reported here, for
 * the sample in which it first appeared, with the Python's message. */
static int robust_refusal(RobustController* robust, tp_error* err)
{
    const FrictionInterpolation* tables[] = {&robust->observer.friction, &robust->limiter.friction};
    for (int k = 0; k < 2; ++k)
        if (tables[k]->refused) return tp_polach_condition_check(&tables[k]->refused_condition, err);
    return 0;
}

/* Speed PI, saturated at the re-adhesion limit, then the torque PI (Fig. 9). */
static int command(tp_instance* inst, const Estimates* est, double omega, double* out, tp_error* err)
{
    ControllerData* c = inst->data;
    if (!c->enabled) {
        *out = tp_speed_controller_sample(&c->speed, V(omega_ref), omega, c->T_max, c->T_max);
        return 0;
    }
    double T_limit, F_opt, gamma_opt;
    if (tp_torque_limit_limit(&c->limit, est->mu, est->mu0, est->creepage, est->creep_force, &T_limit, &F_opt,
                              &gamma_opt, err)) /* eq. 4-1, 4-2 */
        return -1;
    V(creepage_opt) = gamma_opt;
    V(T_e_limit) = py_min(T_limit, c->T_max);
    const double limited = tp_speed_controller_sample(&c->speed, V(omega_ref), omega, V(T_e_limit),
                                                      V(T_e_limit)); /* command saturator */
    V(readhesion_active) = fabs(c->speed.unlimited) > V(T_e_limit) ? 1.0 : 0.0;
    *out = tp_torque_trim_sample(&c->trim, limited, est->T_e, V(T_e_limit));
    return 0;
}

static int sample_paper(tp_instance* inst, double omega, double i_alpha, double i_beta, double u_alpha,
                        double u_beta, tp_error* err)
{
    ControllerData* c = inst->data;
    ExtendedKalmanFilter* ekf = &c->ekf;
    if (!c->started_filter) { /* the drive magnetised the machine: steady-state flux L_m i */
        tp_ekf_start(ekf, i_alpha, i_beta, c->L_m * i_alpha, c->L_m * i_beta, omega);
        c->started_filter = 1;
    } else if (tp_ekf_predict(ekf, u_alpha, u_beta, c->sample_time, err)) { /* eq. 3-5, 3-6 */
        return -1;
    }
    Estimates est;
    if (tp_ekf_update(ekf, i_alpha, i_beta, omega, err) || /* eq. 3-7 to 3-9 */
        tp_ekf_estimates(ekf, i_alpha, i_beta, &est, err))
        return -1;
    V(T_e_est) = est.T_e;
    V(creepage_est) = est.creepage;
    V(creep_force_est) = est.creep_force;
    V(mu_est) = est.mu;
    V(mu0_est) = est.mu0;
    V(omega_roller_est) = est.omega_roller;
    const double p77 = ekf->P[TP_EKF_MU0_STATE][TP_EKF_MU0_STATE];
    V(mu0_std) = sqrt(p77 > 0.0 ? p77 : 0.0);
    double T_e_ref;
    if (command(inst, &est, omega, &T_e_ref, err)) return -1;
    V(T_e_ref) = T_e_ref;
    V(slip_detected) = fabs(est.creepage) > V(creepage_opt) ? 1.0 : 0.0;
    V(limit_reason) = V(readhesion_active) != 0.0 ? TP_ADHESION_LIMIT : TP_NO_LIMIT;
    return 0;
}

static int sample(tp_instance* inst, tp_error* err)
{
    ControllerData* c = inst->data;
    double i_abc[3] = {V(i_a), V(i_b), V(i_c)}, u_abc[3] = {V(u_a), V(u_b), V(u_c)};
    double omega = V(omega_motor);
    const double inputs[N_INPUTS] = {omega, i_abc[0], i_abc[1], i_abc[2], u_abc[0], u_abc[1], u_abc[2]};
    int fresh = !c->has_last_inputs; /* the same inputs again: the plant did not step */
    for (int k = 0; k < N_INPUTS && !fresh; ++k) fresh = inputs[k] != c->last_inputs[k];
    memcpy(c->last_inputs, inputs, sizeof inputs);
    c->has_last_inputs = 1;
    if (c->sensor_model) {
        for (int k = 0; k < 3; ++k) i_abc[k] = measure(c, i_abc[k], c->noise_current, c->quantum_current);
        for (int k = 0; k < 3; ++k) u_abc[k] = measure(c, u_abc[k], c->noise_voltage, 0.0);
        omega = measure(c, omega, c->noise_speed, c->quantum_speed);
    }
    double i_alpha, i_beta, u_alpha, u_beta;
    tp_abc_to_alpha_beta(i_abc[0], i_abc[1], i_abc[2], &i_alpha, &i_beta);
    double reference[2];
    const double* given = NULL; /* no speed reference */
    if (c->speed_reference && c->method == ROBUST) { /* the same sensor as the motor's speed, after it */
        reference[0] = c->sensor_model ? measure(c, V(omega_roller), c->noise_speed, c->quantum_speed)
                                       : V(omega_roller);
        reference[1] = c->r_speed;
        given = reference;
    }
    tp_abc_to_alpha_beta(u_abc[0], u_abc[1], u_abc[2], &u_alpha, &u_beta);
    if (c->method == ROBUST) {
        sample_robust(inst, omega, i_alpha, i_beta, u_alpha, u_beta, fresh, given);
        return robust_refusal(&c->robust, err);
    }
    return sample_paper(inst, omega, i_alpha, i_beta, u_alpha, u_beta, err);
}

static int advance(tp_instance* inst, double t, double h, tp_error* err)
{
    ControllerData* c = inst->data;
    const double t_end = t + h;
    (void)t;
    double instant;
    while (tp_sample_due(c->clock_start, c->next_index, c->sample_time, t_end, &instant)) {
        if (sample(inst, err)) return -1;
        c->next_index += 1;
    }
    return 0;
}

/* The internal state's finite check: a sum is finite only if every term is (as the Python's). */
static void internal_state(const tp_instance* inst, double* values)
{
    const ControllerData* c = inst->data;
    values[0] = c->speed.integ;
    values[1] = c->trim.integ;
    values[2] = c->trim.last;
    values[3] = (double)c->next_index;
    values[4] = c->started_filter;
    values[5] = tp_ekf_is_finite(&c->ekf) ? 0.0 : NAN;
    values[6] = tp_robust_controller_is_finite(&c->robust) ? 0.0 : NAN;
}

const tp_model TP_MODEL = {.identifier = TP_MODEL_IDENTIFIER, .guid = TP_MODEL_GUID, .n_variables = TP_N_VARIABLES,
                           .variables = TP_VARIABLES, .data_size = sizeof(ControllerData), .n_internal = 7,
                           .internal_names = INTERNAL_NAMES, .start = start, .advance = advance,
                           .internal_state = internal_state};
