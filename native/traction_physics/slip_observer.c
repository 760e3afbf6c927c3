#include "unfused.h" /* first: no fused multiply-add in this file */

#include "slip_observer.h"

#include <math.h>

#include "pyfloat.h"
#include "elementary.h"

#define N TP_SLIP_N
#define C TP_SLIP_C
#define S TP_SLIP_S
#define MU0 TP_SLIP_MU0


/* out = A B, the sum over k ascending (numpy's @ may go through BLAS: last bits may differ) */
static void mat_mul(double A[N][N], double B[N][N], double out[N][N])
{
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) out[i][j] = A[i][0] * B[0][j] + A[i][1] * B[1][j] + A[i][2] * B[2][j];
}

/* out = A B^T */
static void mat_mul_transposed(double A[N][N], double B[N][N], double out[N][N])
{
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) out[i][j] = A[i][0] * B[j][0] + A[i][1] * B[j][1] + A[i][2] * B[j][2];
}

/* A P A^T */
static void congruence(double A[N][N], double P[N][N], double out[N][N])
{
    double AP[N][N];
    mat_mul(A, P, AP);
    mat_mul_transposed(AP, A, out);
}

SlipObserverTuning tp_slip_observer_tuning_default(void)
{
    const SlipObserverTuning t = {1e-8, 0.0, 1e-6, 1e-6, 1e-6, 0.55, 0.2, 0.01, 1.0, 0.02,
                                  0.02, 10.0, 0.5, 3.0, 9.0, 0.25};
    return t;
}

int tp_slip_observer_tuning_check(const SlipObserverTuning* t, tp_error* err)
{
    char text[40], other[40];
    if (!(isfinite(t->momentum_error) && t->momentum_error >= 0))
        return tp_fail(err, "ParameterError", "SlipObserverTuning.momentum_error must be >= 0, got %s",
                       tp_repr(t->momentum_error, text, sizeof text));
    static const char* const names[] = {"q_momentum", "q_slip", "q_mu0", "r_speed", "mu0_std", "mu0_relax_time",
                                        "mu0_hold", "idle_torque", "driven_share", "saturation_eps",
                                        "innovation_gate", "refit_std"};
    const double values[] = {t->q_momentum, t->q_slip, t->q_mu0, t->r_speed, t->mu0_std, t->mu0_relax_time,
                             t->mu0_hold, t->idle_torque, t->driven_share, t->saturation_eps,
                             t->innovation_gate, t->refit_std};
    for (int k = 0; k < 12; ++k)
        if (!(isfinite(values[k]) && values[k] > 0))
            return tp_fail(err, "ParameterError", "SlipObserverTuning.%s must be > 0, got %s", names[k],
                           tp_repr(values[k], text, sizeof text));
    if (!(0 < t->mu0_lo && t->mu0_lo < t->mu0_hi))
        return tp_fail(err, "ParameterError",
                       "SlipObserverTuning.mu0_range must satisfy 0 < low < high, got (%s, %s)",
                       tp_repr(t->mu0_lo, text, sizeof text), tp_repr(t->mu0_hi, other, sizeof other));
    if (!(t->mu0_lo <= t->mu0_start && t->mu0_start <= t->mu0_hi))
        return tp_fail(err, "ParameterError", "SlipObserverTuning.mu0_start must lie in mu0_range, got %s",
                       tp_repr(t->mu0_start, text, sizeof text));
    return 0;
}

