/* The optimum creepage of a friction condition (polach.py's optimum_creepage) and the
 * bounded scalar minimiser it refines with: scipy.optimize.minimize_scalar(method="bounded"),
 * i.e. scipy's _minimize_scalar_bounded (fminbound: Brent's golden section with parabolic
 * steps), ported statement by statement so that its iterates are scipy's. Runs at start-up. */
#ifndef TRACTION_PHYSICS_OPTIMUM_H
#define TRACTION_PHYSICS_OPTIMUM_H

#include "parameters.h"

/* What _minimize_scalar_bounded returns: x (xf), fun (f at x), status (0 found, 1 maxfun
 * reached, 2 a NaN met) and the number of function evaluations. */
typedef struct {
    double x, fun;
    int status, nfev;
} TpBoundedResult;

/* The function minimised: f(x, context); context is the caller's (no state is kept here). */
typedef double (*tp_scalar_function)(double x, const void* context);

/* scipy.optimize._optimize._minimize_scalar_bounded(func, (x1, x2), xatol=xatol, maxiter=maxiter):
 * at most maxiter evaluations. Returns 0, or -1 (ValueError, scipy's message) for bounds that are
 * not finite or in the wrong order. */
int tp_minimize_scalar_bounded(tp_scalar_function func, const void* context, double x1, double x2, double xatol,
                               int maxiter, TpBoundedResult* result, tp_error* err);

/* optimum_creepage(cond, contact, F_N, V, gamma_max): the creepage gamma_opt > 0 that maximises
 * eq. 2-8 at forward speed V (a 401-point logarithmic grid on [1e-6, gamma_max], then the bounded
 * minimiser with xatol 1e-10 between the best point's neighbours; gamma_max itself if the curve
 * still rises there) and that peak force. Returns 0, or -1 (ParameterError) for V not > 0 or
 * gamma_max not in (0, 2]. At most 401 + 500 force evaluations. */
int tp_optimum_creepage(const PolachCondition* cond, const ContactParams* contact, double F_N, double V,
                        double gamma_max, double* gamma_opt, double* F_max, tp_error* err);

#endif
