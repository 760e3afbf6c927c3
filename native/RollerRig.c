/* Roller rig FMU (RollerRig.py's twin): wheelset-roller mechanics (eq. 2-1 to 2-3,
 * consistent torque balance) and Polach creep force (eq. 2-8 to 2-12); optionally the rig
 * as a train, the roller loaded with a vehicle's mass and running resistance (LoadParams).
 *
 * The friction inputs are held over a communication step, cut into equal internal
 * steps of at most step_size, each integrated by the L-stable rig integrator. The
 * torque over a step is T_e held (torque_profile 0) or the quadratic through
 * T_e_start, T_e_mean and T_e (torque_profile 1). */
#include "traction_physics/unfused.h" /* first: no fused multiply-add in this file */
#include <math.h>
#include <string.h>

#include "RollerRig_variables.h"
#include "fmu_shell.h"
#include "traction_physics/mechanics.h"

#define V(name) (inst->v[VR_##name])

typedef struct {
    RigParams rig;
    ContactParams contact;
    LoadParams load;
    RigIntegrator integrator;
    double w[2]; /* omega_motor, omega_roller */
    int has_condition;
    double friction_inputs[5]; /* mu0, A, B, k_A, k_S of the condition below */
    PolachCondition condition;
    long long condition_generation; /* counts rebuilds: which condition contact_state belongs to */
    ContactState contact_state;
    long long contact_generation;
} RigData;

static const char* const INTERNAL_NAMES[] = {"omega_motor", "omega_roller"};

/* The Polach condition of the current inputs, rebuilt (and checked) only on change. */
static const PolachCondition* condition(tp_instance* inst, tp_error* err)
{
    RigData* r = inst->data;
    const double inputs[5] = {V(mu0), V(A), V(B), V(k_A), V(k_S)};
    int changed = !r->has_condition;
    for (int k = 0; k < 5 && !changed; ++k) changed = inputs[k] != r->friction_inputs[k];
    if (changed) {
        const PolachCondition cond = {.mu0 = inputs[0], .A = inputs[1], .B = inputs[2], .k_A = inputs[3],
                                      .k_S = inputs[4]};
        if (tp_polach_condition_check(&cond, err)) return NULL;
        r->condition = cond;
        memcpy(r->friction_inputs, inputs, sizeof inputs);
        r->has_condition = 1;
        r->condition_generation += 1;
    }
    return &r->condition;
}

static int update_outputs(tp_instance* inst, tp_error* err)
{
    RigData* r = inst->data;
    const PolachCondition* cond = condition(inst, err);
    if (!cond) return -1;
    /* the contact state here: the creep force output, and the next step's first linearisation */
    r->contact_state = tp_rig_contact_state(&r->integrator, cond, r->w[0], r->w[1]);
    r->contact_generation = r->condition_generation;
    const RigOutputs o = tp_rig_outputs(&r->rig, &r->contact, cond, r->w[0], r->w[1], r->contact_state.F);
    V(omega_motor) = o.omega_motor;
    V(omega_wheel) = o.omega_wheel;
    V(omega_roller) = o.omega_roller;
    V(v_wheel) = o.v_wheel;
    V(v_roller) = o.v_roller;
    V(V) = o.V;
    V(creepage) = o.creepage;
    V(creep_force) = o.creep_force;
    V(mu) = o.mu;
    V(adhesion) = o.adhesion;
    V(resistance) = tp_load_resistance(&r->load, o.v_roller);
    return 0;
}

