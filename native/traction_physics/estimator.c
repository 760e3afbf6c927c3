#include "unfused.h" /* first: no fused multiply-add in this file */

#include "estimator.h"

#include <math.h>

#include "pyfloat.h"
#include "elementary.h"
#include <stdio.h>
#include <string.h>

#define N TP_EKF_N
#define F_STATE TP_EKF_F_STATE
#define MU0_STATE TP_EKF_MU0_STATE

/* Python's min(a, b) and max(a, b): the first argument unless the second is smaller / larger */

static const cplx J1 = {0.0, 1.0};    /* 1j */
static const cplx MINUS_J1 = {-0.0, -1.0}; /* -1j, as Python folds the constant */

/* ---- tuning ------------------------------------------------------------------------ */

EkfTuning tp_ekf_tuning_default(void)
{
    const EkfTuning t = {
        {1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 10.0, 1e-4},
        {1e-2, 1e-2, 1e-6},
        1e4,
        {1e-2, 1e-2, 1e-2, 1e-2, 1e-4, 1e-4, 1e2, 1e-2},
        0.55,
        {0.01, 1.0},
        0.25,
        3.0,
        1.0,
        25.0,
    };
    return t;
}

/* repr of a tuple of floats: "(a, b, c)" */
static const char* tuple_repr(const double* values, int n, char* buf, size_t size)
{
    size_t used = 0;
    buf[0] = '\0';
    for (int k = 0; k < n && used < size; ++k) {
        char text[40];
        used += (size_t)snprintf(buf + used, size - used, "%s%s", k ? ", " : "(", tp_repr(values[k], text, sizeof text));
    }
    if (used < size) snprintf(buf + used, size - used, n == 1 ? ",)" : ")");
    return buf;
}

int tp_ekf_tuning_check(const EkfTuning* t, tp_error* err)
{
    const char* const names[] = {"q", "r", "p0", "mu0_range"};
    const double* const arrays[] = {t->q, t->r, t->p0, t->mu0_range};
    const int sizes[] = {N, 3, N, 2};
    char text[400];
    for (int a = 0; a < 4; ++a)
        for (int k = 0; k < sizes[a]; ++k)
            if (!isfinite(arrays[a][k]))
                return tp_fail(err, "ParameterError", "EkfTuning.%s must be %d finite numbers, got %s", names[a],
                               sizes[a], tuple_repr(arrays[a], sizes[a], text, sizeof text));
    for (int a = 0; a < 3; ++a)
        for (int k = 0; k < sizes[a]; ++k)
            if (!(arrays[a][k] > 0))
                return tp_fail(err, "ParameterError", "EkfTuning.%s must be > 0, got %s", names[a],
                               tuple_repr(arrays[a], sizes[a], text, sizeof text));
    if (!(isfinite(t->gate_sigmas) && t->gate_sigmas >= 0))
        return tp_fail(err, "ParameterError", "EkfTuning.gate_sigmas must be >= 0, got %s",
                       tp_repr(t->gate_sigmas, text, sizeof text));
    const char* const scalar_names[] = {"r_creep_law", "mu0_variance_max", "saturation_gate", "innovation_gate"};
    const double scalars[] = {t->r_creep_law, t->mu0_variance_max, t->saturation_gate, t->innovation_gate};
    for (int k = 0; k < 4; ++k)
        if (!(isfinite(scalars[k]) && scalars[k] > 0))
            return tp_fail(err, "ParameterError", "EkfTuning.%s must be > 0, got %s", scalar_names[k],
                           tp_repr(scalars[k], text, sizeof text));
    const double lo = t->mu0_range[0], hi = t->mu0_range[1];
    if (!(0 < lo && lo < hi))
        return tp_fail(err, "ParameterError", "EkfTuning.mu0_range must satisfy 0 < low < high, got %s",
                       tuple_repr(t->mu0_range, 2, text, sizeof text));
    if (!(lo <= t->mu0_start && t->mu0_start <= hi))
        return tp_fail(err, "ParameterError", "EkfTuning.mu0_start must lie in mu0_range, got %s",
                       tp_repr(t->mu0_start, text, sizeof text));
    return 0;
}

