/* Oracle controller FMU (OracleController.py's twin): the reference a re-adhesion controller
 * is judged against (oracle.c, docs/robustness.md "The oracle").
 *
 * The re-adhesion controller's interface plus the rig's true creepage and traction
 * coefficient: every sample_time the speed PI (gains from speed_bandwidth on the rig's true
 * inertia), saturated at the oracle's limit. The currents and voltages are not read. */
#include "traction_physics/unfused.h" /* first: no fused multiply-add in this file */
#include <math.h>

#include "OracleController_variables.h"
#include "fmu_shell.h"
#include "traction_physics/oracle.h"
#include "traction_physics/speed_control.h"

#define V(name) (inst->v[VR_##name])
#define DRIVE_LIMIT 1 /* adhesion_limit.DRIVE_LIMIT */

typedef struct {
    int enabled;
    double sample_time, T_max;
    double clock_start; /* SampleClock: instants t0 + k T_s, k counted */
    long long next_index;
    SpeedController speed;
    Oracle oracle;
} OracleData;

static const char* const INTERNAL_NAMES[] = {"speed_integrator", "sample_index", "oracle"};

static int start(tp_instance* inst, tp_error* err)
{
    OracleData* o = inst->data;
    const RigParams rig = {.R_wheel = V(R_wheel), .R_roller = V(R_roller), .gear_ratio = V(gear_ratio),
                           .J_motor = V(J_motor), .J_wheel = V(J_wheel), .J_roller = V(J_roller), .F_N = V(F_N)};
    const ContactParams contact = {.G = V(contact_G), .a = V(contact_a), .b = V(contact_b), .C11 = V(contact_C11),
                                   .creep_speed_floor = TP_CREEP_SPEED_FLOOR};
    const OracleParams params = {.lag = (int)V(lag), .saturation_epsilon = V(saturation_epsilon),
                                 .force_share = V(force_share), .creepage_cap = V(creepage_cap), .k_A = V(k_A),
                                 .k_S = V(k_S)};
    SpeedLoopParams speed;
    if (tp_rig_check(&rig, err) || tp_contact_check(&contact, err) || tp_oracle_params_check(&params, err) ||
        tp_speed_loop(V(sample_time), V(T_max), tp_rig_J_total(&rig), V(speed_bandwidth), V(K_p), V(K_i), &speed,
                      err))
        return -1;
    tp_speed_controller_init(&o->speed, &speed);
    tp_oracle_init(&o->oracle, &rig, &contact, &params);
    o->enabled = V(readhesion_enabled) != 0.0;
    o->sample_time = speed.sample_time;
    o->T_max = speed.T_max;
    o->clock_start = inst->core->start_time;
    o->next_index = 0;
    V(T_e_limit) = speed.T_max;
    V(mu0_est) = o->oracle.friction;
    return 0;
}

static void sample(tp_instance* inst)
{
    OracleData* o = inst->data;
    if (!o->enabled) {
        V(T_e_ref) = tp_speed_controller_sample(&o->speed, V(omega_ref), V(omega_motor), o->T_max, o->T_max);
        return;
    }
    const OracleLimit limit = tp_oracle_sample(&o->oracle, V(creepage), V(mu), V(T_e_ref)); /* the last command */
    const int oracle_limits = limit.torque < o->T_max;
    V(T_e_limit) = oracle_limits ? limit.torque : o->T_max;
    V(T_e_ref) = tp_speed_controller_sample(&o->speed, V(omega_ref), V(omega_motor), V(T_e_limit), V(T_e_limit));
    const int held = fabs(o->speed.unlimited) > V(T_e_limit);
    V(creepage_seen) = limit.creepage_seen;
    V(mu0_est) = o->oracle.friction;
    V(readhesion_active) = held && oracle_limits ? 1.0 : 0.0;
    V(slip_detected) = o->oracle.cutting ? 1.0 : 0.0;
    V(limit_reason) = oracle_limits ? limit.reason : (held ? DRIVE_LIMIT : TP_ORACLE_NO_LIMIT);
}

static int advance(tp_instance* inst, double t, double h, tp_error* err)
{
    OracleData* o = inst->data;
    const double t_end = t + h;
    (void)err;
    double instant;
    while (tp_sample_due(o->clock_start, o->next_index, o->sample_time, t_end, &instant)) {
        sample(inst);
        o->next_index += 1;
    }
    return 0;
}

/* The internal state's finite check: a sum is finite only if every term is (as the Python's). */
static void internal_state(const tp_instance* inst, double* values)
{
    const OracleData* o = inst->data;
    double sum = 0.0;
    for (int k = 0; k < TP_ORACLE_HISTORY; ++k) sum += o->oracle.history[k][0] + o->oracle.history[k][1];
    values[0] = o->speed.integ;
    values[1] = (double)o->next_index;
    values[2] = isfinite(sum) ? 0.0 : NAN;
}

const tp_model TP_MODEL = {.identifier = TP_MODEL_IDENTIFIER, .guid = TP_MODEL_GUID, .n_variables = TP_N_VARIABLES,
                           .variables = TP_VARIABLES, .data_size = sizeof(OracleData), .n_internal = 3,
                           .internal_names = INTERNAL_NAMES, .start = start, .advance = advance,
                           .internal_state = internal_state};
