/* The robust re-adhesion limiter (adhesion_limit.py): eq. 4-1 and 4-2 at a creepage target
 * read off the creep curve at the current speed, a memory of the adhesion the rail has
 * shown, and a creepage feedback that pulls a slipping wheel back (docs/estimator.md).
 *
 * 1. gamma*: the smallest creepage at which the creep force of eq. 2-8 to 2-10, at the
 *    estimated V and mu0, reaches force_share of the curve's peak, at most creepage_cap
 *    (at the rig's 0.2-0.3 m/s the curve is flat: gamma* is where it has levelled off).
 * 2. F_opt, eq. 4-2: the creep force at gamma*; eq. 4-1 with both contacts and the
 *    roller's acceleration: T_adh = k F_opt / (1 - rho), k = 2 R_wheel / i, rho = J_eqv / J.
 * 3. The adhesion memory: while the contact is saturated the limit is T_adh of the
 *    estimated friction, remembered after re-adhesion for either direction; a remembered
 *    limit that holds the command while the motor gives it (90 %) and the wheel adheres
 *    below probe_share of gamma* grows by probe_growth a sample, until the wheel slips or
 *    the limit passes the drive's own. No memory before any slip: no limit.
 * 4. Creepage feedback: beyond gamma*, in the direction the torque drives, the limit falls
 *    by K (gamma_ahead - gamma*), K = rho J |omega| / (n h) (n = response_samples), a
 *    first-order loop of n samples; gamma_ahead: the creepage one sample ahead at the
 *    torque the motor gives now. */
#ifndef TRACTION_PHYSICS_ADHESION_LIMIT_H
#define TRACTION_PHYSICS_ADHESION_LIMIT_H

#include "parameters.h"
#include "polach.h"

/* why the torque is limited (the controller FMU's limit_reason) */
#define TP_NO_LIMIT 0
#define TP_DRIVE_LIMIT 1
#define TP_ADHESION_LIMIT 2
#define TP_CREEPAGE_FEEDBACK 3

/* force_share, creepage_cap, response_samples, probe_share, probe_growth [1] (AdhesionLimitParams) */
typedef struct {
    double force_share, creepage_cap, response_samples, probe_share, probe_growth;
} AdhesionLimitParams;

AdhesionLimitParams tp_adhesion_limit_params_default(void); /* 0.97, 0.03, 2, 0.5, 3 */
/* AdhesionLimitParams.__post_init__'s checks and messages */
int tp_adhesion_limit_params_check(const AdhesionLimitParams* p, tp_error* err);

typedef struct {
    double positive;        /* largest torque command [N.m] */
    double negative;        /* largest braking torque command, as a magnitude [N.m] */
    double creepage_target; /* gamma* [1] */
    double adhesion_torque; /* T_adh at gamma*, eq. 4-1 [N.m] */
    int reason;             /* TP_NO_LIMIT, TP_DRIVE_LIMIT, TP_ADHESION_LIMIT, TP_CREEPAGE_FEEDBACK */
} Limit;

/* gamma*, T_adh (eq. 4-1, 4-2), the adhesion memory and the creepage feedback (AdhesionLimit,
 * over Table 1). gamma* is computed at the centre of a bin of V and mu0 (bins 2 % wide, BIN =
 * log 1.02), again only when a bin changes: a function of (V, mu0) alone. */
typedef struct {
    RigParams rig;
    ContactParams contact;
    AdhesionLimitParams params;
    double h, rho, torque_per_force, bin;
    FrictionInterpolation friction;
    int has_cache;
    double cache_V_bin, cache_mu0_bin, cache_gamma; /* (bin of V, bin of mu0, gamma*) */
    double memory; /* the remembered adhesion limit [N.m]; INFINITY: none */
} AdhesionLimit;

/* params as checked by tp_adhesion_limit_params_check */
void tp_adhesion_limit_init(AdhesionLimit* a, const RigParams* rig, const ContactParams* contact,
                            const AdhesionLimitParams* params, double h);
/* (gamma*, F_opt at gamma* [N], eq. 4-2): gamma* for the centre of V's and mu0's bins, F_opt at V
 * and mu0 themselves (AdhesionLimit.target; mu0 > 0 and finite, as Python's round() needs) */
void tp_adhesion_limit_target(AdhesionLimit* a, double V, double mu0, double* gamma, double* F_opt);
/* The torque limits for the estimated state (AdhesionLimit.limit): slip > 0, the wheel runs ahead
 * in the direction a positive torque drives it; saturated: the friction estimate is the rail's;
 * limited: the last command was held by the adhesion limit; torque: the motor's torque now. */
Limit tp_adhesion_limit_limit(AdhesionLimit* a, double creepage, double slip, double V, double mu0, int saturated,
                              int limited, double omega_motor, double inertia, double torque, double T_max);

#endif
