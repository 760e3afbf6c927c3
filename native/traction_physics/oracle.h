/* The oracle: a reference controller that sees the rig's true contact a loop delay late
 * (oracle.py, docs/robustness.md "The oracle"). Plain data of fixed size. */
#ifndef TRACTION_PHYSICS_ORACLE_H
#define TRACTION_PHYSICS_ORACLE_H

#include "parameters.h"

#define TP_ORACLE_MAX_LAG 8
#define TP_ORACLE_HISTORY (TP_ORACLE_MAX_LAG + 2) /* one more: is the creepage seen falling? */
#define TP_ORACLE_NO_LIMIT 0
#define TP_ORACLE_CUT 2
#define TP_ORACLE_RAIL_LIMIT 3
#define TP_ORACLE_DRY_RAIL 0.55 /* the friction reported before the rail shows its own (DRY_RAIL) */

typedef struct {
    int lag;
    double saturation_epsilon, force_share, creepage_cap, k_A, k_S;
} OracleParams;

int tp_oracle_params_check(const OracleParams* p, tp_error* err);

/* the bracket of eq. 2-8 */
double tp_creep_shape(double k_A, double k_S, double eps);
/* the smallest epsilon with force_share of the bracket's peak, and the peak (carried_epsilon) */
void tp_carried_epsilon(double k_A, double k_S, double force_share, double* eps, double* peak);

/* What the rig's true contact carries (RailCapacity). */
typedef struct {
    OracleParams params;
    double eps_per_creepage_mu, eps_carried, peak_shape, torque_per_force, force_per_mu;
} RailCapacity;

void tp_rail_capacity_init(RailCapacity* c, const RigParams* rig, const ContactParams* contact,
                           const OracleParams* params);
double tp_rail_capacity_epsilon(const RailCapacity* c, double creepage, double mu);
double tp_rail_capacity_creepage(const RailCapacity* c, double mu);
double tp_rail_capacity_torque(const RailCapacity* c, double mu);
double tp_rail_capacity_peak_torque(const RailCapacity* c, double mu);

typedef struct {
    double torque; /* [N.m]; INFINITY: none */
    int reason;
    double creepage_seen;
} OracleLimit;

typedef struct {
    RailCapacity capacity;
    int lag, cutting, count;
    double memory;   /* INFINITY: not seen yet */
    double friction; /* the traction coefficient the rail last showed (saturated) */
    double history[TP_ORACLE_HISTORY][2]; /* (creepage, mu), newest first */
} Oracle;

void tp_oracle_init(Oracle* o, const RigParams* rig, const ContactParams* contact, const OracleParams* params);
/* Oracle.sample: the limit for this sample's command; command: the oracle's last command */
OracleLimit tp_oracle_sample(Oracle* o, double creepage, double mu, double command);

#endif
