#include "unfused.h" /* first: no fused multiply-add in this file */

#include "rigid_body.h"

#include <math.h>

#include "pyfloat.h"
#include "elementary.h"


double tp_delay(int k) { return (k - 4) / 8.0; }

void tp_timing_weights(double d, double w[4])
{
    if (d < 0.0) {
        w[0] = 0.5 - d;
        w[1] = 0.5 + d;
        w[2] = w[3] = 0.0;
        return;
    }
    const int whole = d < 2.0 ? (int)d : 2; /* min(int(d), 2) (a NaN d, which Python refuses, gives 2) */
    const double f = d - whole;
    const double v[3] = {tpm_square(1.0 - f) / 2.0, 0.5 + f - f * f, f * f / 2.0};
    for (int j = 0; j < 4; ++j) w[j] = 0.0;
    for (int j = 0; j < 3 && whole + j < 4; ++j) w[whole + j] = v[j];
}

RigidBodyTuning tp_rigid_body_tuning_default(void)
{
    const RigidBodyTuning t = {10.0, 20, 0.15, 1e-6, 0.03, 0.2, 50.0, 0.03, 0.002};
    return t;
}

int tp_rigid_body_tuning_check(const RigidBodyTuning* t, tp_error* err)
{
    static const char* const names[] = {"quiet_torque", "inertia_sigma", "speed_variance", "model_error",
                                        "manoeuvre_speed", "onset_torque", "voltage_agreement", "voltage_error"};
    const double values[] = {t->quiet_torque, t->inertia_sigma, t->speed_variance, t->model_error,
                             t->manoeuvre_speed, t->onset_torque, t->voltage_agreement, t->voltage_error};
    char text[40];
    for (int k = 0; k < 8; ++k)
        if (!(isfinite(values[k]) && values[k] > 0))
            return tp_fail(err, "ParameterError", "RigidBodyTuning.%s must be > 0, got %s", names[k],
                           tp_repr(values[k], text, sizeof text));
    if (!(t->quiet_samples >= 2))
        return tp_fail(err, "ParameterError", "RigidBodyTuning.quiet_samples must be an integer >= 2, got %d",
                       t->quiet_samples);
    if (t->quiet_samples > TP_RIGID_BODY_MAX_QUIET_SAMPLES) /* the C's capacity; no such check in the Python */
        return tp_fail(err, "ParameterError", "RigidBodyTuning.quiet_samples must be at most %d, got %d",
                       TP_RIGID_BODY_MAX_QUIET_SAMPLES, t->quiet_samples);
    return 0;
}

/* the interval's mean torque: sum w_j T_k-j (_mean) */
static double mean_torque(const double w[4], const double* T)
{
    return w[0] * T[0] + w[1] * T[1] + w[2] * T[2] + w[3] * T[3];
}

void tp_rigid_body_init(RigidBodyModel* r, double J_model, const RigidBodyTuning* tuning)
{
    r->tuning = *tuning;
    r->J_model = J_model;
    r->inverse_J = 1.0 / J_model; /* b = 1 / J, learnt */
    r->inverse_J_var = tpm_square(tuning->inertia_sigma / J_model);
    r->delay = 0.0;
    r->delay_var = tpm_square(tp_delay(TP_N_DELAYS - 1) - tp_delay(0)) / 12.0; /* uniform over the grid's range */
    r->has_pending = 0;
    r->pending_delay = r->pending_var = 0.0;
    for (int i = 0; i < TP_N_DELAYS; ++i) r->scores[i] = 0.0;
    for (int j = 0; j < TP_N_TORQUES; ++j) r->torques[j] = 0.0;
    tp_timing_weights(0.0, r->weights);
    r->impulse = r->impulse_v = 0.0;
    r->gain = r->dt = 0.0;
    r->quiet_run = 0;
    r->n_recent = 0;
    for (int k = 0; k < TP_RIGID_BODY_MAX_QUIET_SAMPLES; ++k) r->recent[k].impulse = r->recent[k].impulse_v =
        r->recent[k].omega = 0.0;
    r->has_before = r->has_after = 0;
    r->before.n = r->after.n = 0;
    r->before.mean_impulse = r->before.mean_v = r->before.mean_omega = 0.0;
    r->before.c_ii = r->before.c_iw = r->before.c_vv = r->before.c_vw = 0.0;
    r->after = r->before;
    r->has_last_omega = 0;
    r->last_omega = 0.0;
    r->n_onset = 0;
    for (int j = 0; j <= TP_ONSET_INTERVALS; ++j) r->onset[j] = 0.0;
    r->onsets = r->manoeuvres = 0;
}

double tp_rigid_body_J(const RigidBodyModel* r) { return 1.0 / r->inverse_J; }

void tp_rigid_body_rescale(RigidBodyModel* r, double factor)
{
    if (factor != 1.0) {
        r->inverse_J *= factor;
        r->inverse_J_var *= factor * factor;
    }
}

void tp_rigid_body_start(RigidBodyModel* r, double torque)
{
    for (int j = 0; j < TP_N_TORQUES; ++j) r->torques[j] = torque;
}

