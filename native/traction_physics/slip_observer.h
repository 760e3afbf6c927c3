/* Extended Kalman filter of the wheelset's slip in momentum coordinates, the robust
 * estimator (slip_observer.py; the paper's EKF of section 3.1 is estimator.c).
 *
 * With the roller referred to the motor shaft (J = J_eqv + J_R, rho = J_eqv / J,
 * k = 2 R_wheel / i): the momentum speed omega_c = rho omega_motor + (1 - rho) omega_R obeys
 * J d(omega_c)/dt = T_e (the creep force, internal to the rig, drops out); the slip velocity
 * s = omega_motor - omega_R (eq. 2-12: gamma = -s R_wheel / (i V)) obeys
 * ds/dt = T_e / (rho J) - k F(s, mu0) / (rho (1 - rho) J), F the Polach force of eq. 2-8 to
 * 2-11. The motor speed, measured, is omega_motor = omega_c + (1 - rho) s; a drive with a speed
 * reference (a trailer axle, radar, the rig's roller encoder) also measures the roller speed,
 * omega_R = omega_c - rho s (update_reference: a second correction after update).
 *
 * State x = [omega_c, s, mu0]. The torque enters through the momentum speed's gain over the
 * interval (rigid_body, which learns J and the timing). Prediction (eq. 3-5, 3-6): omega_c += a;
 * s by backward Euler (L-stable for the stiff creep force); mu0 a random walk that relaxes
 * to its prior while the contact is not saturated. Correction (eq. 3-7 to 3-9): the measured
 * motor speed. Innovations the model cannot explain, starting where the contact adhered,
 * mean the friction changed unannounced: the friction that explains the last WINDOW samples
 * is then found directly (least squares over the window) and the filter run again over it.
 *
 * The 3x3 products, numpy's @ in the Python, are plain loops here (sum over k ascending);
 * BLAS may fuse or reorder them, so the C can differ from the Python in the last bits.
 * Capacity: the onset test's history is the Python's, the last TP_SLIP_WINDOW samples. */
#ifndef TRACTION_PHYSICS_SLIP_OBSERVER_H
#define TRACTION_PHYSICS_SLIP_OBSERVER_H

#include "parameters.h"
#include "polach.h"

#define TP_SLIP_N 3 /* omega_c, slip, mu0 */
#define TP_SLIP_C 0
#define TP_SLIP_S 1
#define TP_SLIP_MU0 2
#define TP_SLIP_NEWTON_ITERATIONS 30
#define TP_SLIP_WINDOW 3 /* samples of the onset test */
#define TP_SLIP_OBSERVER_STATE_SIZE (TP_SLIP_N + TP_SLIP_N * TP_SLIP_N + 2)

/* Noise and prior of the slip observer (SlipObserverTuning; docs/estimator.md): q_momentum,
 * q_slip [(rad/s)^2 per sample], momentum_error [1], q_mu0 [1 per sample], r_speed [(rad/s)^2],
 * the friction prior mu0_start, mu0_std, relaxed to with mu0_relax_time [s] after mu0_hold [s]
 * unobservable (not saturated, or not driven: torque below idle_torque [N.m] or asking less than
 * driven_share of mu0 F_N), the bounds mu0_lo, mu0_hi (mu0_range), saturation_eps (Polach's
 * epsilon of a saturated contact), innovation_gate (normalised innovation squared of a miss),
 * refit_std [1] (the least relative standard deviation a window refit keeps). */
typedef struct {
    double q_momentum, momentum_error, q_slip, q_mu0, r_speed, mu0_start, mu0_std, mu0_lo, mu0_hi, mu0_relax_time,
        mu0_hold, idle_torque, driven_share, saturation_eps, innovation_gate, refit_std;
} SlipObserverTuning;

SlipObserverTuning tp_slip_observer_tuning_default(void);
/* SlipObserverTuning.__post_init__'s checks and messages */
int tp_slip_observer_tuning_check(const SlipObserverTuning* t, tp_error* err);