int tp_slip_observer_init(SlipObserver* o, const RigParams* rig, const ContactParams* contact, double h,
                          const SlipObserverTuning* tuning, tp_error* err)
{
    char text[40];
    if (!(isfinite(h) && h > 0))
        return tp_fail(err, "ParameterError", "SlipObserver.h must be > 0 s, got %s", tp_repr(h, text, sizeof text));
    o->rig = *rig;
    o->contact = *contact;
    o->h = h;
    o->tuning = *tuning;
    o->J = tp_rig_J_total(rig);
    o->rho = tp_rig_J_eqv(rig) / tp_rig_J_total(rig);
    o->k = 2.0 * rig->R_wheel / rig->gear_ratio; /* torque at the motor per creep force, both wheels */
    o->surface = rig->R_wheel / rig->gear_ratio; /* wheel surface speed per motor speed [m] */
    o->roller_per_R = rig->R_wheel / (rig->gear_ratio * rig->R_roller); /* omega_roller per omega_R */
    tp_creep_law_init(&o->law, contact, rig->F_N);
    tp_friction_interpolation_init(&o->friction, TP_TABLE1_BY_MU0, TP_TABLE1_SIZE);
    o->eps_scale = tp_contact_stiffness(contact) / rig->F_N;
    o->speed_floor = contact->creep_speed_floor;
    o->H[0] = 1.0;
    o->H[1] = 1.0 - o->rho;
    o->H[2] = 0.0;
    o->H_reference[0] = 1.0; /* a measured roller speed, omega_R */
    o->H_reference[1] = -o->rho;
    o->H_reference[2] = 0.0;
    for (int i = 0; i < N; ++i) {
        o->record.start[i] = 0.0;
        for (int j = 0; j < N; ++j) o->record.P[i][j] = 0.0;
    }
    o->record.gain = o->record.dt = o->record.gain_variance = o->record.torque = 0.0;
    for (int k = 0; k < TP_SLIP_WINDOW; ++k) {
        o->history[k].record = o->record;
        o->history[k].z = o->history[k].normalised = 0.0;
    }
    tp_slip_observer_reset(o, 0.0);
    return 0;
}

void tp_slip_observer_reset(SlipObserver* o, double omega_motor)
{
    const SlipObserverTuning* t = &o->tuning;
    o->x[C] = omega_motor;
    o->x[S] = 0.0;
    o->x[MU0] = t->mu0_start;
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) o->P[i][j] = 0.0;
    o->P[C][C] = t->r_speed;
    o->P[S][S] = t->q_slip;
    o->P[MU0][MU0] = tpm_square(t->mu0_std);
    o->gain = 0.0;
    o->dt = o->h;
    o->n_history = 0;
    o->replaying = 0;
    o->innovation = 0.0;
    o->innovation_std = sqrt(t->r_speed);
    o->refitted = 0;
    o->driven = 0;
    o->unobserved = INFINITY;
}

/* ---- geometry of the slip -------------------------------------------------------- */
/* (dv = v_roller - v_wheel, V of eq. 2-11, dV/ds) for the state [m/s, m/s, m] */
static void speeds(const SlipObserver* o, double omega_c, double s, double* dv, double* V, double* dV_ds)
{
    *dv = -o->surface * s;
    *V = o->surface * (omega_c + (0.5 - o->rho) * s); /* eq. 2-11 */
    *dV_ds = o->surface * (0.5 - o->rho);
}

void tp_slip_observer_force(SlipObserver* o, double omega_c, double s, double mu0, double out[4])
{
    double dv, V, dV_ds, F, F_dv, F_V, F_mu0;
    speeds(o, omega_c, s, &dv, &V, &dV_ds);
    const PolachCondition cond = tp_friction_interpolation(&o->friction, mu0);
    tp_creep_law_partials(&o->law, &cond, dv, V, &F, &F_dv, &F_V, &F_mu0); /* eq. 2-8 to 2-11 */
    out[0] = F;
    out[1] = F_V * o->surface;
    out[2] = -o->surface * F_dv + F_V * dV_ds;
    out[3] = F_mu0;
}

double tp_slip_observer_epsilon(const SlipObserver* o, double omega_c, double s, double mu0)
{
    double dv, V, dV_ds;
    speeds(o, omega_c, s, &dv, &V, &dV_ds);
    return o->eps_scale * fabs(dv) / py_max(fabs(V), o->speed_floor) / mu0; /* eq. 2-9 */
}

/* ---- prediction, eq. 3-5 and 3-6 ------------------------------------------------ */
/* The root of g(s) = s + c F(s) - target, Newton from the slip at the sample's start, kept inside
 * the bracket of the root (g is increasing wherever c |dF/ds| < 1); at most NEWTON_ITERATIONS. */
