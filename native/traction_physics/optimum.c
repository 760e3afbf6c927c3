#include "unfused.h" /* first: no fused multiply-add in this file */

#include "optimum.h"

#include <math.h>

#include "polach.h"
#include "elementary.h"

/* np.sign for a float: -1, 0 or 1 (NaN for NaN) */
static double np_sign(double v)
{
    if (v > 0.0) return 1.0;
    if (v < 0.0) return -1.0;
    return v; /* 0.0, -0.0 (np.sign gives 0.0 for both: only added to, below) or NaN */
}

/* np.maximum: NaN if either is NaN */
static double np_maximum(double a, double b)
{
    if (isnan(a) || isnan(b)) return a + b;
    return a >= b ? a : b;
}

/* A faithful port (FAITHFUL PORT: tests/architecture/test_sizes.py lets it run over 60 lines): scipy's
 * _minimize_scalar_bounded statement by statement, one function as scipy has it, so that a
 * reader can hold the two side by side and its iterates stay scipy's (tests/controller/test_native_optimum.py). */
int tp_minimize_scalar_bounded(tp_scalar_function func, const void* context, double x1, double x2, double xatol,
                               int maxiter, TpBoundedResult* result, tp_error* err)
{
    const int maxfun = maxiter;
    if (!(isfinite(x1) && isfinite(x2))) return tp_fail(err, "ValueError", "Optimization bounds must be finite scalars.");
    if (x1 > x2) return tp_fail(err, "ValueError", "The lower bound exceeds the upper bound.");

    int flag = 0;
    const double sqrt_eps = sqrt(2.2e-16);
    const double golden_mean = 0.5 * (3.0 - sqrt(5.0));
    double a = x1, b = x2;
    double fulc = a + golden_mean * (b - a);
    double nfc = fulc, xf = fulc;
    double rat = 0.0, e = 0.0;
    double x = xf;
    double fx = func(x, context);
    int num = 1;
    double fu = INFINITY;

    double ffulc = fx, fnfc = fx;
    double xm = 0.5 * (a + b);
    double tol1 = sqrt_eps * fabs(xf) + xatol / 3.0;
    double tol2 = 2.0 * tol1;

    while (fabs(xf - xm) > (tol2 - 0.5 * (b - a))) {
        int golden = 1;
        /* check for parabolic fit */
        if (fabs(e) > tol1) {
            golden = 0;
            double r = (xf - nfc) * (fx - ffulc);
            double q = (xf - fulc) * (fx - fnfc);
            double p = (xf - fulc) * q - (xf - nfc) * r;
            q = 2.0 * (q - r);
            if (q > 0.0) p = -p;
            q = fabs(q);
            r = e;
            e = rat;

            /* check for acceptability of parabola */
            if ((fabs(p) < fabs(0.5 * q * r)) && (p > q * (a - xf)) && (p < q * (b - xf))) {
                rat = (p + 0.0) / q;
                x = xf + rat;
                if (((x - a) < tol2) || ((b - x) < tol2)) {
                    const double si = np_sign(xm - xf) + ((xm - xf) == 0 ? 1.0 : 0.0);
                    rat = tol1 * si;
                }
            } else { /* do a golden-section step */
                golden = 1;
            }
        }

        if (golden) { /* do a golden-section step */
            if (xf >= xm) e = a - xf;
            else e = b - xf;
            rat = golden_mean * e;
        }

        const double si = np_sign(rat) + (rat == 0 ? 1.0 : 0.0);
        x = xf + si * np_maximum(fabs(rat), tol1);
        fu = func(x, context);
        num += 1;

        if (fu <= fx) {
            if (x >= xf) a = xf;
            else b = xf;
            fulc = nfc, ffulc = fnfc;
            nfc = xf, fnfc = fx;
            xf = x, fx = fu;
        } else {
            if (x < xf) a = x;
            else b = x;
            if ((fu <= fnfc) || (nfc == xf)) {
                fulc = nfc, ffulc = fnfc;
                nfc = x, fnfc = fu;
            } else if ((fu <= ffulc) || (fulc == xf) || (fulc == nfc)) {
                fulc = x, ffulc = fu;
            }
        }

        xm = 0.5 * (a + b);
        tol1 = sqrt_eps * fabs(xf) + xatol / 3.0;
        tol2 = 2.0 * tol1;

        if (num >= maxfun) {
            flag = 1;
            break;
        }
    }

    if (isnan(xf) || isnan(fx) || isnan(fu)) flag = 2;

    result->x = xf;
    result->fun = fx;
    result->status = flag;
    result->nfev = num;
    return 0;
}

/* The creep curve searched: the arguments of polach_force but gamma */
typedef struct {
    const PolachCondition* cond;
    const ContactParams* contact;
    double F_N, V;
} CurveAt;

/* force(log_gamma) of optimum_creepage: eq. 2-8 at gamma = tpm_exp(log_gamma) */
static double force(double log_gamma, const CurveAt* curve)
{
    return tp_polach_force(curve->cond, curve->contact, curve->F_N, tpm_exp(log_gamma), curve->V);
}

/* the minimiser's function: -force(x) */
static double negative_force(double log_gamma, const void* context)
{
    return -force(log_gamma, (const CurveAt*)context);
}

#define GRID_INTERVALS 400

int tp_optimum_creepage(const PolachCondition* cond, const ContactParams* contact, double F_N, double V,
                        double gamma_max, double* gamma_opt, double* F_max, tp_error* err)
{
    char text[40];
    if (!(V > 0))
        return tp_fail(err, "ParameterError", "optimum_creepage needs forward speed V > 0 m/s, got %s",
                       tp_repr(V, text, sizeof text));
    if (!(0 < gamma_max && gamma_max <= 2))
        return tp_fail(err, "ParameterError", "optimum_creepage needs 0 < gamma_max <= 2, got %s",
                       tp_repr(gamma_max, text, sizeof text));
    const CurveAt curve = {cond, contact, F_N, V};
    const double lo = tpm_log(1e-6), hi = tpm_log(gamma_max);
    const int n = GRID_INTERVALS;
    double grid[GRID_INTERVALS + 1];
    for (int k = 0; k <= n; ++k) grid[k] = lo + (hi - lo) * (double)k / (double)n;
    /* max(range(n + 1), key=...): the first k of the largest force (a later one only if larger) */
    int k_best = 0;
    double best = force(grid[0], &curve);
    for (int k = 1; k <= n; ++k) {
        const double f = force(grid[k], &curve);
        if (f > best) best = f, k_best = k;
    }
    if (k_best == n) {
        *gamma_opt = gamma_max;
        *F_max = force(hi, &curve);
        return 0;
    }
    TpBoundedResult result;
    if (tp_minimize_scalar_bounded(negative_force, &curve, grid[k_best - 1 > 0 ? k_best - 1 : 0], grid[k_best + 1],
                                   1e-10, 500, &result, err))
        return -1;
    *gamma_opt = tpm_exp(result.x);
    *F_max = -result.fun;
    return 0;
}
