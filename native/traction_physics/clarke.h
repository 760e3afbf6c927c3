/* Phase (a, b, c) <-> stationary (alpha, beta) transforms, amplitude invariant (clarke.py). */
#ifndef TRACTION_PHYSICS_CLARKE_H
#define TRACTION_PHYSICS_CLARKE_H

/* Clarke transform: (2/3)(x_a - (x_b + x_c)/2), (x_b - x_c)/sqrt(3) */
void tp_abc_to_alpha_beta(double x_a, double x_b, double x_c, double* x_alpha, double* x_beta);
/* Inverse Clarke transform (zero sequence zero) */
void tp_alpha_beta_to_abc(double x_alpha, double x_beta, double* x_a, double* x_b, double* x_c);
/* Stationary -> synchronous frame at angle theta (given as cos, sin) */
void tp_park(double x_alpha, double x_beta, double cos_t, double sin_t, double* x_d, double* x_q);
/* Synchronous -> stationary frame */
void tp_inverse_park(double x_d, double x_q, double cos_t, double sin_t, double* x_alpha, double* x_beta);

#endif
