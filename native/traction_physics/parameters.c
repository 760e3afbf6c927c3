#include "unfused.h" /* first: no fused multiply-add in this file */

#include "parameters.h"

#include <math.h>

#include "pyfloat.h"
#include "elementary.h"

#define TP_PI 3.141592653589793

/* _check: "<Class>.<name> must be <expected>, got <repr>" */
static int fail(tp_error* err, const char* cls, const char* name, double value, const char* expected)
{
    char text[40];
    return tp_fail(err, "ParameterError", "%s.%s must be %s, got %s", cls, name, expected,
                   tp_repr(value, text, sizeof text));
}

static int check_finite(tp_error* err, const char* cls, const char* const* names, const double* values, int n)
{
    for (int k = 0; k < n; ++k)
        if (!isfinite(values[k])) return fail(err, cls, names[k], values[k], "finite");
    return 0;
}

static int check_positive(tp_error* err, const char* cls, const char* const* names, const double* values, int n)
{
    for (int k = 0; k < n; ++k)
        if (!(values[k] > 0)) return fail(err, cls, names[k], values[k], "> 0");
    return 0;
}

int tp_machine_check(const MachineParams* p, tp_error* err)
{
    static const char* const names[] = {"L_m", "L_s", "L_r", "R_s", "R_r", "pole_pairs"};
    const double values[] = {p->L_m, p->L_s, p->L_r, p->R_s, p->R_r, (double)p->pole_pairs};
    if (check_finite(err, "MachineParams", names, values, 6)) return -1;
    if (check_positive(err, "MachineParams", names, values, 6)) return -1;
    if (!(p->L_m < fmin(p->L_s, p->L_r)))
        return fail(err, "MachineParams", "L_m", p->L_m, "smaller than L_s and L_r (positive leakage)");
    return 0;
}

int tp_rig_check(const RigParams* p, tp_error* err)
{
    static const char* const names[] = {"R_wheel", "R_roller", "gear_ratio", "J_motor", "J_wheel", "J_roller", "F_N"};
    const double values[] = {p->R_wheel, p->R_roller, p->gear_ratio, p->J_motor, p->J_wheel, p->J_roller, p->F_N};
    if (check_finite(err, "RigParams", names, values, 7)) return -1;
    return check_positive(err, "RigParams", names, values, 7);
}

int tp_load_check(const LoadParams* p, tp_error* err)
{
    static const char* const names[] = {"vehicle_mass", "resistance_A", "resistance_B", "resistance_C"};
    const double values[] = {p->vehicle_mass, p->resistance_A, p->resistance_B, p->resistance_C};
    if (check_finite(err, "LoadParams", names, values, 4)) return -1;
    for (int k = 0; k < 4; ++k)
        if (!(values[k] >= 0.0)) return fail(err, "LoadParams", names[k], values[k], ">= 0");
    return 0;
}

int tp_contact_check(const ContactParams* p, tp_error* err)
{
    static const char* const names[] = {"G", "a", "b", "C11", "creep_speed_floor"};
    const double values[] = {p->G, p->a, p->b, p->C11, p->creep_speed_floor};
    if (check_finite(err, "ContactParams", names, values, 5)) return -1;
    return check_positive(err, "ContactParams", names, values, 5);
}

int tp_polach_condition_check(const PolachCondition* p, tp_error* err)
{
    static const char* const names[] = {"mu0", "A", "B", "k_A", "k_S"};
    const double values[] = {p->mu0, p->A, p->B, p->k_A, p->k_S};
    const char* cls = "PolachCondition";
    if (check_finite(err, cls, names, values, 5)) return -1;
    if (!(p->mu0 > 0)) return fail(err, cls, "mu0", p->mu0, "> 0");
    if (!(p->k_S > 0)) return fail(err, cls, "k_S", p->k_S, "> 0");
    if (!(0.0 <= p->A && p->A <= 1.0)) return fail(err, cls, "A", p->A, "between 0 and 1 (mu_inf / mu0)");
    if (!(p->B >= 0.0)) return fail(err, cls, "B", p->B, ">= 0 s/m");
    if (!(p->k_S <= p->k_A && p->k_A <= 1.0)) return fail(err, cls, "k_A", p->k_A, "between k_S and 1 (k_S <= k_A <= 1)");
    return 0;
}

int tp_foc_check(const FocParams* p, tp_error* err)
{
    static const char* const names[] = {"psi_r_ref", "current_bandwidth", "sample_time", "U_max", "I_max"};
    const double values[] = {p->psi_r_ref, p->current_bandwidth, p->sample_time, p->U_max, p->I_max};
    if (check_finite(err, "FocParams", names, values, 5)) return -1;
    return check_positive(err, "FocParams", names, values, 5);
}