/* ---- set-up ------------------------------------------------------------------------ */

static void reset_covariance(ExtendedKalmanFilter* ekf)
{
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) ekf->P[i][j] = i == j ? ekf->tuning.p0[i] : 0.0; /* np.diag(p0) */
}

int tp_ekf_init(ExtendedKalmanFilter* ekf, const MachineParams* machine, const RigParams* rig,
                const ContactParams* contact, const EkfTuning* tuning, tp_error* err)
{
    if (tp_machine_check(machine, err) || tp_rig_check(rig, err) || tp_contact_check(contact, err) ||
        tp_ekf_tuning_check(tuning, err))
        return -1;
    memset(ekf, 0, sizeof *ekf);
    ekf->machine_params = *machine;
    ekf->rig = *rig;
    ekf->contact = *contact;
    ekf->tuning = *tuning;
    ekf->k = tp_machine_coefficients(machine);
    const RigParams* r = rig;
    ekf->kF = r->gear_ratio / r->R_wheel;                                    /* omega_motor per wheel surface speed */
    ekf->motor_per_force = 2.0 * r->R_wheel / (r->gear_ratio * tp_rig_J_eqv(r)); /* eq. 2-1 */
    ekf->roller_per_force = 2.0 * r->R_roller / r->J_roller;                 /* eq. 2-3 */
    /* force per torque while the contact adheres: the roller's share of the inertia */
    ekf->force_per_torque_stuck =
        r->J_roller * r->R_wheel / (2.0 * tpm_square(r->R_roller) * r->gear_ratio * tp_rig_J_total(r));
    ekf->J_eqv = tp_rig_J_eqv(r);
    tp_creep_law_init(&ekf->law, contact, r->F_N);
    tp_friction_interpolation_init(&ekf->friction, TP_TABLE1_BY_MU0, TP_TABLE1_SIZE);
    ekf->has_force_column = 0;
    ekf->has_posterior_mu = 0;
    reset_covariance(ekf);
    ekf->episode_peak = 0.0;
    ekf->samples = 0.0;
    return 0;
}

void tp_ekf_start(ExtendedKalmanFilter* ekf, double i_alpha, double i_beta, double psi_alpha, double psi_beta,
                  double omega_motor)
{
    const double ratio = ekf->rig.R_wheel / (ekf->rig.gear_ratio * ekf->rig.R_roller);
    const double x[N] = {i_alpha, i_beta, psi_alpha, psi_beta, omega_motor, omega_motor * ratio, 0.0,
                         ekf->tuning.mu0_start};
    memcpy(ekf->x, x, sizeof x);
    reset_covariance(ekf);
    ekf->episode_peak = 0.0;
    ekf->has_posterior_mu = 0;
}

/* ---- the contact --------------------------------------------------------------------- */

/* The filter's friction model: Table 1 interpolated in mu0 (condition); -1 for a mu0 that
 * PolachCondition refuses (not positive and finite), with its message. */
static int condition(ExtendedKalmanFilter* ekf, double mu0, PolachCondition* cond, tp_error* err)
{
    *cond = tp_friction_interpolation(&ekf->friction, mu0);
    if (!(mu0 > 0.0 && isfinite(mu0))) return tp_polach_condition_check(cond, err);
    return 0;
}

/* (friction condition, creep velocity dv, mean speed V) at the state (_contact_point) */
static int contact_point(ExtendedKalmanFilter* ekf, const double* x, PolachCondition* cond, double* dv, double* V,
                         tp_error* err)
{
    const double mu0 = py_min(py_max(x[MU0_STATE], ekf->tuning.mu0_range[0]), ekf->tuning.mu0_range[1]);
    const double v_w = x[4] / ekf->kF, v_r = ekf->rig.R_roller * x[5];
    *dv = v_r - v_w;
    *V = 0.5 * (v_r + v_w); /* eq. 2-11 */
    return condition(ekf, mu0, cond, err);
}

