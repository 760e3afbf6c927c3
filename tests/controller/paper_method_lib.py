"""The C wrapper of the paper method's back-to-back tests (tests/controller/test_native_paper_method.py: the
EKF; tests/controller/test_native_paper_limits.py: the optimum creepage, the torque limit and trim) and its
argument packing: native/traction_physics/estimator.c, readhesion.c and optimum.c called
from ctypes."""
from __future__ import annotations

import ctypes

from native_lib import PARAMETERS_OF, compile_physics, parameter_values
from traction_physics.estimator import EkfTuning
from traction_physics.parameters import ContactParams, MachineParams, RigParams
from traction_physics.readhesion import ReadhesionParams

TUNING_FIELDS = ("q", "r", "r_creep_law", "p0", "mu0_start", "mu0_range", "mu0_variance_max", "saturation_gate",
                 "gate_sigmas", "innovation_gate")  # EkfTuning's struct order in C

WRAPPER = r"""
#include <string.h>
#include "traction_physics/estimator.h"
#include "traction_physics/optimum.h"
#include "traction_physics/readhesion.h"

static void say(const tp_error* err, char* message) { strncpy(message, err->message, 511); message[511] = 0; }
""" + PARAMETERS_OF + r"""
static ReadhesionParams readhesion_of(const double* v) {
    ReadhesionParams p = {.reference_speed = v[0], .torque_kp = v[1], .torque_ki = v[2], .torque_rate = v[3],
                          .sample_time = v[4]};
    return p;
}

static ExtendedKalmanFilter ekf, saved;
int size_of_tuning_(void) { return (int)(sizeof(EkfTuning) / sizeof(double)); }
int ekf_init_(const double* m, const double* r, const double* c, const double* tuning, char* message) {
    tp_error err;
    EkfTuning t;
    memcpy(&t, tuning, sizeof t);
    const MachineParams mp = machine_of(m);
    const RigParams rp = rig_of(r);
    const ContactParams cp = contact_of(c);
    if (tp_ekf_init(&ekf, &mp, &rp, &cp, &t, &err)) { say(&err, message); return -1; }
    return 0;
}
int tuning_check_(const double* tuning, char* message) {
    tp_error err;
    EkfTuning t;
    memcpy(&t, tuning, sizeof t);
    if (tp_ekf_tuning_check(&t, &err)) { say(&err, message); return -1; }
    return 0;
}
void ekf_default_tuning_(double* out) { const EkfTuning t = tp_ekf_tuning_default(); memcpy(out, &t, sizeof t); }
void ekf_start_(double ia, double ib, double pa, double pb, double w) { tp_ekf_start(&ekf, ia, ib, pa, pb, w); }
int ekf_predict_(double ua, double ub, double h, char* message) {
    tp_error err;
    if (tp_ekf_predict(&ekf, ua, ub, h, &err)) { say(&err, message); return -1; }
    return 0;
}
int ekf_update_(double ia, double ib, double w, char* message) {
    tp_error err;
    if (tp_ekf_update(&ekf, ia, ib, w, &err)) { say(&err, message); return -1; }
    return 0;
}
int ekf_estimates_(double ia, double ib, double* out, char* message) {
    tp_error err;
    Estimates e;
    if (tp_ekf_estimates(&ekf, ia, ib, &e, &err)) { say(&err, message); return -1; }
    out[0] = e.T_e; out[1] = e.creepage; out[2] = e.creep_force; out[3] = e.mu; out[4] = e.mu0;
    out[5] = e.omega_roller;
    return 0;
}
void ekf_get_state_(double* out) { tp_ekf_get_state(&ekf, out); }
int ekf_set_state_(const double* values, char* message) {
    tp_error err;
    if (tp_ekf_set_state(&ekf, values, &err)) { say(&err, message); return -1; }
    return 0;
}
int ekf_is_finite_(void) { return tp_ekf_is_finite(&ekf); }
void ekf_save_(void) { memcpy(&saved, &ekf, sizeof ekf); }
void ekf_restore_(void) { memcpy(&ekf, &saved, sizeof ekf); }

int optimum_(const double* cond, const double* c, double F_N, double V, double gamma_max, double* out,
             char* message) {
    tp_error err;
    const PolachCondition pc = condition_of(cond);
    const ContactParams cp = contact_of(c);
    if (tp_optimum_creepage(&pc, &cp, F_N, V, gamma_max, &out[0], &out[1], &err)) { say(&err, message); return -1; }
    return 0;
}
typedef struct { PolachCondition cond; ContactParams contact; double F_N, V; } Curve;
static double minus_force(double x, const void* context) {
    const Curve* c = (const Curve*)context;
    return -tp_polach_force(&c->cond, &c->contact, c->F_N, exp(x), c->V);
}
int bounded_(const double* cond, const double* c, double F_N, double V, double x1, double x2, double xatol,
             double* out, char* message) {
    tp_error err;
    Curve curve = {condition_of(cond), contact_of(c), F_N, V};
    TpBoundedResult result;
    if (tp_minimize_scalar_bounded(minus_force, &curve, x1, x2, xatol, 500, &result, &err)) {
        say(&err, message);
        return -1;
    }
    out[0] = result.x; out[1] = result.fun; out[2] = result.status; out[3] = result.nfev;
    return 0;
}

static TorqueLimit limit;
int limit_init_(const double* r, const double* c, const double* params, char* message) {
    tp_error err;
    const RigParams rp = rig_of(r);
    const ContactParams cp = contact_of(c);
    const ReadhesionParams p = readhesion_of(params);
    if (tp_torque_limit_init(&limit, &rp, &cp, &p, &err)) { say(&err, message); return -1; }
    return 0;
}
void limit_points_(double* out) {
    for (int k = 0; k < TP_TABLE1_SIZE; ++k) { out[k] = limit.mu0_points[k]; out[TP_TABLE1_SIZE + k] = limit.gamma_points[k]; }
}
double gamma_opt_(double mu0) { return tp_torque_limit_gamma_opt(&limit, mu0); }
int limit_(double mu, double mu0, double creepage, double force, double* out, char* message) {
    tp_error err;
    if (tp_torque_limit_limit(&limit, mu, mu0, creepage, force, &out[0], &out[1], &out[2], &err)) {
        say(&err, message);
        return -1;
    }
    return 0;
}
int readhesion_check_(const double* params, char* message) {
    tp_error err;
    const ReadhesionParams p = readhesion_of(params);
    if (tp_readhesion_params_check(&p, &err)) { say(&err, message); return -1; }
    return 0;
}

static TorqueTrim trim;
void trim_init_(const double* params) { const ReadhesionParams p = readhesion_of(params); tp_torque_trim_init(&trim, &p); }
double trim_sample_(double command, double estimated, double lim) { return tp_torque_trim_sample(&trim, command, estimated, lim); }
void trim_state_(double* out) { out[0] = trim.integ; out[1] = trim.last; }
"""

