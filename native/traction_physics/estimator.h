/* Extended Kalman filter of section 3.1 (estimator.py): creepage, creep force and friction
 * from the motor's voltages, currents and speed.
 *
 * State (a variant of eq. 3-3): x = [i_alpha, i_beta, psi_alpha, psi_beta, omega_motor,
 * omega_roller, F, mu0]. Measurements z = [i_alpha, i_beta, omega_motor] (eq. 3-4) and the
 * creep-law pseudo-measurement 0 = F - F_Polach(gamma(omega_motor, omega_roller), mu0)
 * (eq. 2-8 to 2-12); the measured stator voltages are the machine model's inputs.
 *
 * Prediction (eq. 3-5, 3-6): the machine by its exact zero-order-hold solution, the speeds by
 * eq. 2-1 and 2-3 with the trapezoidal means of torque and force, the force following the torque
 * in the ratio of the inertias while the contact adheres, mu0 a random walk (its variance capped).
 * Correction (eq. 3-7 to 3-9): the three measurements as one 3x3 batch, then the pseudo-measurement
 * (a scalar), each with the optimal gain and P -= K (P H^T)^T; P made exactly symmetric every
 * TP_EKF_SYMMETRISE_EVERY samples; an innovation gate raises the force's variance when a slip
 * begins or ends, and a saturation gate lets the creep law move mu0 only where the contact is
 * saturated with confidence.
 *
 * Where the Python multiplies matrices with numpy (F P F^T, P H^T, the 3x3 batch's gain), this
 * writes plain loops summing in ascending order: numpy's BLAS may use FMA and another order, so
 * those values may differ from the Python's in the last bits. Everything else is the Python's
 * arithmetic, operation by operation.
 *
 * Plain data (no pointers): an ExtendedKalmanFilter may be copied byte-wise. */
#ifndef TRACTION_PHYSICS_ESTIMATOR_H
#define TRACTION_PHYSICS_ESTIMATOR_H

#include "machine.h"
#include "parameters.h"
#include "polach.h"

#define TP_EKF_N 8             /* N, the states */
#define TP_EKF_F_STATE 6       /* F_STATE */
#define TP_EKF_MU0_STATE 7     /* MU0_STATE */
#define TP_EKF_SYMMETRISE_EVERY 64
/* STATE_SIZE of get_state: x, P (row by row), the episode peak and the sample count */
#define TP_EKF_STATE_SIZE (TP_EKF_N + TP_EKF_N * TP_EKF_N + 2)

/* Noise covariances of the filter, per sample (diagonal), and its safeguards (EkfTuning):
 * q: process noise variances of the eight states; r: measurement noise variances of i_alpha,
 * i_beta [A^2] and omega_motor [(rad/s)^2]; r_creep_law: variance of the creep-law
 * pseudo-measurement [N^2]; p0: initial state variances; mu0_start: the friction assumed before
 * any slip is seen; mu0_range: the bounds the estimate is kept in; mu0_variance_max: the cap of
 * mu0's variance (unobservable in adhesion); saturation_gate: the creep law may move mu0 only
 * where Polach's epsilon (eq. 2-9) at the creepage's lower bound |gamma| - gate_sigmas sigma_gamma
 * exceeds it, and only while the creepage is at least half its peak of the current slip episode;
 * innovation_gate: the motor speed's normalised innovation squared above which the force's
 * variance is raised just enough to explain the innovation. */
typedef struct {
    double q[TP_EKF_N];
    double r[3];
    double r_creep_law;
    double p0[TP_EKF_N];
    double mu0_start;
    double mu0_range[2];
    double mu0_variance_max;
    double saturation_gate;
    double gate_sigmas;
    double innovation_gate;
} EkfTuning;