/* How much of a torque change the contact passes to the roller: all of it while the force is
 * below the top of the creep curve (the creepage settles on the curve within microseconds),
 * none at the top; a linear fade over the last 10 % of mu F_N (_adhesion_share). */
static int adhesion_share(ExtendedKalmanFilter* ekf, const double* x, double* share, tp_error* err)
{
    double mu;
    if (ekf->has_posterior_mu) {
        mu = ekf->posterior_mu; /* the estimates' traction coefficient, taken at this x */
    } else {
        PolachCondition cond;
        double dv, V;
        if (contact_point(ekf, x, &cond, &dv, &V, err)) return -1;
        mu = tp_traction_coefficient(&cond, dv); /* eq. 2-10 */
    }
    const double top = mu * ekf->rig.F_N;
    *share = py_min(1.0, py_max(0.0, (top - fabs(x[F_STATE])) / (0.1 * top)));
    return 0;
}

/* ---- the machine --------------------------------------------------------------------- */

/* d(i, psi)(h) / d(omega_r) of one zero-order-hold step, held u, to third order in h
 * (machine.speed_sensitivity): the trapezoidal rule on the variational equation's solution,
 * s(h) = h/2 (e^{Mh} (dM/d(omega_r)) x(0) + (dM/d(omega_r)) x(h)), (dM/d(omega_r)) (i, psi) =
 * (-j c psi, j psi). */
static void speed_sensitivity(const MachineCoefficients* k, const ZohPropagator* pr, cplx psi_start, cplx psi_end,
                              double h, cplx* s_i, cplx* s_psi)
{
    const cplx c = cplx_real(k->c);
    const cplx w_i = cplx_mul(cplx_mul(MINUS_J1, c), psi_start), w_psi = cplx_mul(J1, psi_start);
    const cplx half = cplx_real(0.5 * h);
    *s_i = cplx_mul(half, cplx_sub(cplx_add(cplx_mul(pr->a11, w_i), cplx_mul(pr->a12, w_psi)),
                                   cplx_mul(cplx_mul(J1, c), psi_end)));
    *s_psi = cplx_mul(half, cplx_add(cplx_add(cplx_mul(pr->a21, w_i), cplx_mul(pr->a22, w_psi)),
                                     cplx_mul(J1, psi_end)));
}

/* Exact ZOH step of eq. 2-4 to 2-7, its Jacobian e^{Mh} in the real (i_alpha, i_beta, psi_alpha,
 * psi_beta) coordinates (phi), d/d(omega_motor) (d_e) and the gradient of the torque at the step's
 * end (eq. 3-12) in (i_alpha, i_beta, psi_alpha, psi_beta, omega_motor) at its start (dT1_dx)
 * (_electrical_step). Gradients of the real torque in complex states are complex numbers,
 * dT/d(re) + j dT/d(im): at the end, j k_T psi in i and -j k_T i in psi; a complex linear map
 * z1 = a z0 carries a gradient g at z1 back to g conj(a) at z0. */