int tp_field_weakening_check(const FieldWeakeningParams* p, tp_error* err)
{
    static const char* const names[] = {"flux_voltage_share", "voltage_margin"};
    const double values[] = {p->flux_voltage_share, p->voltage_margin};
    if (check_finite(err, "FieldWeakeningParams", names, values, 2)) return -1;
    for (int k = 0; k < 2; ++k)
        if (!(0.0 < values[k] && values[k] <= 1.0))
            return fail(err, "FieldWeakeningParams", names[k], values[k], "in (0, 1]");
    if (!(p->voltage_margin > p->flux_voltage_share))
        return fail(err, "FieldWeakeningParams", "voltage_margin", p->voltage_margin,
                    "above flux_voltage_share (the flux alone takes that share of U_max above base speed: "
                    "no voltage would be left for torque)");
    return 0;
}

double tp_machine_sigma(const MachineParams* p) { return 1.0 - tpm_square(p->L_m) / (p->L_s * p->L_r); }
double tp_machine_tau_r(const MachineParams* p) { return p->L_r / p->R_r; }
double tp_machine_R_sigma(const MachineParams* p) { return p->R_s + p->R_r * tpm_square(p->L_m / p->L_r); }
double tp_machine_torque_constant(const MachineParams* p) { return 1.5 * p->pole_pairs * p->L_m / p->L_r; }

double tp_rig_J_eqv(const RigParams* p) { return p->J_motor + p->J_wheel / tpm_square(p->gear_ratio); }
double tp_rig_J_total(const RigParams* p)
{
    const double ratio = p->R_wheel / (p->gear_ratio * p->R_roller);
    return tp_rig_J_eqv(p) + p->J_roller * tpm_square(ratio);
}
double tp_rig_M_wheel(const RigParams* p) { return tpm_square(p->gear_ratio) * tp_rig_J_eqv(p) / tpm_square(p->R_wheel); }
double tp_rig_M_roller(const RigParams* p) { return p->J_roller / tpm_square(p->R_roller); }

double tp_load_resistance(const LoadParams* p, double v)
{
    if (v == 0.0) return 0.0;
    const double speed = fabs(v);
    /* the constant A reached linearly over the first TP_REST_SPEED (LoadParams.resistance) */
    const double rolling = speed >= TP_REST_SPEED ? p->resistance_A : p->resistance_A * (speed / TP_REST_SPEED);
    const double magnitude = rolling + speed * (p->resistance_B + speed * p->resistance_C);
    return v > 0.0 ? magnitude : -magnitude;
}

int tp_load_is_loaded(const LoadParams* p)
{
    return p->vehicle_mass != 0.0 || p->resistance_A != 0.0 || p->resistance_B != 0.0 || p->resistance_C != 0.0;
}

double tp_contact_stiffness(const ContactParams* p) { return p->G * TP_PI * p->a * p->b * p->C11 / 4.0; }

static int speed_pi_gains(double bandwidth, double inertia, double* K_p, double* K_i, tp_error* err)
{
    char b[40], j[40];
    if (!(bandwidth > 0 && inertia > 0))
        return tp_fail(err, "ParameterError", "speed_pi_gains needs bandwidth > 0 and inertia > 0, got %s and %s",
                       tp_repr(bandwidth, b, sizeof b), tp_repr(inertia, j, sizeof j));
    *K_p = bandwidth * inertia;
    *K_i = *K_p * bandwidth / 3.0;
    return 0;
}

int tp_speed_loop(double sample_time, double T_max, double inertia, double bandwidth, double K_p, double K_i,
                  SpeedLoopParams* out, tp_error* err)
{
    char a[40], b[40];
    if ((K_p != 0.0) != (K_i != 0.0))
        return tp_fail(err, "ParameterError", "speed loop gains K_p and K_i must both be given or both be 0 "
                       "(derived), got K_p=%s, K_i=%s", tp_repr(K_p, a, sizeof a), tp_repr(K_i, b, sizeof b));
    if (K_p == 0.0) {
        if (!(isfinite(sample_time) && sample_time > 0))
            return tp_fail(err, "ParameterError", "speed loop sample_time must be > 0 s, got %s",
                           tp_repr(sample_time, a, sizeof a));
        if (bandwidth * sample_time > TP_BANDWIDTH_PER_RATE * (1.0 + 1e-12)) /* (the default loop exactly) */
            bandwidth = TP_BANDWIDTH_PER_RATE / sample_time;
        if (speed_pi_gains(bandwidth, inertia, &K_p, &K_i, err)) return -1;
    }
    const SpeedLoopParams p = {.K_p = K_p, .K_i = K_i, .T_max = T_max, .sample_time = sample_time};
    static const char* const names[] = {"K_p", "K_i", "T_max", "sample_time"};
    const double values[] = {p.K_p, p.K_i, p.T_max, p.sample_time};
    if (check_finite(err, "SpeedLoopParams", names, values, 4) || check_positive(err, "SpeedLoopParams", names, values, 4))
        return -1;
    *out = p;
    return 0;
}