static double slip_root(SlipObserver* o, double omega_c, double s0, double target, double mu0, double c)
{
    double lo = -INFINITY, hi = INFINITY;
    double s = s0;
    for (int k = 0; k < TP_SLIP_NEWTON_ITERATIONS; ++k) {
        double f[4];
        tp_slip_observer_force(o, omega_c, s, mu0, f);
        const double g = s + c * f[0] - target;
        if (g > 0.0) hi = s;
        else lo = s;
        const double step = g / (1.0 + c * f[2]);
        double s_new = s - step;
        if (!(lo < s_new && s_new < hi)) /* Newton left the bracket: bisect it (or widen it) */
            s_new = isinf(lo) || isinf(hi) ? s - 2.0 * step : 0.5 * (lo + hi);
        if (fabs(s_new - s) <= 1e-12 * (1.0 + fabs(s))) return s_new;
        s = s_new;
    }
    return s;
}

/* (omega_c, s) after the interval from state x with friction mu0 (eq. 3-5), and the stiffness c
 * of the slip equation: omega_c gains a; backward Euler of ds/dt = T/(rho J) - k F/(rho (1 - rho) J):
 * s1 + c F(s1) = s0 + a / rho */
static void propagate(SlipObserver* o, const double* x, double mu0, double gain, double dt, double* omega_c,
                      double* s1, double* c)
{
    const double rho = o->rho;
    *c = dt * o->k / (rho * (1.0 - rho) * o->J);
    *omega_c = x[C] + gain;                                               /* eq. 3-5 */
    *s1 = slip_root(o, *omega_c, x[S], x[S] + gain / rho, mu0, *c);       /* eq. 3-5 */
}

/* The share of the way back to the friction prior this interval: 1 - e^{-dt/tau} once the friction
 * has been unobservable (eps below saturation_eps, or idle) for mu0_hold, else 0. */
static double relaxation(SlipObserver* o, double omega_c, double s, double mu0, int idle)
{
    if (!idle && tp_slip_observer_epsilon(o, omega_c, s, mu0) >= o->tuning.saturation_eps) {
        o->unobserved = 0.0;
        return 0.0;
    }
    o->unobserved += o->dt;
    if (o->unobserved < o->tuning.mu0_hold) return 0.0;
    return 1.0 - tpm_exp(-o->dt / o->tuning.mu0_relax_time);
}

void tp_slip_observer_predict(SlipObserver* o, double gain, double dt, double gain_variance, double torque)
{
    const SlipObserverTuning* t = &o->tuning;
    const double rho = o->rho;
    o->gain = gain;
    o->dt = dt;
    /* what the onset test may replay: the posterior this prediction starts from */
    SlipRecord* r = &o->record;
    for (int i = 0; i < N; ++i) {
        r->start[i] = o->x[i];
        for (int j = 0; j < N; ++j) r->P[i][j] = o->P[i][j];
    }
    r->gain = gain;
    r->dt = dt;
    r->gain_variance = gain_variance;
    r->torque = torque;
    const double x[N] = {o->x[0], o->x[1], o->x[2]};
    const double mu0 = py_min(py_max(x[MU0], t->mu0_lo), t->mu0_hi);
    double omega_c, s1, c, f[4];
    propagate(o, x, mu0, o->gain, o->dt, &omega_c, &s1, &c);
    tp_slip_observer_force(o, omega_c, s1, mu0, f);
    const double F_c = f[1], F_s = f[2], F_mu0 = f[3];
    const double D = 1.0 / (1.0 + c * F_s);
    o->driven = fabs(torque) >= t->idle_torque &&
                (1.0 - rho) * fabs(torque) / o->k >= t->driven_share * mu0 * o->rig.F_N;
    const double relax = relaxation(o, omega_c, s1, mu0, !o->driven);
    o->x[C] = omega_c;
    o->x[S] = s1;
    o->x[MU0] = mu0 + relax * (t->mu0_start - mu0);
    double Fm[N][N] = {{1.0, 0.0, 0.0}, /* the Jacobian of the prediction */
                             {-c * F_c * D, D, -c * F_mu0 * D},
                             {0.0, 0.0, 1.0 - relax}};
    double P[N][N];
    congruence(Fm, o->P, P); /* eq. 3-6 */
    /* an error of the gain moves omega_c by itself and s by it / rho (through the slip
     * equation's relaxation D): one noise, correlated */
    const double g_var = gain_variance + tpm_square(t->momentum_error * gain);
    P[C][C] += t->q_momentum + g_var;
    P[C][S] += g_var * D / rho;
    P[S][C] += g_var * D / rho;
    P[S][S] += t->q_slip + g_var * tpm_square(D / rho);
    /* mu0: a random walk, and while it relaxes an Ornstein-Uhlenbeck process whose stationary
     * variance is the prior's (friction unobservable: back to the prior) */
    P[MU0][MU0] += t->q_mu0 + relax * (2.0 - relax) * tpm_square(t->mu0_std);
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) o->P[i][j] = P[i][j];
}