static void electrical_step(const ExtendedKalmanFilter* ekf, const double* x, double u_alpha, double u_beta,
                            double h, double* new_, double phi[4][4], double* d_e, double* dT1_dx)
{
    const MachineCoefficients* k = &ekf->k;
    const double n_p = (double)k->pole_pairs;
    const ZohPropagator pr = tp_zoh_propagator(k, n_p * x[4], h);
    const cplx a11 = pr.a11, a12 = pr.a12, a21 = pr.a21, a22 = pr.a22; /* e^{Mh}, complex */
    /* complex products as real 2x2 blocks */
    const double rows[4][4] = {{a11.re, -a11.im, a12.re, -a12.im},
                               {a11.im, a11.re, a12.im, a12.re},
                               {a21.re, -a21.im, a22.re, -a22.im},
                               {a21.im, a21.re, a22.im, a22.re}};
    memcpy(phi, rows, sizeof rows);
    /* machine.propagate: x(h) = x_ss + e^{Mh} (x(0) - x_ss) */
    cplx i_ss, psi_ss;
    tp_steady_state(k, &pr, u_alpha, u_beta, &i_ss, &psi_ss);
    cplx i1 = cplx_of(x[0], x[1]), psi1 = cplx_of(x[2], x[3]);
    tp_relax(&pr, i_ss, psi_ss, &i1, &psi1);
    new_[0] = i1.re, new_[1] = i1.im, new_[2] = psi1.re, new_[3] = psi1.im;
    cplx s_i, s_psi;
    speed_sensitivity(k, &pr, cplx_of(x[2], x[3]), cplx_of(new_[2], new_[3]), h, &s_i, &s_psi);
    d_e[0] = n_p * s_i.re, d_e[1] = n_p * s_i.im, d_e[2] = n_p * s_psi.re, d_e[3] = n_p * s_psi.im;
    const cplx kT = cplx_real(k->k_T);
    const cplx g_i = cplx_mul(cplx_mul(J1, kT), cplx_of(new_[2], new_[3]));
    const cplx g_psi = cplx_mul(cplx_mul(MINUS_J1, kT), cplx_of(new_[0], new_[1]));
    const cplx start_i = cplx_add(cplx_mul(g_i, cplx_conj(a11)), cplx_mul(g_psi, cplx_conj(a21)));
    const cplx start_psi = cplx_add(cplx_mul(g_i, cplx_conj(a12)), cplx_mul(g_psi, cplx_conj(a22)));
    const double speed = n_p * cplx_add(cplx_mul(cplx_conj(g_i), s_i), cplx_mul(cplx_conj(g_psi), s_psi)).re;
    dT1_dx[0] = start_i.re, dT1_dx[1] = start_i.im, dT1_dx[2] = start_psi.re, dT1_dx[3] = start_psi.im;
    dT1_dx[4] = speed;
}

/* T_e of eq. 3-12 and its gradient in (i_alpha, i_beta, psi_alpha, psi_beta, omega_motor) (_torque) */
static double torque(const ExtendedKalmanFilter* ekf, const double* x, double* grad)
{
    const double kT = ekf->k.k_T;
    grad[0] = -kT * x[3], grad[1] = kT * x[2], grad[2] = kT * x[1], grad[3] = -kT * x[0], grad[4] = 0.0;
    return kT * (x[2] * x[1] - x[3] * x[0]); /* eq. 3-12 */
}

/* The model's state after h (eq. 3-5) and its Jacobian with respect to x, its mu0 row scaled by
 * mu0_row (the variance cap, predict) (transition). The speeds take the torque's trapezoidal mean
 * over the sample, from the machine states at both ends: the current loop moves the torque within
 * one sample, and the start value alone reads a torque rise as a creep force. */