/* What the filter knows after a correction (Estimates). */
typedef struct {
    double T_e;          /* eq. 3-12 with the measured currents and the estimated flux [N.m] */
    double creepage;     /* eq. 2-12 from the estimated speeds [1] */
    double creep_force;  /* eq. 2-8 per wheel [N] */
    double mu;           /* eq. 2-10 at the estimated slip velocity [1] */
    double mu0;          /* friction coefficient [1] */
    double omega_roller; /* [rad/s] */
} Estimates;

/* x / P: the prior after predict, the posterior after update. The filter's own model (machine,
 * rig, contact; Table 1 as its friction family) is kept by value. */
typedef struct {
    MachineParams machine_params;
    RigParams rig;
    ContactParams contact;
    EkfTuning tuning;
    MachineCoefficients k;
    double kF;                     /* omega_motor per wheel surface speed */
    double motor_per_force;        /* eq. 2-1 */
    double roller_per_force;       /* eq. 2-3 */
    double force_per_torque_stuck; /* force per torque while the contact adheres */
    double J_eqv;
    CreepLaw law;
    FrictionInterpolation friction;
    int has_force_column; /* a prediction has set force_column (Python: _force_column not None) */
    double force_column[TP_EKF_N];
    int has_posterior_mu; /* mu of estimates at the current posterior (Python: _posterior_mu not None) */
    double posterior_mu;
    double x[TP_EKF_N];
    double P[TP_EKF_N][TP_EKF_N];
    double episode_peak; /* largest |creepage| of the current slip episode */
    double samples;      /* corrections so far (an integer; double as get_state gives it) */
} ExtendedKalmanFilter;

/* EkfTuning() */
EkfTuning tp_ekf_tuning_default(void);
/* EkfTuning's checks: 0, or -1 with the ParameterError of EkfTuning.__post_init__ */
int tp_ekf_tuning_check(const EkfTuning* t, tp_error* err);

/* ExtendedKalmanFilter(machine, rig, contact, tuning) with Table 1: checks the four (each
 * dataclass's own checks), then x = 0, P = diag(p0). Returns 0, or -1 (ParameterError). */
int tp_ekf_init(ExtendedKalmanFilter* ekf, const MachineParams* machine, const RigParams* rig,
                const ContactParams* contact, const EkfTuning* tuning, tp_error* err);
/* start: the drive's flux, no slip, no force, mu0_start; P = diag(p0) */
void tp_ekf_start(ExtendedKalmanFilter* ekf, double i_alpha, double i_beta, double psi_alpha, double psi_beta,
                  double omega_motor);
/* predict: eq. 3-5, 3-6 over h with the voltages held, mu0's variance capped. Returns 0, or -1
 * (ParameterError of the friction condition: mu0 of the state not a number) */
int tp_ekf_predict(ExtendedKalmanFilter* ekf, double u_alpha, double u_beta, double h, tp_error* err);
/* update: the measurements, then the creep-law pseudo-measurement (eq. 3-7 to 3-9). 0 or -1 as predict */
int tp_ekf_update(ExtendedKalmanFilter* ekf, double i_alpha, double i_beta, double omega_motor, tp_error* err);
/* estimates at the posterior, with the measured currents (and keeps mu for the next prediction). 0 or -1 */
int tp_ekf_estimates(ExtendedKalmanFilter* ekf, double i_alpha, double i_beta, Estimates* out, tp_error* err);
/* whether x, P and the episode peak are all finite (numpy's sum of x and P, plus the peak, is finite) */
int tp_ekf_is_finite(const ExtendedKalmanFilter* ekf);
/* get_state: TP_EKF_STATE_SIZE values: x, P row by row, the episode peak, the sample count */
void tp_ekf_get_state(const ExtendedKalmanFilter* ekf, double* values);
/* set_state from get_state's values. Returns 0, or -1 (ValueError / OverflowError as Python's int())
 * for a sample count that is not finite (nothing changed then) */
int tp_ekf_set_state(ExtendedKalmanFilter* ekf, const double* values, tp_error* err);

#endif
