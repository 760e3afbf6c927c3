/* Physical parameters of the rig and the traction motor: parameters.py, struct for
 * dataclass, with the same checks (tp_*_check, the ParameterError messages) and the
 * same derived quantities (functions for properties). All units SI. */
#ifndef TRACTION_PHYSICS_PARAMETERS_H
#define TRACTION_PHYSICS_PARAMETERS_H

#include "errors.h"

/* Induction machine, T-equivalent circuit referred to the stator (paper 3.2). */
/* [m/s] below this speed the Davis constant A grows linearly from 0 (parameters.REST_SPEED) */
#define TP_REST_SPEED 0.01

typedef struct {
    double L_m, L_s, L_r; /* [H] */
    double R_s, R_r;      /* [ohm] */
    int pole_pairs;
} MachineParams;

/* Wheelset-roller rig mechanics (paper 3.2, Fig. 1). */
typedef struct {
    double R_wheel, R_roller, gear_ratio, J_motor, J_wheel, J_roller, F_N;
} RigParams;

/* Elastic contact of wheel on roller (eq. 2-9). */
typedef struct {
    double G, a, b, C11, creep_speed_floor;
} ContactParams;

/* The roller rig as a train (LoadParams): the vehicle mass one wheelset carries [kg], as an
 * inertia at the roller surface, and its Davis running resistance A + B v + C v^2 [N]. All 0
 * (the default): the paper's rig. */
typedef struct {
    double vehicle_mass, resistance_A, resistance_B, resistance_C;
} LoadParams;

#define TP_CREEP_SPEED_FLOOR 0.01 /* ContactParams().creep_speed_floor [m/s] */

/* One friction condition in Polach's notation: mu = mu0 ((1 - A) exp(-B w) + A). */
typedef struct {
    double mu0, A, B, k_A, k_S;
} PolachCondition;

/* Indirect field-oriented current control and inverter (paper ref. [12]). */
typedef struct {
    double psi_r_ref, current_bandwidth, sample_time, U_max, I_max;
} FocParams;

/* Field weakening above base speed (FieldWeakeningParams): the no-load stator voltage above
 * base speed and the steady-state voltage at the torque limit, shares of U_max. */
typedef struct {
    double flux_voltage_share, voltage_margin;
} FieldWeakeningParams;

/* Discrete speed PI that turns the speed error into T_e* (Fig. 8). */
typedef struct {
    double K_p, K_i, T_max, sample_time;
} SpeedLoopParams;

#define TP_SPEED_LOOP_BANDWIDTH (2 * 3.141592653589793 * 300.0) /* SPEED_LOOP_BANDWIDTH [rad/s] */
#define TP_BANDWIDTH_PER_RATE (TP_SPEED_LOOP_BANDWIDTH * 1e-4)  /* BANDWIDTH_PER_RATE */

/* speed_loop: K_p, K_i as given, or (both 0) from bandwidth (at most BANDWIDTH_PER_RATE /
 * sample_time) on inertia, K_p = bandwidth J, K_i = K_p bandwidth / 3 (speed_pi_gains) */
int tp_speed_loop(double sample_time, double T_max, double inertia, double bandwidth, double K_p, double K_i,
                  SpeedLoopParams* out, tp_error* err);

int tp_machine_check(const MachineParams* p, tp_error* err);
int tp_rig_check(const RigParams* p, tp_error* err);
int tp_load_check(const LoadParams* p, tp_error* err);
int tp_contact_check(const ContactParams* p, tp_error* err);
int tp_polach_condition_check(const PolachCondition* p, tp_error* err);
int tp_foc_check(const FocParams* p, tp_error* err);
int tp_field_weakening_check(const FieldWeakeningParams* p, tp_error* err);

double tp_machine_sigma(const MachineParams* p);           /* 1 - L_m^2 / (L_s L_r) */
double tp_machine_tau_r(const MachineParams* p);           /* L_r / R_r */
double tp_machine_R_sigma(const MachineParams* p);         /* R_s + R_r (L_m/L_r)^2 */
double tp_machine_torque_constant(const MachineParams* p); /* 3/2 n_p L_m / L_r */

double tp_rig_J_eqv(const RigParams* p);    /* J_motor + J_wheel / i^2 */
double tp_rig_J_total(const RigParams* p);  /* J_eqv + J_roller (R_wheel / (i R_roller))^2 */
double tp_rig_M_wheel(const RigParams* p);  /* i^2 J_eqv / R_wheel^2 */
double tp_rig_M_roller(const RigParams* p); /* J_roller / R_roller^2 */

/* LoadParams.resistance: the Davis running resistance at the roller surface speed v [m/s],
 * A + B |v| + C v^2 against the motion [N], 0 at rest */
double tp_load_resistance(const LoadParams* p, double v);
/* LoadParams() != this: a load to add (all zero: the paper's rig, no term added as 0) */
int tp_load_is_loaded(const LoadParams* p);

double tp_contact_stiffness(const ContactParams* p); /* k_c = G pi a b C11 / 4 */

#endif