static int transition(ExtendedKalmanFilter* ekf, const double* xs, double u_alpha, double u_beta, double h,
                      double mu0_row, double* x_new, double F[N][N], tp_error* err)
{
    double electrical[4], phi[4][4], d_e[4], dT1_dx[5], dT0[5];
    electrical_step(ekf, xs, u_alpha, u_beta, h, electrical, phi, d_e, dT1_dx);
    const double T0 = torque(ekf, xs, dT0);
    const double T1 = ekf->k.k_T * (electrical[2] * electrical[1] - electrical[3] * electrical[0]); /* eq. 3-12 */
    const double a_m = ekf->motor_per_force, a_r = ekf->roller_per_force, J = ekf->J_eqv;
    /* the force follows the torque while the contact adheres and holds while it slips */
    double adhesion;
    if (adhesion_share(ekf, xs, &adhesion, err)) return -1;
    const double share = ekf->force_per_torque_stuck * adhesion;
    const double force = xs[F_STATE] + share * (T1 - T0);
    const double F_mean = 0.5 * (xs[F_STATE] + force);
    const double omega_motor = xs[4] + h * (0.5 * (T0 + T1) / J - a_m * F_mean); /* eq. 2-1 */
    const double omega_roller = xs[5] + h * a_r * F_mean;                        /* eq. 2-3 */
    /* rows of the Jacobian: the force, then the speeds through F_mean = F + share (T1 - T0) / 2;
     * dT1_dx: d T1 / d(i_alpha, i_beta, psi_alpha, psi_beta, omega_motor) through the step */
    double force_row[5], motor_row[5], roller_row[5];
    const double hm = -h * a_m, hr = h * a_r, hJ = 0.5 * h / J;
    for (int j = 0; j < 5; ++j) force_row[j] = share * (dT1_dx[j] - dT0[j]);
    for (int j = 0; j < 5; ++j) motor_row[j] = 0.5 * hm * force_row[j] + hJ * (dT0[j] + dT1_dx[j]);
    motor_row[4] += 1.0;
    for (int j = 0; j < 5; ++j) roller_row[j] = 0.5 * hr * force_row[j];
    memset(F, 0, sizeof(double) * N * N);
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) F[i][j] = phi[i][j];
        F[i][4] = d_e[i];
    }
    for (int j = 0; j < 5; ++j) F[4][j] = motor_row[j], F[5][j] = roller_row[j], F[6][j] = force_row[j];
    F[4][6] = hm;
    F[5][5] = 1.0, F[5][6] = hr;
    F[6][6] = 1.0;
    F[7][7] = mu0_row; /* mu0 is a random walk: its row of the Jacobian is a unit row */
    x_new[0] = electrical[0], x_new[1] = electrical[1], x_new[2] = electrical[2], x_new[3] = electrical[3];
    x_new[4] = omega_motor, x_new[5] = omega_roller, x_new[F_STATE] = force, x_new[MU0_STATE] = xs[MU0_STATE];
    return 0;
}

/* ---- prediction, eq. 3-5 and 3-6 -------------------------------------------------------- */

/* mu0's variance is capped (mu0_variance_max): mu0 is unobservable in adhesion, where its variance
 * would grow without end. Its predicted variance is P[mu0, mu0] + q (its row of F is a unit row);
 * past the cap, mu0's row and column of the predicted P are scaled by s = sqrt(cap / that), which
 * is mu0's row of F scaled by s and its process noise by s^2: the variance is then the cap. */
int tp_ekf_predict(ExtendedKalmanFilter* ekf, double u_alpha, double u_beta, double h, tp_error* err)
{
    const double cap = ekf->tuning.mu0_variance_max;
    const double predicted = ekf->P[MU0_STATE][MU0_STATE] + ekf->tuning.q[MU0_STATE];
    const double scale = predicted > cap ? sqrt(cap / predicted) : 1.0;
    double x_new[N], F[N][N], FP[N][N];
    if (transition(ekf, ekf->x, u_alpha, u_beta, h, scale, x_new, F, err)) return -1; /* eq. 3-5 */
    memcpy(ekf->x, x_new, sizeof x_new);
    for (int i = 0; i < N; ++i) /* F P */
        for (int j = 0; j < N; ++j) {
            double s = 0.0;
            for (int k = 0; k < N; ++k) s += F[i][k] * ekf->P[k][j];
            FP[i][j] = s;
        }
    for (int i = 0; i < N; ++i) /* (F P) F^T + Q, eq. 3-6 */
        for (int j = 0; j < N; ++j) {
            double s = 0.0;
            for (int k = 0; k < N; ++k) s += FP[i][k] * F[j][k];
            ekf->P[i][j] = s + (i == j ? ekf->tuning.q[i] : 0.0);
        }
    if (scale != 1.0) ekf->P[MU0_STATE][MU0_STATE] = cap;
    /* how the prior force moved this prediction: column F_STATE of F (eq. 2-1, 2-3 rows) */
    const double column[N] = {0.0, 0.0, 0.0, 0.0, -h * ekf->motor_per_force, h * ekf->roller_per_force, 1.0, 0.0};
    memcpy(ekf->force_column, column, sizeof column);
    ekf->has_force_column = 1;
    return 0;
}

