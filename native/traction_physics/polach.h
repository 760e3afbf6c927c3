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

#endif
