/* Rotor-flux observer from the measured stator currents (the "current model" of indirect
 * field-oriented drives, Bose 2002, ch. 8), the torque of eq. 3-12, and the torque scale
 * learnt from the drive (flux_observer.py).
 *
 * The rotor equations 2-6, 2-7 involve only the stator current, the rotor speed and the
 * rotor flux: dpsi/dt = (L_m / t_r) i - (1/t_r - j omega_r) psi, omega_r = n_p omega_motor,
 * so the flux follows without the stator voltages, R_s or the leakage inductance (robust
 * where the voltage path is not); a t_r error acts only over intervals of t_r itself, and
 * the learnt inertia absorbs the torque scale error that remains (docs/estimator.md).
 *
 * Exact for currents linear between samples and a speed held over the sample: with
 * z = -(1/t_r - j omega_r), i(s) = i_0 + (i_1 - i_0) s / h,
 *   psi(h) = e^{zh} psi(0) + (L_m / t_r) [i_0 phi_1 + (i_1 - i_0) phi_2 / h]
 *   phi_1 = (e^{zh} - 1) / z,   phi_2 = (e^{zh} - 1 - z h) / z^2
 * The stator equations 2-4, 2-5 give the interval's mean current from its volt-seconds,
 *   int i dt = (b h u_mean + c (1/t_r - j omega_r) h psi_mean - (i_1 - i_0)) / a,
 * and with it the interval's mean torque (interval_torque; rigid_body decides whether the
 * voltage is to be trusted). Complex arithmetic is CPython's (cplx.h). */
#ifndef TRACTION_PHYSICS_FLUX_OBSERVER_H
#define TRACTION_PHYSICS_FLUX_OBSERVER_H

#include "cplx.h"
#include "machine.h"
#include "parameters.h"

/* The current model of eq. 2-6, 2-7, stepped sample by sample (FluxObserver). */
typedef struct {
    double gain, inv_tau_r, k_T, L_m; /* L_m / t_r, 1 / t_r, eq. 3-12's k_T, L_m */
    int pole_pairs;
    MachineCoefficients stator;
    cplx psi, i;
    cplx psi_before, i_before; /* at the start of the last interval */
    int has_key;               /* the cached coefficients are for (key_omega_r, key_h) */
    double key_omega_r, key_h;
    cplx decay, w0, w1; /* e^{zh}, (L_m/t_r) phi_1, (L_m/t_r) phi_2 / h */
} FluxObserver;

void tp_flux_observer_init(FluxObserver* f, const MachineParams* params);
/* the drive magnetised the machine: the steady flux L_m i of a standing current */
void tp_flux_observer_start(FluxObserver* f, double i_alpha, double i_beta);
/* advance the flux over h to the sample where the current is (i_alpha, i_beta) */
void tp_flux_observer_step(FluxObserver* f, double i_alpha, double i_beta, double omega_motor, double h);
/* eq. 3-12 with the estimated flux and the measured current [N.m] */
double tp_flux_observer_torque(const FluxObserver* f, double i_alpha, double i_beta);
/* the mean torque over the last step's interval from its mean stator voltage (eq. 2-4, 2-5
 * integrated, eq. 3-12) [N.m]; omega_motor: the speed at the interval's start */
double tp_flux_observer_interval_torque(const FluxObserver* f, double u_alpha, double u_beta, double omega_motor,
                                        double h);
/* (psi.re, psi.im, i.re, i.im), FluxObserver.get_state */
void tp_flux_observer_get_state(const FluxObserver* f, double* values);

/* The flux observer's torque per torque the drive delivers, learnt from the drive
 * (TorqueScale). Where the command has held steady for steady_samples samples at the
 * adhesion limit (within 1 % of the first, at least least_torque), the ratio of the
 * estimate to the command measures that scale; it is averaged with the weight rate a
 * sample. The estimator divides its torques by it. The Python keeps the last
 * steady_samples commands and this sample's (steady_samples + 1 entries at most):
 * commands[], held[] (0: None, not held at the adhesion limit), oldest first. */
#define TP_TORQUE_SCALE_STEADY_SAMPLES 3
typedef struct {
    double value, rate, least_torque;
    int count;
    double commands[TP_TORQUE_SCALE_STEADY_SAMPLES + 1];
    int held[TP_TORQUE_SCALE_STEADY_SAMPLES + 1];
} TorqueScale;

/* TorqueScale() with its defaults: 3 steady samples, rate 0.02, least_torque 50 N.m */
void tp_torque_scale_init(TorqueScale* s);
/* this sample's torque estimate (as the observer gives it) and command, held at the
 * adhesion limit or not; returns the factor the scale moved by */
double tp_torque_scale_observe(TorqueScale* s, double estimate, double command, int held);

#endif