/* ---- correction, eq. 3-7 to 3-9 --------------------------------------------------------- */

/* Raise the force's process noise of the last prediction when the speed innovation is too large
 * for the filter's own covariance (normalised innovation squared) (_adapt_force_variance). */
static void adapt_force_variance(ExtendedKalmanFilter* ekf, double omega_motor)
{
    if (!ekf->has_force_column) return;
    const double* column = ekf->force_column;
    const double residual = omega_motor - ekf->x[4];
    const double S = ekf->P[4][4] + ekf->tuning.r[2];
    if (residual * residual > ekf->tuning.innovation_gate * S) {
        const double extra = (residual * residual - S) / (column[4] * column[4]);
        for (int i = 0; i < N; ++i)
            for (int j = 0; j < N; ++j) ekf->P[i][j] += extra * (column[i] * column[j]);
    }
}

/* z = (i_alpha, i_beta, omega_motor): H picks states 0, 1 and 4, so (P H^T)^T is three rows of P
 * and S = H P H^T + R is 3x3, inverted in closed form (_correct_measured). */
static void correct_measured(ExtendedKalmanFilter* ekf, double i_alpha, double i_beta, double omega_motor)
{
    static const int measured[3] = {0, 1, 4}; /* MEASURED: i_alpha, i_beta, omega_motor */
    double (*P)[N] = ekf->P;
    double* x = ekf->x;
    double rows[3][N]; /* (P H^T)^T, P symmetric */
    for (int m = 0; m < 3; ++m) memcpy(rows[m], P[measured[m]], sizeof rows[m]);
    const double* r = ekf->tuning.r;
    const double a = P[0][0] + r[0], b = P[0][1], c = P[0][4]; /* S = H P H^T + R */
    const double d = P[1][1] + r[1], e = P[1][4], f = P[4][4] + r[2];
    /* S^-1 by cofactors (S symmetric positive definite) */
    double c00 = d * f - e * e, c01 = c * e - b * f, c02 = b * e - c * d;
    double c11 = a * f - c * c, c12 = b * c - a * e, c22 = a * d - b * b;
    const double k = 1.0 / (a * c00 + b * c01 + c * c02); /* 1 / det S */
    c00 = k * c00, c01 = k * c01, c02 = k * c02, c11 = k * c11, c12 = k * c12, c22 = k * c22;
    const double S_inv[3][3] = {{c00, c01, c02}, {c01, c11, c12}, {c02, c12, c22}};
    double gain_rows[3][N]; /* K^T = S^-1 (P H^T)^T, eq. 3-7 */
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < N; ++j) {
            double s = 0.0;
            for (int m = 0; m < 3; ++m) s += S_inv[i][m] * rows[m][j];
            gain_rows[i][j] = s;
        }
    const double residual[3] = {i_alpha - x[0], i_beta - x[1], omega_motor - x[4]};
    for (int j = 0; j < N; ++j) { /* eq. 3-8 */
        double s = 0.0;
        for (int m = 0; m < 3; ++m) s += residual[m] * gain_rows[m][j];
        x[j] += s;
    }
    for (int i = 0; i < N; ++i) /* eq. 3-9 */
        for (int j = 0; j < N; ++j) {
            double s = 0.0;
            for (int m = 0; m < 3; ++m) s += rows[m][i] * gain_rows[m][j];
            P[i][j] -= s;
        }
}

/* Is the contact saturated with confidence: epsilon (eq. 2-9) at the creepage's lower bound
 * |gamma| - gate_sigmas sigma_gamma at least saturation_gate, and the creepage not yet fallen
 * below half its peak of this slip episode? (_saturated) */