D = ctypes.c_double


def _doubles(values):
    values = list(values)
    return (D * len(values))(*values)


def _machine(p: MachineParams):
    return _doubles(parameter_values(p))  # (the order PARAMETERS_OF's machine_of reads by name)


def _rig(p: RigParams):
    return _doubles(parameter_values(p))


def _contact(p: ContactParams):
    return _doubles(parameter_values(p))


def _readhesion(p: ReadhesionParams):
    return _doubles((p.reference_speed, p.torque_kp, p.torque_ki, p.torque_rate, p.sample_time))  # readhesion_of's


def _tuning_values(fields: dict) -> list[float]:
    values = []
    for name in TUNING_FIELDS:
        v = fields[name]
        values.extend(v if isinstance(v, tuple) else (v,))
    return [float(v) for v in values]


def _tuning(t: EkfTuning):
    return _doubles(_tuning_values({name: getattr(t, name) for name in TUNING_FIELDS}))


def _message():
    return ctypes.create_string_buffer(512)


def compile_paper_method(folder):
    """The wrapper and the paper method's C modules, compiled into ``folder``."""
    library = compile_physics(folder, ("errors", "parameters", "polach", "machine", "optimum", "estimator", "readhesion"),
                              WRAPPER)
    for name in ("gamma_opt_", "trim_sample_"):
        getattr(library, name).restype = D
    return library
