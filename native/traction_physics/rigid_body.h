/* The rig as one rigid body at the motor shaft, J d(omega_c)/dt = T_e, with its inertia
 * and the torque's timing learnt from the measurements (rigid_body.py, docs/estimator.md).
 *
 * omega_c is the momentum speed of slip_observer: the creep force is internal to the rig,
 * so J d(omega_c)/dt = T_e holds whether the wheel adheres or slips. Not known well enough
 * from the model: the inertia J (the model's inertias, or a torque scale error, look the
 * same) and the timing, how the torques of samples k..k-3 reach the mechanics over the
 * interval: a delay d [samples] of the torque, linear between samples, the interval's mean
 * torque sum_j w_j(d) T_k-j with (0 <= d <= 1, shifted by whole samples beyond)
 *     w(d) = ((1 - d)^2 / 2, 1/2 + d - d^2, d^2 / 2)
 * and for -1/2 <= d < 0: w = (1/2 - d, 1/2 + d, 0); d = 0 is the trapezoid.
 *
 * Both are learnt from what cannot be a slip: J by momentum balance between quiet spells
 * (|T_e| below quiet_torque for quiet_samples, the wheel settled): the speed at the quiet
 * samples next to a manoeuvre (the last quiet_samples before it, the first after it)
 * regressed on the torque impulse has slope 1 / J, whatever slipped in between; d at
 * manoeuvre onsets (the torque leaves a quiet spell and reaches onset_torque): the speed's
 * first three increments against each d of a grid, log-likelihoods summed over onsets, d
 * their peak, taking effect at the next quiet spell. A manoeuvre's J from the volt-seconds
 * impulse is taken when below the samples' J by at most voltage_agreement. gain_variance:
 * J's variance, d's (through the gain's slope in d) and the shape error model_error.
 *
 * Capacities: the torques T_k..T_k-5 (6), the delay grid (21), the onset's speeds (4) are
 * the Python's fixed sizes. The quiet samples kept (the Python's _recent, at most
 * quiet_samples) are bounded by TP_RIGID_BODY_MAX_QUIET_SAMPLES: a larger quiet_samples is
 * refused by tp_rigid_body_tuning_check (the Python has no upper bound; the controller
 * uses the default 20). */
#ifndef TRACTION_PHYSICS_RIGID_BODY_H
#define TRACTION_PHYSICS_RIGID_BODY_H

#include "errors.h"

#define TP_N_DELAYS 21 /* DELAYS: -0.5 to 2 by 1/8 [samples] */
#define TP_ONSET_INTERVALS 3
#define TP_N_TORQUES (4 + TP_ONSET_INTERVALS - 1)
#define TP_RIGID_BODY_MAX_QUIET_SAMPLES 256
#define TP_RIGID_BODY_STATE_SIZE (8 + TP_N_DELAYS + TP_N_TORQUES) /* RigidBodyModel.STATE_SIZE */

/* d = k / 8, k = -4..16 */
double tp_delay(int k);
/* (w_0, w_1, w_2, w_3): the interval's mean torque is sum w_j T_k-j for delay d */
void tp_timing_weights(double d, double w[4]);

/* RigidBodyTuning (units there) */
typedef struct {
    double quiet_torque;
    int quiet_samples;
    double inertia_sigma, speed_variance, model_error, manoeuvre_speed, onset_torque, voltage_agreement,
        voltage_error;
} RigidBodyTuning;

RigidBodyTuning tp_rigid_body_tuning_default(void); /* 10, 20, 0.15, 1e-6, 0.03, 0.2, 50, 0.03, 0.002 */
/* RigidBodyTuning.__post_init__'s checks and messages, and quiet_samples at most
 * TP_RIGID_BODY_MAX_QUIET_SAMPLES (a capacity of the C) */
int tp_rigid_body_tuning_check(const RigidBodyTuning* t, tp_error* err);

/* Means and co-moments of the two impulses and the speed over a quiet spell (Welford) (_Spell) */
typedef struct {
    int n;
    double mean_impulse, mean_v, mean_omega, c_ii, c_iw, c_vv, c_vw;
} Spell;

/* (impulse, impulse_v, omega) of a quiet sample */
typedef struct {
    double impulse, impulse_v, omega;
} QuietSample;

/* J and d, learnt (RigidBodyModel); has_*: the Python's value is not None */
typedef struct {
    RigidBodyTuning tuning;
    double J_model, inverse_J, inverse_J_var, delay, delay_var;
    int has_pending;
    double pending_delay, pending_var; /* learnt in a manoeuvre, applied at the next quiet spell */
    double scores[TP_N_DELAYS];        /* log-likelihood of each delay, summed over onsets */
    double torques[TP_N_TORQUES];      /* T_k, T_k-1, ... */
    double weights[4];
    double impulse, impulse_v; /* sums of the sampled torques and the volt-second torques times the interval */
    double gain, dt;           /* the last interval's gain and length */
    int quiet_run;             /* consecutive quiet samples */
    int n_recent;              /* the last quiet samples, at most quiet_samples */
    QuietSample recent[TP_RIGID_BODY_MAX_QUIET_SAMPLES];
    int has_before, has_after; /* the last quiet samples before the last manoeuvre, the first after it */
    Spell before, after;
    int has_last_omega;
    double last_omega;
    int n_onset; /* the speeds of an onset being collected (0: none) */
    double onset[TP_ONSET_INTERVALS + 1];
    long long onsets, manoeuvres;
} RigidBodyModel;

/* tuning as checked by tp_rigid_body_tuning_check */
void tp_rigid_body_init(RigidBodyModel* r, double J_model, const RigidBodyTuning* tuning);
double tp_rigid_body_J(const RigidBodyModel* r); /* 1 / inverse_J */
/* the torques are from now on factor times smaller (a new torque scale): J too */
void tp_rigid_body_rescale(RigidBodyModel* r, double factor);
void tp_rigid_body_start(RigidBodyModel* r, double torque);
/* shift in this sample's torque (and the interval's mean torque from the volt-seconds, NAN if
 * unknown); the momentum speed's increment over the interval */
double tp_rigid_body_gain(RigidBodyModel* r, double torque, double dt, double interval_torque);
/* the variance of the last interval's gain (J's, d's and the shape's) */
double tp_rigid_body_gain_variance(const RigidBodyModel* r);
/* the measured speed at the sample gain was last called for; settled: the wheel does not slip */
void tp_rigid_body_observe(RigidBodyModel* r, double omega, int settled, double dt);
/* RigidBodyModel.get_state: TP_RIGID_BODY_STATE_SIZE values */
void tp_rigid_body_get_state(const RigidBodyModel* r, double* values);

#endif