static int saturated(ExtendedKalmanFilter* ekf, const PolachCondition* cond, double dv, double V)
{
    const double V_eff = py_max(fabs(V), ekf->contact.creep_speed_floor);
    /* d gamma / dx, gamma = (v_r - v_w) / V: nonzero in omega_motor and omega_roller only */
    const double g_m = -1.0 / (ekf->kF * V_eff), g_r = ekf->rig.R_roller / V_eff;
    const double (*P)[N] = (const double (*)[N])ekf->P;
    const double variance = g_m * g_m * P[4][4] + 2.0 * g_m * g_r * P[4][5] + g_r * g_r * P[5][5];
    const double sigma = sqrt(py_max(variance, 0.0));
    const double gamma = fabs(dv) / V_eff;
    const double stiffness = ekf->law.stiffness / (ekf->rig.F_N * tp_traction_coefficient(cond, dv));
    if (stiffness * gamma < 1.0) ekf->episode_peak = 0.0; /* back on the steep part of the curve: the episode is over */
    const double gamma_low = py_max(gamma - ekf->tuning.gate_sigmas * sigma, 0.0);
    if (stiffness * gamma_low < ekf->tuning.saturation_gate) return 0;
    ekf->episode_peak = py_max(ekf->episode_peak, gamma);
    return gamma >= 0.5 * ekf->episode_peak;
}

/* g(x) = F - F_Polach(dv, V, mu0) and its gradient (the pseudo-measurement 0 = g), zero but in
 * omega_motor, omega_roller, F (1) and mu0: grad = (d/d omega_motor, d/d omega_roller, d/d mu0).
 * mu0 enters it only near saturation (saturation_gate): in adhesion the curve does not depend on
 * mu0, and a transient mismatch there must not move it (_creep_law). */
static int creep_law(ExtendedKalmanFilter* ekf, const double* x, double* grad, double* value, tp_error* err)
{
    PolachCondition cond;
    double dv, V;
    if (contact_point(ekf, x, &cond, &dv, &V, err)) return -1;
    double polach, F_dv, F_V, F_mu0;
    tp_creep_law_partials(&ekf->law, &cond, dv, V, &polach, &F_dv, &F_V, &F_mu0);
    const double d_mu0 = saturated(ekf, &cond, dv, V) ? -F_mu0 : 0.0;
    grad[0] = (F_dv - 0.5 * F_V) / ekf->kF;
    grad[1] = -(F_dv + 0.5 * F_V) * ekf->rig.R_roller;
    grad[2] = d_mu0;
    *value = x[F_STATE] - polach;
    return 0;
}

/* Both with the optimal gain: K = P H^T S^-1, x += K residual, P -= K (P H^T)^T. */
int tp_ekf_update(ExtendedKalmanFilter* ekf, double i_alpha, double i_beta, double omega_motor, tp_error* err)
{
    ekf->has_posterior_mu = 0;
    adapt_force_variance(ekf, omega_motor);
    correct_measured(ekf, i_alpha, i_beta, omega_motor);
    double grad[3], value;
    if (creep_law(ekf, ekf->x, grad, &value, err)) return -1;
    const double h_m = grad[0], h_r = grad[1], h_mu0 = grad[2];
    const double H[4] = {h_m, h_r, 1.0, h_mu0}; /* H is zero but in states 4 to 7 */
    double (*P)[N] = ekf->P;
    double PHt[N];
    for (int i = 0; i < N; ++i) {
        double s = 0.0;
        for (int m = 0; m < 4; ++m) s += P[i][4 + m] * H[m];
        PHt[i] = s;
    }
    const double S = h_m * PHt[4] + h_r * PHt[5] + PHt[6] + h_mu0 * PHt[7] + ekf->tuning.r_creep_law;
    const double inv_S = 1.0 / S;
    double K[N];
    for (int i = 0; i < N; ++i) K[i] = PHt[i] * inv_S;             /* eq. 3-7, S a scalar */
    for (int i = 0; i < N; ++i) ekf->x[i] -= K[i] * value;          /* eq. 3-8, the residual is 0 - value */
    for (int i = 0; i < N; ++i)
        for (int j = 0; j < N; ++j) P[i][j] -= K[i] * PHt[j];       /* eq. 3-9 */
    ekf->samples += 1.0;
    if (fmod(ekf->samples, TP_EKF_SYMMETRISE_EVERY) == 0.0) { /* P - K (P H^T)^T is symmetric up to rounding */
        for (int i = 0; i < N; ++i)
            for (int j = i; j < N; ++j) {
                const double s = P[i][j] + P[j][i];
                P[i][j] = s * 0.5;
                P[j][i] = s * 0.5;
            }
    }
    const double lo = ekf->tuning.mu0_range[0], hi = ekf->tuning.mu0_range[1];
    const double mu0 = ekf->x[MU0_STATE];
    if (!(lo <= mu0 && mu0 <= hi)) ekf->x[MU0_STATE] = py_min(py_max(mu0, lo), hi);
    return 0;
}