/* What the observer knows after a correction (SlipEstimates) */
typedef struct {
    double omega_motor;  /* [rad/s], filtered */
    double omega_roller; /* [rad/s] */
    double creepage;     /* eq. 2-12 [1], negative while the wheel drives */
    double creep_force;  /* per wheel, positive accelerating the roller [N] */
    double mu;           /* eq. 2-10 [1] */
    double mu0;          /* [1] */
    double mu0_std;      /* standard deviation of mu0 [1] */
    double epsilon;      /* Polach's epsilon of eq. 2-9 at the estimate [1]: saturation */
    double inertia;      /* the rig's inertia at the motor, learnt (rigid_body) [kg m^2] */
    double V;            /* mean surface speed, eq. 2-11 [m/s] */
} SlipEstimates;

/* One prediction's inputs and the posterior it started from (for a replay) (_Record) */
typedef struct {
    double start[TP_SLIP_N];
    double P[TP_SLIP_N][TP_SLIP_N];
    double gain, dt, gain_variance, torque;
} SlipRecord;

/* (record, measured speed, normalised innovation) of one of the last samples */
typedef struct {
    SlipRecord record;
    double z, normalised;
} SlipHistoryEntry;

/* x, P: the prior after predict, the posterior after update; J: the rig's inertia at the motor
 * the slip equation uses (the rigid-body model's, learnt) (SlipObserver, over Table 1) */
typedef struct {
    RigParams rig;
    ContactParams contact;
    double h;
    SlipObserverTuning tuning;
    CreepLaw law;
    FrictionInterpolation friction;
    double J, rho, k, surface, roller_per_R, eps_scale, speed_floor;
    double H[TP_SLIP_N];           /* the motor speed's measurement row, [1, 1 - rho, 0] */
    double H_reference[TP_SLIP_N]; /* a measured roller speed's, omega_R: [1, -rho, 0] */
    double x[TP_SLIP_N];
    double P[TP_SLIP_N][TP_SLIP_N];
    double gain, dt;
    SlipRecord record; /* the last prediction's (valid after the first predict) */
    int n_history;     /* the last samples, oldest first, at most TP_SLIP_WINDOW */
    SlipHistoryEntry history[TP_SLIP_WINDOW];
    int replaying;
    double innovation, innovation_std;
    int refitted;      /* the last update found the friction afresh */
    int driven;        /* the wheel is driven hard enough to saturate the contact */
    double unobserved; /* time the friction has been unobservable [s] */
} SlipObserver;

/* tuning as checked; h > 0 and finite, or ParameterError ("SlipObserver.h must be > 0 s, ...") */
int tp_slip_observer_init(SlipObserver* o, const RigParams* rig, const ContactParams* contact, double h,
                          const SlipObserverTuning* tuning, tp_error* err);
/* no slip, the friction prior; the speed as measured */
void tp_slip_observer_reset(SlipObserver* o, double omega_motor);
/* creep force on the roller (eq. 2-8 to 2-11) and its partials in (omega_c, s, mu0) */
void tp_slip_observer_force(SlipObserver* o, double omega_c, double s, double mu0, double out[4]);
/* Polach's epsilon (eq. 2-9) at the state, at the traction coefficient mu0 */
double tp_slip_observer_epsilon(const SlipObserver* o, double omega_c, double s, double mu0);
/* eq. 3-5, 3-6 over one interval dt in which the momentum speed gains gain, known to gain_variance;
 * torque: the motor's torque at the interval's end (INFINITY: unknown) */
void tp_slip_observer_predict(SlipObserver* o, double gain, double dt, double gain_variance, double torque);
/* the measured motor speed (eq. 3-7 to 3-9), after the onset test (and maybe a window refit) */
void tp_slip_observer_update(SlipObserver* o, double omega_motor);
/* a measured roller (vehicle) speed omega_roller [rad/s] of variance r_roller [(rad/s)^2], after
 * update: a second correction, z = omega_R = omega_c - rho s in motor-shaft units (omega_roller
 * / roller_per_R, variance r_roller / roller_per_R^2) (SlipObserver.update_reference) */
void tp_slip_observer_update_reference(SlipObserver* o, double omega_roller, double r_roller);
SlipEstimates tp_slip_observer_estimates(SlipObserver* o);
int tp_slip_observer_is_finite(const SlipObserver* o);
/* SlipObserver.get_state: x, P row by row, J, min(unobserved, 1e9) */
void tp_slip_observer_get_state(const SlipObserver* o, double* values);

#endif