/* ---- correction, eq. 3-7 to 3-9 ------------------------------------------------- */
/* (z - H x, H P H^T + R) of the measurement z = H x of variance R */
static void innovation(const SlipObserver* o, double z, const double* H, double R, double* residual, double* S_var)
{
    const double Hx = H[0] * o->x[0] + H[1] * o->x[1] + H[2] * o->x[2];
    double HP[N];
    for (int j = 0; j < N; ++j) HP[j] = H[0] * o->P[0][j] + H[1] * o->P[1][j] + H[2] * o->P[2][j];
    *residual = z - Hx;
    *S_var = (HP[0] * H[0] + HP[1] * H[1] + HP[2] * H[2]) + R;
}

/* The EKF correction proper (eq. 3-7 to 3-9) of the measurement z = H x of variance R (the motor
 * speed: o->H, tuning.r_speed) */
static void correct(SlipObserver* o, double z, const double* H, double R)
{
    const SlipObserverTuning* t = &o->tuning;
    double (*P)[N] = o->P;
    double* x = o->x;
    double residual, S_var;
    innovation(o, z, H, R, &residual, &S_var);
    if (residual * residual > t->innovation_gate * S_var) {
        /* the model missed this sample: raise a variance just enough to explain it. Driven, the
         * slip's (the friction moved); idle, the momentum's: a wheel without torque re-adheres
         * within samples, so a lasting miss is the torque integral's error, not a slip */
        const double excess = residual * residual / t->innovation_gate - S_var;
        if (fabs(o->record.torque) < t->idle_torque) P[C][C] += excess;
        else P[S][S] += excess / tpm_square(H[S]); /* the Python's square(float(H[S])) */
        innovation(o, z, H, R, &residual, &S_var);
    }
    double PHt[N], K[N];
    for (int i = 0; i < N; ++i) PHt[i] = P[i][0] * H[0] + P[i][1] * H[1] + P[i][2] * H[2];
    for (int i = 0; i < N; ++i) K[i] = PHt[i] / S_var; /* eq. 3-7 */
    if (o->driven || o->replaying) {
        for (int i = 0; i < N; ++i)
            for (int j = 0; j < N; ++j) P[i][j] -= K[i] * PHt[j]; /* eq. 3-9 */
    } else { /* mu0 a consider state: not corrected; P by the Joseph form for the gain used */
        K[MU0] = 0.0;
        double A[N][N], APA[N][N];
        for (int i = 0; i < N; ++i)
            for (int j = 0; j < N; ++j) A[i][j] = (i == j ? 1.0 : 0.0) - K[i] * H[j];
        congruence(A, P, APA);
        for (int i = 0; i < N; ++i)
            for (int j = 0; j < N; ++j) P[i][j] = APA[i][j] + R * (K[i] * K[j]);
    }
    for (int i = 0; i < N; ++i) x[i] += K[i] * residual; /* eq. 3-8 */
    double sym[N][N];                                     /* P = (P + P^T) / 2 */
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) sym[i][j] = P[i][j] + P[j][i];
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) P[i][j] = sym[i][j] * 0.5;
    x[MU0] = py_min(py_max(x[MU0], t->mu0_lo), t->mu0_hi);
    o->innovation = residual;
    o->innovation_std = sqrt(S_var);
}