double tp_rigid_body_gain(RigidBodyModel* r, double torque, double dt, double interval_torque)
{
    for (int j = TP_N_TORQUES - 1; j > 0; --j) r->torques[j] = r->torques[j - 1];
    r->torques[0] = torque;
    r->impulse += dt * torque;
    r->impulse_v += dt * interval_torque;
    r->dt = dt;
    r->gain = dt * r->inverse_J * mean_torque(r->weights, r->torques);
    return r->gain;
}

double tp_rigid_body_gain_variance(const RigidBodyModel* r)
{
    const double* T = r->torques;
    const double b = r->inverse_J, step = 1.0 / 64.0;
    double ahead[4], behind[4];
    tp_timing_weights(r->delay + step, ahead);
    tp_timing_weights(r->delay - step, behind);
    const double slope = (mean_torque(ahead, T) - mean_torque(behind, T)) / (2.0 * step);
    return tpm_square(r->gain * sqrt(r->inverse_J_var) / b) + r->delay_var * tpm_square(r->dt * b * slope)
        + tpm_square(r->tuning.model_error * r->gain);
}

/* ---- spells ---------------------------------------------------------------------- */
static void spell_add(Spell* s, const QuietSample* q)
{
    s->n += 1;
    const double di = q->impulse - s->mean_impulse, dv = q->impulse_v - s->mean_v;
    s->mean_impulse += di / s->n;
    s->mean_v += dv / s->n;
    s->mean_omega += (q->omega - s->mean_omega) / s->n;
    const double dw = q->omega - s->mean_omega;
    s->c_ii += di * (q->impulse - s->mean_impulse);
    s->c_iw += di * dw;
    s->c_vv += dv * (q->impulse_v - s->mean_v);
    s->c_vw += dv * dw;
}

