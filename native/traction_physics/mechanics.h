/* Wheelset-roller mechanics, eq. 2-1 to 2-3 with the consistent torque balance, and
 * the rig integrator (mechanics.py): the momentum P = M_w v_w + M_r v_r integrated
 * exactly, the creep velocity dv = v_roller - v_wheel by Alexander's two-stage,
 * L-stable SDIRK (1977), each stage a safeguarded scalar Newton solve. */
#ifndef TRACTION_PHYSICS_MECHANICS_H
#define TRACTION_PHYSICS_MECHANICS_H

#include "parameters.h"
#include "polach.h"

/* Everything a rig state implies (RigOutputs) */
typedef struct {
    double omega_motor, omega_wheel, omega_roller, v_wheel, v_roller, V, creepage, creep_force, mu, adhesion;
} RigOutputs;

/* The creep force at a rig state and its slopes (ContactState) */
typedef struct {
    double dv, V, F, slope_dv, slope_V;
} ContactState;

typedef struct {
    RigParams rig;
    ContactParams contact;
    LoadParams load;
    int loaded; /* load not all zero (no load: the paper's rig, not a term added as 0) */
    double newton_tol;
    int max_iterations;
    CreepLaw law;
    ContactState last; /* the last evaluation of the last step */
    int has_last;
    double M_w, M_r, M, c, dV_ddv, wheel_speed_per_omega, force_per_torque;
} RigIntegrator;

/* Derived rig quantities (eq. 2-2, 2-8 to 2-12) at a state, with the creep force there */
RigOutputs tp_rig_outputs(const RigParams* rig, const ContactParams* contact, const PolachCondition* cond,
                          double omega_motor, double omega_roller, double force);

/* load: the rig as a train (LoadParams), the vehicle's mass at the roller and its running resistance */
void tp_rig_integrator_init(RigIntegrator* integ, const RigParams* rig, const ContactParams* contact,
                            const LoadParams* load);
ContactState tp_rig_contact_state(const RigIntegrator* integ, const PolachCondition* cond, double omega_motor,
                                  double omega_roller);
/* New (omega_motor, omega_roller) after h, the torque T_e + T_rate s + T_curvature s^2;
 * near: the contact state at the start, or NULL. Returns 0, or -1 with err set. */
int tp_rig_step(RigIntegrator* integ, const PolachCondition* cond, double T_e, double* omega_motor,
                double* omega_roller, double h, double time, double T_rate, double T_curvature,
                const ContactState* near, tp_error* err);

#endif