/* ---- what it knows ---------------------------------------------------------------------- */

int tp_ekf_estimates(ExtendedKalmanFilter* ekf, double i_alpha, double i_beta, Estimates* out, tp_error* err)
{
    const double* x = ekf->x;
    const double T_e = ekf->k.k_T * (x[2] * i_beta - x[3] * i_alpha); /* eq. 3-12, measured currents */
    PolachCondition cond;
    double dv, V;
    if (contact_point(ekf, x, &cond, &dv, &V, err)) return -1;
    const double mu = tp_traction_coefficient(&cond, dv); /* eq. 2-10 */
    ekf->posterior_mu = mu;
    ekf->has_posterior_mu = 1;
    out->T_e = T_e;
    out->creepage = dv / py_max(fabs(V), ekf->contact.creep_speed_floor); /* eq. 2-12 */
    out->creep_force = x[F_STATE];
    out->mu = mu;
    out->mu0 = x[MU0_STATE];
    out->omega_roller = x[5];
    return 0;
}

/* numpy's pairwise sum of n <= 128 contiguous doubles (8 accumulators, then the rest) */
static double numpy_sum(const double* a, int n)
{
    if (n < 8) {
        double res = 0.0;
        for (int i = 0; i < n; ++i) res += a[i];
        return res;
    }
    double r[8];
    for (int j = 0; j < 8; ++j) r[j] = a[j];
    int i = 8;
    for (; i < n - (n % 8); i += 8)
        for (int j = 0; j < 8; ++j) r[j] += a[i + j];
    double res = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
    for (; i < n; ++i) res += a[i];
    return res;
}

int tp_ekf_is_finite(const ExtendedKalmanFilter* ekf)
{
    double state[N + N * N];
    memcpy(state, ekf->x, sizeof ekf->x);
    memcpy(state + N, ekf->P, sizeof ekf->P);
    return isfinite(numpy_sum(state, N + N * N) + ekf->episode_peak);
}

void tp_ekf_get_state(const ExtendedKalmanFilter* ekf, double* values)
{
    memcpy(values, ekf->x, sizeof ekf->x);
    memcpy(values + N, ekf->P, sizeof ekf->P);
    values[N + N * N] = ekf->episode_peak;
    values[N + N * N + 1] = ekf->samples;
}

/* As the Python: x, P, the peak and the posterior mu are set before the count is converted, so
 * a count Python's int() refuses leaves them set and the count as it was. */
int tp_ekf_set_state(ExtendedKalmanFilter* ekf, const double* values, tp_error* err)
{
    memcpy(ekf->x, values, sizeof ekf->x);
    memcpy(ekf->P, values + N, sizeof ekf->P);
    ekf->episode_peak = values[N + N * N];
    ekf->has_posterior_mu = 0;
    const double count = values[N + N * N + 1];
    if (isnan(count)) return tp_fail(err, "ValueError", "cannot convert float NaN to integer");
    if (isinf(count)) return tp_fail(err, "OverflowError", "cannot convert float infinity to integer");
    ekf->samples = trunc(count) + 0.0; /* int(): towards zero (+ 0.0: -0.0 becomes 0) */
    return 0;
}
