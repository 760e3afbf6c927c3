#include "unfused.h" /* first: no fused multiply-add in this file */

#include "clarke.h"

#include <math.h>

void tp_abc_to_alpha_beta(double x_a, double x_b, double x_c, double* x_alpha, double* x_beta)
{
    const double inv_sqrt3 = 1.0 / sqrt(3.0);
    *x_alpha = (2.0 * x_a - x_b - x_c) / 3.0;
    *x_beta = (x_b - x_c) * inv_sqrt3;
}

void tp_alpha_beta_to_abc(double x_alpha, double x_beta, double* x_a, double* x_b, double* x_c)
{
    const double sqrt3_2 = sqrt(3.0) / 2.0;
    *x_a = x_alpha;
    *x_b = -0.5 * x_alpha + sqrt3_2 * x_beta;
    *x_c = -0.5 * x_alpha - sqrt3_2 * x_beta;
}

void tp_park(double x_alpha, double x_beta, double cos_t, double sin_t, double* x_d, double* x_q)
{
    *x_d = cos_t * x_alpha + sin_t * x_beta;
    *x_q = -sin_t * x_alpha + cos_t * x_beta;
}

void tp_inverse_park(double x_d, double x_q, double cos_t, double sin_t, double* x_alpha, double* x_beta)
{
    *x_alpha = cos_t * x_d - sin_t * x_q;
    *x_beta = sin_t * x_d + cos_t * x_q;
}