static int start(tp_instance* inst, tp_error* err)
{
    RigData* r = inst->data;
    const RigParams rig = {.R_wheel = V(R_wheel), .R_roller = V(R_roller), .gear_ratio = V(gear_ratio),
                           .J_motor = V(J_motor), .J_wheel = V(J_wheel), .J_roller = V(J_roller),
                           .F_N = V(F_N)};
    const ContactParams contact = {.G = V(contact_G), .a = V(contact_a), .b = V(contact_b),
                                   .C11 = V(contact_C11), .creep_speed_floor = V(contact_creep_speed_floor)};
    if (tp_rig_check(&rig, err) || tp_contact_check(&contact, err)) return -1;
    char text[40];
    if (!(V(step_size) > 0 && isfinite(V(step_size))))
        return tp_fail(err, "ValueError", "parameter step_size must be > 0 s, got %s",
                       tp_repr(V(step_size), text, sizeof text));
    if (V(torque_profile) != 0.0 && V(torque_profile) != 1.0)
        return tp_fail(err, "ValueError", "parameter torque_profile must be 0 or 1, got %d", (int)V(torque_profile));
    const LoadParams load = {.vehicle_mass = V(vehicle_mass), .resistance_A = V(resistance_A),
                             .resistance_B = V(resistance_B), .resistance_C = V(resistance_C)};
    if (tp_load_check(&load, err)) return -1;
    r->rig = rig;
    r->contact = contact;
    r->load = load;
    tp_rig_integrator_init(&r->integrator, &rig, &contact, &load);
    r->has_condition = 0;
    const double ratio = rig.R_wheel / (rig.gear_ratio * rig.R_roller); /* no slip at the start */
    r->w[0] = V(omega_motor_start);
    r->w[1] = V(omega_motor_start) * ratio;
    return update_outputs(inst, err);
}

/* (T0, b1, c) of the torque T(s) = T0 + b1 s + c s^2 over the step: T_e held, or the
 * quadratic with T(0) = T_e_start, T(h) = T_e and mean T_e_mean. */
static void torque_polynomial(const tp_instance* inst, double h, double* T0, double* b1, double* c)
{
    if (inst->v[VR_torque_profile] == 0.0) {
        *T0 = inst->v[VR_T_e];
        *b1 = *c = 0.0;
        return;
    }
    const double T_start = inst->v[VR_T_e_start], T_end = inst->v[VR_T_e], mean = inst->v[VR_T_e_mean];
    *c = 3.0 * (T_start + T_end - 2.0 * mean) / (h * h);
    *T0 = T_start;
    *b1 = (T_end - T_start) / h - *c * h;
}

static int advance(tp_instance* inst, double t, double h, tp_error* err)
{
    RigData* r = inst->data;
    const PolachCondition* cond = condition(inst, err);
    if (!cond) return -1;
    const double steps = ceil(h / V(step_size) - 1e-9);
    const long long n = steps > 1.0 ? (long long)steps : 1;
    const double dt = h / (double)n;
    double T0, b1, c;
    torque_polynomial(inst, h, &T0, &b1, &c);
    double w_m = r->w[0], w_r = r->w[1];
    ContactState near = r->contact_state; /* at this state, if still valid */
    int has_near = r->contact_generation == r->condition_generation;
    for (long long k = 0; k < n; ++k) {
        const double s = (double)k * dt; /* the polynomial re-expanded about this internal step's start */
        if (tp_rig_step(&r->integrator, cond, T0 + s * (b1 + s * c), &w_m, &w_r, dt, t + s, b1 + 2.0 * c * s, c,
                        has_near ? &near : NULL, err))
            return -1;
        near = r->integrator.last;
        has_near = 1;
    }
    r->w[0] = w_m;
    r->w[1] = w_r;
    return update_outputs(inst, err);
}

static void internal_state(const tp_instance* inst, double* values)
{
    const RigData* r = inst->data;
    values[0] = r->w[0];
    values[1] = r->w[1];
}

const tp_model TP_MODEL = {.identifier = TP_MODEL_IDENTIFIER, .guid = TP_MODEL_GUID, .n_variables = TP_N_VARIABLES,
                           .variables = TP_VARIABLES, .data_size = sizeof(RigData), .n_internal = 2,
                           .internal_names = INTERNAL_NAMES, .start = start, .advance = advance,
                           .internal_state = internal_state};