static Spell spell_of(const QuietSample* samples, int n)
{
    Spell s = {0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    for (int k = 0; k < n; ++k) spell_add(&s, &samples[k]);
    return s;
}

static Spell spell_merged(const Spell* a, const Spell* o)
{
    Spell m;
    m.n = a->n + o->n;
    const double di = o->mean_impulse - a->mean_impulse, dv = o->mean_v - a->mean_v;
    const double dw = o->mean_omega - a->mean_omega;
    const double share = (double)((long long)a->n * o->n) / m.n;
    m.mean_impulse = a->mean_impulse + di * o->n / m.n;
    m.mean_v = a->mean_v + dv * o->n / m.n;
    m.mean_omega = a->mean_omega + dw * o->n / m.n;
    m.c_ii = a->c_ii + o->c_ii + di * di * share;
    m.c_iw = a->c_iw + o->c_iw + di * dw * share;
    m.c_vv = a->c_vv + o->c_vv + dv * dv * share;
    m.c_vw = a->c_vw + o->c_vw + dv * dw * share;
    return m;
}

/* ---- the inertia: momentum balance between quiet spells -------------------------- */
/* A quiet spell has ended (last: its last samples): the manoeuvre before it, between the quiet
 * samples next to it, fixes 1/J (the slope of speed on impulse). */
static void close_manoeuvre(RigidBodyModel* r, const Spell* last)
{
    const int had_before = r->has_before, had_after = r->has_after;
    const Spell before = r->before, after = r->after;
    r->before = *last;
    r->has_before = 1;
    r->has_after = 0;
    if (!had_before || !had_after) return;
    const RigidBodyTuning* t = &r->tuning;
    const Spell both = spell_merged(&before, &after);
    const double change = fabs(after.mean_impulse - before.mean_impulse) * r->inverse_J;
    if (change < py_max(t->manoeuvre_speed, 20.0 * sqrt(t->speed_variance)) || both.c_ii <= 0.0)
        return; /* too small a manoeuvre to tell J */
    double slope = both.c_iw / both.c_ii;
    if (!(0.5 < slope * r->J_model && slope * r->J_model < 2.0))
        return; /* not the rigid body: a spell was not settled */
    double relative_error = t->model_error;
    if (both.c_vv > 0.0 && isfinite(both.c_vv)) {
        const double slope_v = both.c_vw / both.c_vv;
        const double above = slope_v / slope - 1.0;
        if (0.0 <= above && above < t->voltage_agreement) {
            slope = slope_v;
            relative_error = t->voltage_error;
        }
    }
    const double variance = t->speed_variance / both.c_ii + tpm_square(relative_error * slope);
    const double information = 1.0 / r->inverse_J_var + 1.0 / variance;
    r->inverse_J = (r->inverse_J / r->inverse_J_var + slope / variance) / information;
    r->inverse_J_var = 1.0 / information;
    r->manoeuvres += 1;
}

/* ---- the timing: manoeuvre onsets ------------------------------------------------- */
/* (maximum, variance) of a log-likelihood sampled on the even delay grid: the parabola through
 * the best point and its neighbours (at an end of the grid, the end and a step's variance) */
static void peak(const double* scores, double* delay, double* variance)
{
    int best = 0; /* max(range(n), key=scores.__getitem__): the first of the largest */
    for (int i = 1; i < TP_N_DELAYS; ++i)
        if (scores[i] > scores[best]) best = i;
    const double step = tp_delay(1) - tp_delay(0);
    if (best == 0 || best == TP_N_DELAYS - 1) {
        *delay = tp_delay(best);
        *variance = step * step;
        return;
    }
    const double left = scores[best - 1], mid = scores[best], right = scores[best + 1];
    const double curvature = (left - 2.0 * mid + right) / (step * step);
    if (curvature >= 0.0) {
        *delay = tp_delay(best);
        *variance = step * step;
        return;
    }
    const double offset = -0.5 * (right - left) / step / curvature;
    *delay = tp_delay(best) + py_max(-step, py_min(step, offset));
    *variance = -1.0 / curvature;
}

/* Add each delay's log-likelihood of the onset's speed increments; take the best. Interval j of
 * the onset ended ONSET_INTERVALS - 1 - j samples ago. */
static void score_onset(RigidBodyModel* r, const double* increments, double dt)
{
    const RigidBodyTuning* t = &r->tuning;
    const double* T = r->torques;
    double largest = fabs(T[0]); /* max(abs(x) for x in T[:ONSET_INTERVALS]) */
    for (int j = 1; j < TP_ONSET_INTERVALS; ++j)
        if (fabs(T[j]) > largest) largest = fabs(T[j]);
    if (largest < t->onset_torque) return; /* the torque only strayed from quiet: nothing to tell the timing */
    for (int i = 0; i < TP_N_DELAYS; ++i) {
        double w[4];
        tp_timing_weights(tp_delay(i), w);
        double score = 0.0;
        for (int j = 0; j < TP_ONSET_INTERVALS; ++j) {
            const int lag = TP_ONSET_INTERVALS - 1 - j;
            const double predicted = dt * r->inverse_J * (w[0] * T[lag] + w[1] * T[lag + 1] + w[2] * T[lag + 2]
                                                          + w[3] * T[lag + 3]);
            const double variance = 2.0 * t->speed_variance + tpm_square(t->model_error * predicted);
            score -= 0.5 * tpm_square(increments[j] - predicted) / variance;
        }
        r->scores[i] += score;
    }
    peak(r->scores, &r->pending_delay, &r->pending_var); /* applied when quiet */
    r->has_pending = 1;
    r->onsets += 1;
}

void tp_rigid_body_observe(RigidBodyModel* r, double omega, int settled, double dt)
{
    if (r->n_onset > 0) {
        r->onset[r->n_onset++] = omega;
        if (r->n_onset == TP_ONSET_INTERVALS + 1) {
            double increments[TP_ONSET_INTERVALS];
            for (int j = 0; j < TP_ONSET_INTERVALS; ++j) increments[j] = r->onset[j + 1] - r->onset[j];
            score_onset(r, increments, dt);
            r->n_onset = 0;
        }
    }
    const int quiet_samples = r->tuning.quiet_samples;
    if (fabs(r->torques[0]) < r->tuning.quiet_torque && settled) {
        r->quiet_run += 1;
        if (r->has_pending && r->quiet_run >= TP_ONSET_INTERVALS) {
            r->delay = r->pending_delay;
            r->delay_var = r->pending_var;
            r->has_pending = 0;
            tp_timing_weights(r->delay, r->weights);
        }
        if (r->n_recent == quiet_samples) { /* append, then drop the oldest beyond quiet_samples */
            for (int k = 1; k < r->n_recent; ++k) r->recent[k - 1] = r->recent[k];
            r->n_recent -= 1;
        }
        const QuietSample q = {r->impulse, r->impulse_v, omega};
        r->recent[r->n_recent++] = q;
        if (r->quiet_run == quiet_samples) { /* the first samples after a manoeuvre */
            r->after = spell_of(r->recent, r->n_recent);
            r->has_after = 1;
        }
    } else {
        if (r->quiet_run >= quiet_samples) { /* a quiet spell just ended: an onset */
            const Spell last = spell_of(r->recent, r->n_recent);
            close_manoeuvre(r, &last);
            if (r->has_last_omega) {
                r->onset[0] = r->last_omega;
                r->onset[1] = omega;
                r->n_onset = 2;
            }
        }
        r->quiet_run = 0;
        r->n_recent = 0;
    }
    r->last_omega = omega;
    r->has_last_omega = 1;
}

void tp_rigid_body_get_state(const RigidBodyModel* r, double* values)
{
    int n = 0;
    values[n++] = r->inverse_J;
    values[n++] = r->inverse_J_var;
    values[n++] = r->delay;
    values[n++] = r->delay_var;
    values[n++] = r->impulse;
    values[n++] = (double)r->onsets;
    values[n++] = (double)r->manoeuvres;
    for (int i = 0; i < TP_N_DELAYS; ++i) values[n++] = r->scores[i];
    for (int j = 0; j < TP_N_TORQUES; ++j) values[n++] = r->torques[j];
    values[n++] = r->impulse_v;
}