/* The longest window of the last samples whose normalised innovations sum beyond
 * sqrt(innovation_gate) sqrt(its length), and that started in adhesion; 0 if none. */
static int suspicious_window(const SlipObserver* o)
{
    const double limit = sqrt(o->tuning.innovation_gate);
    double total = 0.0;
    int found = 0;
    for (int j = 1; j <= o->n_history; ++j) {
        const SlipHistoryEntry* e = &o->history[o->n_history - j];
        total += e->normalised;
        if (fabs(total) > limit * sqrt(j) &&
            tp_slip_observer_epsilon(o, e->record.start[C], e->record.start[S], e->record.start[MU0]) <
                o->tuning.saturation_eps)
            found = j;
    }
    return found;
}

/* the squared normalised residuals of the window's speeds, the slip and momentum speed
 * propagated from the window's first posterior with friction mu0 */
static double window_cost(SlipObserver* o, const SlipHistoryEntry* window, int n, double mu0)
{
    double x[N] = {window[0].record.start[0], window[0].record.start[1], window[0].record.start[2]};
    double total = 0.0;
    for (int k = 0; k < n; ++k) {
        const SlipRecord* r = &window[k].record;
        double omega_c, s1, c;
        propagate(o, x, mu0, r->gain, r->dt, &omega_c, &s1, &c);
        x[C] = omega_c;
        x[S] = s1;
        x[MU0] = mu0;
        const double variance = o->tuning.r_speed + r->gain_variance;
        total += tpm_square(window[k].z - omega_c - (1.0 - o->rho) * s1) / variance;
    }
    return total;
}

static void replay(SlipObserver* o, const SlipHistoryEntry* window, int n, double mu0, double variance);

/* The friction that best explains the window's speeds (least squares, golden section in log mu0,
 * 30 iterations); if it explains them significantly better (by more than innovation_gate) than the
 * friction the filter had, the filter is run again over the window from that friction, its
 * variance the fit's. 1 if so. */
static int refit_window(SlipObserver* o, int j)
{
    const SlipObserverTuning* t = &o->tuning;
    SlipHistoryEntry window[TP_SLIP_WINDOW]; /* a copy: the replay rebuilds the history */
    for (int k = 0; k < j; ++k) window[k] = o->history[o->n_history - j + k];
    const double lo = t->mu0_lo, hi = t->mu0_hi;
    double a = tpm_log(lo), b = tpm_log(hi);
    const double golden = (sqrt(5.0) - 1.0) / 2.0;
    for (int k = 0; k < 30; ++k) {
        const double m1 = b - golden * (b - a), m2 = a + golden * (b - a);
        if (window_cost(o, window, j, tpm_exp(m1)) < window_cost(o, window, j, tpm_exp(m2))) b = m2;
        else a = m1;
    }
    const double mu0 = tpm_exp(0.5 * (a + b));
    const double best = window_cost(o, window, j, mu0);
    const double before = window_cost(o, window, j, py_min(py_max(window[0].record.start[MU0], lo), hi));
    if (before - best < t->innovation_gate) return 0;
    const double step = 0.01 * mu0;
    const double ahead = window_cost(o, window, j, mu0 + step);
    const double behind = window_cost(o, window, j, py_max(mu0 - step, 0.5 * lo));
    const double curvature = (ahead - 2.0 * best + behind) / (step * step);
    double variance = curvature > 0 ? 2.0 / curvature : tpm_square(t->mu0_std);
    /* a fit of a few samples knows its friction no better than its own scatter says (the
     * residual's reduced chi-square) nor than refit_std of its value: the samples after it,
     * which the friction must also explain, correct it then */
    variance = py_max(variance * py_max(1.0, best / j), tpm_square(t->refit_std * mu0));
    replay(o, window, j, mu0, py_min(variance, tpm_square(t->mu0_std)));
    return 1;
}

