/* The elementary functions the physics calls, computed by the project itself and not by the
 * platform's C library, so that every platform and CPU gives the same bits, and the same as the
 * Python reference (traction_physics/elementary.py, where the algorithms and the reasons are
 * written; elementary.c follows it operation for operation). */
#ifndef TRACTION_PHYSICS_ELEMENTARY_H
#define TRACTION_PHYSICS_ELEMENTARY_H

double tpm_exp(double x);   /* e^x; 0 at and below -746, inf above 709.782712893384 */
double tpm_log(double x);   /* natural logarithm; -inf at 0, NaN below */
double tpm_sin(double x);   /* |x| < TP_TRIG_LIMIT, NaN beyond */
double tpm_cos(double x);
void tpm_cos_sin(double x, double* cos_x, double* sin_x); /* both, from one reduction */
double tpm_atan(double x);

/* sin and cos are defined for |x| below 2^20 pi/2 */
#define TP_TRIG_LIMIT 1647099.3291652855

/* x^2 as one rounded product, for the Python's square() (elementary.py): Python's x ** 2 calls
 * the C library's pow, which is not correctly rounded, so the Python writes square(x) instead */
static inline double tpm_square(double x) { return x * x; }

#endif
