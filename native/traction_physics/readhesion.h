/* Re-adhesion controller of section 4.1 and Fig. 9 (readhesion.py): the optimum creepage of each
 * Table 1 condition at the reference speed, interpolated linearly in the estimated mu0; F_opt of
 * eq. 4-2; the torque limit of eq. 4-1, T_limit = 2 F_opt (R_wheel / i + J_eqv i R_roller^2 /
 * (R_wheel J_roller)), the largest torque at which the wheel need not slip; and the torque PI of
 * Fig. 9 with a ramp on the rise of the command's magnitude. Plain data. */
#ifndef TRACTION_PHYSICS_READHESION_H
#define TRACTION_PHYSICS_READHESION_H

#include "parameters.h"
#include "polach.h"

/* reference_speed [m/s]: where gamma_opt is read off the creep curves (Fig. 2); torque_kp [1],
 * torque_ki [1/s]: the PI on the torque error (Fig. 9); torque_rate [N.m/s]: how fast the
 * command's magnitude may rise (it may fall at once), 0: no ramp; sample_time [s]. */
typedef struct {
    double reference_speed, torque_kp, torque_ki, torque_rate, sample_time;
} ReadhesionParams;

/* ReadhesionParams() */
ReadhesionParams tp_readhesion_params_default(void);
/* ReadhesionParams' checks: 0, or -1 with the ParameterError of its __post_init__ */
int tp_readhesion_params_check(const ReadhesionParams* p, tp_error* err);

/* gamma_opt(mu0), F_opt (eq. 4-2) and T_limit (eq. 4-1) for the estimator's rig, Table 1. */
typedef struct {
    FrictionInterpolation friction;
    CreepLaw law;
    double mu0_points[TP_TABLE1_SIZE], gamma_points[TP_TABLE1_SIZE];
    /* each interval: upper mu0, lower mu0, gamma_opt there and its slope in mu0 */
    double upper[TP_TABLE1_SIZE - 1], lower[TP_TABLE1_SIZE - 1], gamma[TP_TABLE1_SIZE - 1],
        slope[TP_TABLE1_SIZE - 1];
    double torque_per_force;
} TorqueLimit;

/* TorqueLimit(rig, contact, params): checks params (ReadhesionParams), then the optimum creepage of
 * each Table 1 condition at params.reference_speed (tp_optimum_creepage, start-up only). 0 or -1. */
int tp_torque_limit_init(TorqueLimit* t, const RigParams* rig, const ContactParams* contact,
                         const ReadhesionParams* params, tp_error* err);
/* gamma_opt: the optimum creepage interpolated linearly in mu0, held beyond Table 1's ends */
double tp_torque_limit_gamma_opt(const TorqueLimit* t, double mu0);
/* limit(mu, mu0, creepage, creep_force): T_limit [N.m], F_opt [N], gamma_opt [1]; beyond gamma_opt
 * F_opt is at most |creep_force|. 0, or -1 (ParameterError) for a mu0 not positive and finite. */
int tp_torque_limit_limit(TorqueLimit* t, double mu, double mu0, double creepage, double creep_force,
                          double* T_limit, double* F_opt, double* gamma_opt, tp_error* err);

/* The smoothing of Fig. 9: the PI on the error between the limited command and the estimated
 * torque, then a ramp on the rise of the command's magnitude (TorqueTrim). */
typedef struct {
    ReadhesionParams params;
    double integ, last;
} TorqueTrim;

void tp_torque_trim_init(TorqueTrim* t, const ReadhesionParams* params);
/* one sample: the command to the motor, within +-limit */
double tp_torque_trim_sample(TorqueTrim* t, double command, double estimated, double limit);

#endif
