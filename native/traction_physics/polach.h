/* Polach creep force and creepage, eq. 2-8 to 2-12 (polach.py), Polach's notation
 * (Wear 258, 2005). Creepage is negative while the wheel drives; the creep force is
 * positive when it accelerates the roller. */
#ifndef TRACTION_PHYSICS_POLACH_H
#define TRACTION_PHYSICS_POLACH_H

#include "parameters.h"

/* eq. 2-12: (v_roller - v_wheel) / max(|V|, speed_floor), V of eq. 2-11 */
double tp_creepage(double v_roller, double v_wheel, double speed_floor);
/* eq. 2-10: mu = mu0 ((1 - A) exp(-B |w|) + A) */
double tp_traction_coefficient(const PolachCondition* cond, double slip_velocity);

/* Eq. 2-8 to 2-10 for one contact and normal force (CreepLaw). */
typedef struct {
    double F_N, stiffness, speed_floor, eps_scale, force_scale, slope_scale;
} CreepLaw;

void tp_creep_law_init(CreepLaw* law, const ContactParams* contact, double F_N);
/* F, dF/d(dv) at fixed V, dF/dV at fixed dv, dF/d(mu0) (CreepLaw.partials) */
void tp_creep_law_partials(const CreepLaw* law, const PolachCondition* cond, double dv, double V, double* force,
                           double* slope_dv, double* slope_V, double* slope_mu0);

/* eq. 2-8, 2-9: Polach's creep force, odd in gamma; the force on the roller is -tp_polach_force */
double tp_polach_force(const PolachCondition* cond, const ContactParams* contact, double F_N, double gamma, double V);
/* F_opt of eq. 4-2: the creep force at gamma_opt for the traction coefficient mu (CreepLaw.optimum_force) */
double tp_creep_law_optimum_force(const CreepLaw* law, const PolachCondition* cond, double mu, double gamma_opt);

/* The paper's Table 1 in Polach's notation (TABLE1: dry, wet, low, very_low), mu0 ascending. */
#define TP_TABLE1_SIZE 4
extern const PolachCondition TP_TABLE1_BY_MU0[TP_TABLE1_SIZE];

/* FrictionInterpolation: the condition for mu0, linear in mu0 between the table's
 * conditions (sorted by mu0), held beyond its ends; the last answer kept. Plain data. */
typedef struct {
    int n_segments;
    PolachCondition first, last;
    double upper[TP_TABLE1_SIZE - 1], lower[TP_TABLE1_SIZE - 1];
    double values[TP_TABLE1_SIZE - 1][4], slopes[TP_TABLE1_SIZE - 1][4]; /* A, B, k_A, k_S */
    int has_last;
    double last_mu0;
    PolachCondition last_answer;
    /* a mu0 that is not positive and finite was asked for (Python's PolachCondition raises there):
     * the first such condition, for a caller that reports it with tp_polach_condition_check */
    int refused;
    PolachCondition refused_condition;
} FrictionInterpolation;

/* the table sorted by mu0 ascending, n <= TP_TABLE1_SIZE conditions */
void tp_friction_interpolation_init(FrictionInterpolation* f, const PolachCondition* by_mu0, int n);
/* the condition at mu0 (mu0 not positive and finite: the table's first condition with that mu0,
 * which tp_polach_condition_check refuses, as Python's PolachCondition raises; also kept in
 * refused_condition, the first time, for callers without an error path) */
PolachCondition tp_friction_interpolation(FrictionInterpolation* f, double mu0);

#endif