void tp_slip_observer_update(SlipObserver* o, double omega_motor)
{
    double residual, S_var;
    innovation(o, omega_motor, o->H, o->tuning.r_speed, &residual, &S_var);
    if (o->n_history == TP_SLIP_WINDOW) { /* keep the last WINDOW samples */
        for (int k = 1; k < TP_SLIP_WINDOW; ++k) o->history[k - 1] = o->history[k];
        o->n_history -= 1;
    }
    SlipHistoryEntry* e = &o->history[o->n_history++];
    e->record = o->record;
    e->z = omega_motor;
    e->normalised = residual / sqrt(S_var);
    o->refitted = 0;
    if (!o->replaying) {
        const int window = suspicious_window(o);
        if (window && refit_window(o, window)) {
            o->refitted = 1;
            return;
        }
    }
    correct(o, omega_motor, o->H, o->tuning.r_speed);
}

void tp_slip_observer_update_reference(SlipObserver* o, double omega_roller, double r_roller)
{
    const double R = r_roller / (o->roller_per_R * o->roller_per_R); /* in motor-shaft units */
    correct(o, omega_roller / o->roller_per_R, o->H_reference, R);
}

/* Run the filter again over the window from its first posterior, with friction mu0 (the replay's
 * updates do not test again: at most WINDOW predictions and corrections) */
static void replay(SlipObserver* o, const SlipHistoryEntry* window, int n, double mu0, double variance)
{
    const SlipRecord* first = &window[0].record;
    o->x[C] = first->start[C];
    o->x[S] = first->start[S];
    o->x[MU0] = mu0;
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) o->P[i][j] = first->P[i][j];
    for (int k = 0; k < N; ++k) o->P[MU0][k] = o->P[k][MU0] = 0.0;
    o->P[MU0][MU0] = variance;
    o->n_history = 0;
    o->replaying = 1;
    for (int k = 0; k < n; ++k) {
        const SlipRecord* r = &window[k].record;
        tp_slip_observer_predict(o, r->gain, r->dt, r->gain_variance, r->torque);
        tp_slip_observer_update(o, window[k].z);
    }
    o->replaying = 0;
}

/* ---- what it knows ------------------------------------------------------------ */
SlipEstimates tp_slip_observer_estimates(SlipObserver* o)
{
    const double omega_c = o->x[C], s = o->x[S], mu0 = o->x[MU0];
    double dv, V, dV_ds, f[4];
    speeds(o, omega_c, s, &dv, &V, &dV_ds);
    tp_slip_observer_force(o, omega_c, s, mu0, f);
    const double V_eff = py_max(fabs(V), o->speed_floor);
    const PolachCondition cond = tp_friction_interpolation(&o->friction, mu0);
    const double mu = cond.mu0 * ((1.0 - cond.A) * tpm_exp(-cond.B * fabs(dv)) + cond.A); /* eq. 2-10 */
    SlipEstimates e;
    e.omega_motor = omega_c + (1.0 - o->rho) * s;
    e.omega_roller = (omega_c - o->rho * s) * o->roller_per_R;
    e.creepage = dv / V_eff; /* eq. 2-12 */
    e.creep_force = f[0];
    e.mu = mu;
    e.mu0 = mu0;
    e.mu0_std = sqrt(py_max(o->P[MU0][MU0], 0.0));
    e.epsilon = o->eps_scale * fabs(dv) / V_eff / mu; /* eq. 2-9 */
    e.inertia = o->J;
    e.V = V;
    return e;
}

int tp_slip_observer_is_finite(const SlipObserver* o)
{
    double x_sum = 0.0, P_sum = 0.0;
    for (int i = 0; i < N; ++i) {
        x_sum += o->x[i];
        for (int j = 0; j < N; ++j) P_sum += o->P[i][j];
    }
    return isfinite(x_sum + P_sum + o->J);
}

void tp_slip_observer_get_state(const SlipObserver* o, double* values)
{
    int n = 0;
    for (int i = 0; i < N; ++i) values[n++] = o->x[i];
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) values[n++] = o->P[i][j];
    values[n++] = o->J;
    values[n++] = py_min(o->unobserved, 1e9);
}
