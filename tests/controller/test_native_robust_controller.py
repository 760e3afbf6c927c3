"""The C twin of the robust re-adhesion controller (native/traction_physics: flux_observer,
rigid_body, slip_observer, adhesion_limit, robust_controller) against the Python
(traction_physics.robust_controller and its modules).

The pieces alone on random inputs (bit for bit where no numpy is involved), then the
whole controller fed with recorded inputs of a real run (tests/controller/reference_data/
robust-controller-inputs.csv.gz: a low-adhesion slip episode and its recovery, see
robust_controller_excerpt.py there), Clarke-transformed and with ``fresh`` as
ReadhesionController._sample has them; also with seeded measurement noise, with a plant
stepping at half the controller's rate (repeated inputs), with re-adhesion control off,
and across a state save and restore (the C's a byte copy, the Python's through JSON).

The slip observer's 3x3 products are numpy's @ in the Python (OpenBLAS, whose kernels fuse
multiply-adds) and plain loops in the C (sum over k ascending). Each test of the observer
runs twice (``products``): with the Python's products replaced by the same plain loops,
where every output and every state value must be bit for bit, and with numpy's own, where
the discrete decisions (limit reason, limited, refits, driven) must agree sample by sample
and the signals within 1e-9 of each one's range (REFIT_TOLERANCE, OBSERVER_TOLERANCE
where refits amplify the last bits).
"""
import ctypes
import json
import math
import random
from pathlib import Path
from dataclasses import fields
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from native_lib import PARAMETERS_OF, compile_physics
from traction_physics.adhesion_limit import AdhesionLimit, AdhesionLimitParams
from traction_physics.clarke import abc_to_alpha_beta
from traction_physics.flux_observer import FluxObserver
from traction_physics.parameters import (ContactParams, MachineParams, ParameterError, RigParams, SpeedLoopParams,
                                         speed_loop)
from traction_physics.rigid_body import DELAYS, RigidBodyModel, RigidBodyTuning, timing_weights
from traction_physics.robust_controller import RobustController
from traction_physics import slip_observer
from traction_physics.slip_observer import SlipObserver, SlipObserverTuning

INPUTS = Path(__file__).resolve().parent / "reference_data" / "robust-controller-inputs.csv.gz"
MODULES = ("errors", "parameters", "polach", "machine", "speed_control", "flux_observer", "rigid_body",
           "slip_observer", "adhesion_limit", "robust_controller")
# the order PARAMETERS_OF's constructors read them in (by name: native_lib.parameter_values)
MACHINE, RIG, CONTACT, SPEED = (tuple(f.name for f in fields(cls))
                                 for cls in (MachineParams, RigParams, ContactParams, SpeedLoopParams))
TUNING = ("q_momentum", "momentum_error", "q_slip", "q_mu0", "r_speed", "mu0_start", "mu0_std", "mu0_lo", "mu0_hi",
          "mu0_relax_time", "mu0_hold", "idle_torque", "driven_share", "saturation_eps", "innovation_gate",
          "refit_std")
LIMIT = ("force_share", "creepage_cap", "response_samples", "probe_share", "probe_growth")
RIGID = ("quiet_torque", "quiet_samples", "inertia_sigma", "speed_variance", "model_error", "manoeuvre_speed",
         "onset_torque", "voltage_agreement", "voltage_error")
ESTIMATES = ("omega_motor", "omega_roller", "creepage", "creep_force", "mu", "mu0", "mu0_std", "epsilon", "inertia",
             "V")
#: a sample's outputs: the decision, then two flags of the observer
OUTPUTS = ("command", "torque", *ESTIMATES, "positive", "negative", "creepage_target", "adhesion_torque", "reason",
           "limited", "refitted", "driven")
DISCRETE = ("reason", "limited", "refitted", "driven")
#: numpy's BLAS against the C's loops, relative to each signal's range: the slip observer alone
#: (its artificial slip refits again and again, each refit's golden section amplifying a last-bit
#: difference of its costs), and the controller where the plant steps every other sample (the
#: braking slip's refits at 3.0 s); with plain products both are bit for bit
OBSERVER_TOLERANCE = 1e-5
REFIT_TOLERANCE = 1e-7

WRAPPER = r"""
#include <stdio.h>
#include <string.h>
#include "traction_physics/robust_controller.h"

static void message_of(const tp_error* err, char* message) {
    snprintf(message, 600, "%s: %s", err->kind, err->message);
}
""" + PARAMETERS_OF + r"""
static SlipObserverTuning tuning_of(const double* v) {
    SlipObserverTuning t = {v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11], v[12],
                            v[13], v[14], v[15]};
    return t;
}
static AdhesionLimitParams limit_of(const double* v) {
    AdhesionLimitParams p = {v[0], v[1], v[2], v[3], v[4]};
    return p;
}
static RigidBodyTuning rigid_of(const double* v) {
    RigidBodyTuning t = {v[0], (int)v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8]};
    return t;
}

/* ---- the whole controller ---- */
static RobustController ctrl;
static unsigned char saved[sizeof(RobustController)]; /* an FMU state: a byte copy */

int controller_init(const double* machine, const double* rig, const double* contact, const double* speed,
                    const double* tuning, const double* limit, const double* rigid, char* message) {
    tp_error err;
    const MachineParams m = machine_of(machine);
    const RigParams r = rig_of(rig);
    const ContactParams c = contact_of(contact);
    const SpeedLoopParams s = speed_loop_of(speed);
    const SlipObserverTuning t = tuning_of(tuning);
    const AdhesionLimitParams l = limit_of(limit);
    RigidBodyTuning rt;
    if (rigid) rt = rigid_of(rigid);
    if (tp_robust_controller_init(&ctrl, &m, &r, &c, &s, &t, &l, rigid ? &rt : NULL, &err)) {
        message_of(&err, message);
        return -1;
    }
    return 0;
}
void controller_sample(double omega_ref, double omega, double ia, double ib, double ua, double ub, int fresh,
                       int enabled, const double* reference, double* out) {
    const Decision d = reference ? tp_robust_controller_sample_with_reference(&ctrl, omega_ref, omega, ia, ib, ua,
                                                                              ub, fresh, enabled, reference)
                                 : tp_robust_controller_sample(&ctrl, omega_ref, omega, ia, ib, ua, ub, fresh, enabled);
    const SlipEstimates* e = &d.estimates;
    const double values[] = {d.command, d.torque, e->omega_motor, e->omega_roller, e->creepage, e->creep_force,
                             e->mu, e->mu0, e->mu0_std, e->epsilon, e->inertia, e->V, d.limit.positive,
                             d.limit.negative, d.limit.creepage_target, d.limit.adhesion_torque, d.limit.reason,
                             d.limited, ctrl.observer.refitted, ctrl.observer.driven};
    memcpy(out, values, sizeof values);
}
void controller_state(double* out) { tp_robust_controller_get_state(&ctrl, out); }
int controller_state_size(void) { return TP_ROBUST_CONTROLLER_STATE_SIZE; }
int controller_finite(void) { return tp_robust_controller_is_finite(&ctrl); }
void controller_save(void) { memcpy(saved, &ctrl, sizeof ctrl); }
void controller_restore(void) { memcpy(&ctrl, saved, sizeof ctrl); }
double controller_initial_target(double V, double mu0) { return tp_robust_controller_initial_target(&ctrl, V, mu0); }
double controller_mu0_std(void) { return ctrl.observer.tuning.mu0_std; }
void controller_counts(double* out) {
    out[0] = (double)ctrl.rigid.onsets; out[1] = (double)ctrl.rigid.manoeuvres; out[2] = ctrl.rigid.n_recent;
    out[3] = ctrl.observer.n_history; out[4] = ctrl.scale.count;
}
void controller_poison_J(void) { ctrl.observer.J = NAN; }

/* ---- the flux observer ---- */
static FluxObserver flux;
void flux_init(const double* machine) { const MachineParams m = machine_of(machine); tp_flux_observer_init(&flux, &m); }
void flux_start(double ia, double ib) { tp_flux_observer_start(&flux, ia, ib); }
void flux_step(double ia, double ib, double omega, double h) { tp_flux_observer_step(&flux, ia, ib, omega, h); }
double flux_torque(double ia, double ib) { return tp_flux_observer_torque(&flux, ia, ib); }
double flux_interval(double ua, double ub, double omega, double h) {
    return tp_flux_observer_interval_torque(&flux, ua, ub, omega, h);
}
void flux_state(double* out) { tp_flux_observer_get_state(&flux, out); }

/* ---- the adhesion limit ---- */
static AdhesionLimit limiter;
int limit_init(const double* rig, const double* contact, const double* limit, double h, char* message) {
    tp_error err;
    const RigParams r = rig_of(rig);
    const ContactParams c = contact_of(contact);
    const AdhesionLimitParams l = limit_of(limit);
    if (tp_adhesion_limit_params_check(&l, &err)) { message_of(&err, message); return -1; }
    tp_adhesion_limit_init(&limiter, &r, &c, &l, h);
    return 0;
}
void limit_target(double V, double mu0, double* out) { tp_adhesion_limit_target(&limiter, V, mu0, &out[0], &out[1]); }
void limit_limit(double creepage, double slip, double V, double mu0, int saturated, int limited, double omega,
                 double inertia, double torque, double T_max, double* out) {
    const Limit l = tp_adhesion_limit_limit(&limiter, creepage, slip, V, mu0, saturated, limited, omega, inertia,
                                            torque, T_max);
    out[0] = l.positive; out[1] = l.negative; out[2] = l.creepage_target; out[3] = l.adhesion_torque;
    out[4] = l.reason; out[5] = limiter.memory;
}

/* ---- the slip observer ---- */
static SlipObserver observer;
int observer_init(const double* rig, const double* contact, double h, const double* tuning, char* message) {
    tp_error err;
    const RigParams r = rig_of(rig);
    const ContactParams c = contact_of(contact);
    const SlipObserverTuning t = tuning_of(tuning);
    if (tp_slip_observer_tuning_check(&t, &err) || tp_slip_observer_init(&observer, &r, &c, h, &t, &err)) {
        message_of(&err, message);
        return -1;
    }
    return 0;
}
void observer_reset(double omega) { tp_slip_observer_reset(&observer, omega); }
void observer_predict(double gain, double dt, double gain_variance, double torque) {
    tp_slip_observer_predict(&observer, gain, dt, gain_variance, torque);
}
static void observer_outputs(double* out) {
    tp_slip_observer_get_state(&observer, out);
    const SlipEstimates e = tp_slip_observer_estimates(&observer);
    const double values[] = {e.omega_motor, e.omega_roller, e.creepage, e.creep_force, e.mu, e.mu0, e.mu0_std,
                             e.epsilon, e.inertia, e.V, observer.refitted, observer.driven, observer.innovation,
                             observer.innovation_std};
    memcpy(out + TP_SLIP_OBSERVER_STATE_SIZE, values, sizeof values);
}
void observer_update(double z, double* out) {
    tp_slip_observer_update(&observer, z);
    observer_outputs(out);
}
void observer_update_reference(double omega_roller, double r_roller, double* out) {
    tp_slip_observer_update_reference(&observer, omega_roller, r_roller);
    observer_outputs(out);
}

/* ---- the rigid body ---- */
void weights(double d, double* out) { tp_timing_weights(d, out); }
int rigid_check(const double* rigid, char* message) {
    tp_error err;
    const RigidBodyTuning t = rigid_of(rigid);
    if (tp_rigid_body_tuning_check(&t, &err)) { message_of(&err, message); return -1; }
    return 0;
}
"""

D = ctypes.c_double
P = ctypes.POINTER(ctypes.c_double)


class _Plain(np.ndarray):
    """An array whose @ is the C's plain loops (the sum over k ascending, each product rounded):
    numpy's @ goes through OpenBLAS, whose kernels fuse multiply-adds and may reorder."""

    def __matmul__(self, other):
        a, b = np.asarray(self).tolist(), np.asarray(other).tolist()
        if np.ndim(a) == 1 and np.ndim(b) == 1:
            return np.float64(_dot(a, b))
        if np.ndim(a) == 1:
            return np.array([_dot(a, [row[j] for row in b]) for j in range(len(b[0]))]).view(_Plain)
        if np.ndim(b) == 1:
            return np.array([_dot(row, b) for row in a]).view(_Plain)
        return np.array([[_dot(row, [r[j] for r in b]) for j in range(len(b[0]))] for row in a]).view(_Plain)

    def __rmatmul__(self, other):
        return _Plain.__matmul__(np.asarray(other).view(_Plain), self)


def _dot(a, b):
    total = a[0] * b[0]
    for x, y in zip(a[1:], b[1:]):
        total = total + x * y
    return total


class _PlainNumpy:
    """numpy for slip_observer, its arrays _Plain."""

    def __getattr__(self, name):
        function = getattr(np, name)
        if name in ("array", "zeros", "diag", "eye", "outer", "reshape"):
            return lambda *args, **kwargs: np.asarray(function(*args, **kwargs)).view(_Plain)
        return function


@pytest.fixture(params=["numpy", "plain"])
def products(request, monkeypatch):
    """The Python's 3x3 products as numpy has them (BLAS), or as plain loops in the C's order."""
    if request.param == "plain":
        monkeypatch.setattr(slip_observer, "np", _PlainNumpy())
    return request.param


@pytest.fixture(scope="module")
def lib(tmp_path_factory):
    return robust_library(tmp_path_factory.mktemp("robust"))


def robust_library(folder):
    """The C modules and WRAPPER compiled into ``folder``, loaded, with their signatures."""
    library = compile_physics(folder, MODULES, WRAPPER)
    library.controller_init.argtypes = [P, P, P, P, P, P, P, ctypes.c_char_p]
    library.controller_sample.argtypes = [D] * 6 + [ctypes.c_int, ctypes.c_int, P, P]
    library.controller_sample.restype = None
    for name in ("flux_torque", "flux_interval", "controller_initial_target", "controller_mu0_std"):
        getattr(library, name).restype = D
    for name, n in (("flux_start", 2), ("flux_step", 4), ("flux_torque", 2), ("flux_interval", 4),
                    ("observer_reset", 1), ("observer_predict", 4), ("controller_initial_target", 2)):
        getattr(library, name).argtypes = [D] * n
    library.observer_update.argtypes = [D, P]
    library.observer_update_reference.argtypes = [D, D, P]
    library.observer_init.argtypes = [P, P, D, P, ctypes.c_char_p]
    library.limit_limit.argtypes = [D] * 4 + [ctypes.c_int] * 2 + [D] * 4 + [P]
    library.limit_target.argtypes = [D, D, P]
    return library


def _array(values):
    return (D * len(values))(*values)


def _fields(obj, names):
    return [float(getattr(obj, n)) for n in names]


def _tuning_values(t):
    """SlipObserverTuning's values in the C struct's order (mu0_range as mu0_lo, mu0_hi)."""
    values = {f: getattr(t, f) for f in TUNING if f not in ("mu0_lo", "mu0_hi")}
    values["mu0_lo"], values["mu0_hi"] = t.mu0_range
    return [float(values[f]) for f in TUNING]


def _default_tuning_values(**changes):
    """SlipObserverTuning's values as the C takes them, without building it (it may refuse)."""
    values = dict(zip(TUNING, _tuning_values(SlipObserverTuning())))
    if "mu0_range" in changes:
        values["mu0_lo"], values["mu0_hi"] = changes.pop("mu0_range")
    values.update(changes)
    return [float(values[f]) for f in TUNING]


def _c_init(lib, machine, rig, contact, speed, tuning_values, limit_values, rigid_values=None):
    message = ctypes.create_string_buffer(600)
    status = lib.controller_init(_array(_fields(machine, MACHINE)), _array(_fields(rig, RIG)),
                                 _array(_fields(contact, CONTACT)), _array(_fields(speed, SPEED)),
                                 _array(tuning_values), _array(limit_values),
                                 None if rigid_values is None else _array(rigid_values), message)
    return status, message.value.decode()


# ---- the pieces alone -------------------------------------------------------------------
@pytest.mark.parametrize("machine", [MachineParams(), MachineParams(L_m=0.3, L_s=0.31, L_r=0.32, R_s=1.1, R_r=0.7,
                                                                   pole_pairs=3)])
def test_the_flux_observer_and_its_torques_are_pythons_bit_for_bit(lib, machine):
    rng = random.Random(11)
    python = FluxObserver(machine)
    lib.flux_init(_array(_fields(machine, MACHINE)))
    out = (D * 4)()
    i = (rng.uniform(-30, 30), rng.uniform(-30, 30))
    python.start(*i)
    lib.flux_start(*i)
    omega, h = 6.0, 1e-4
    for k in range(3000):
        i = (rng.uniform(-40, 40), rng.uniform(-40, 40))
        if rng.random() < 0.3:  # a new speed or interval: the cached coefficients computed again
            omega, h = rng.uniform(-80, 80), rng.choice([1e-4, 2e-4, 5e-5, rng.uniform(1e-5, 1e-3)])
        python.step(*i, omega, h)
        lib.flux_step(*i, omega, h)
        lib.flux_state(out)
        assert list(out) == python.get_state(), k
        assert lib.flux_torque(*i) == python.torque(*i)
        u, omega_start = (rng.uniform(-400, 400), rng.uniform(-400, 400)), rng.uniform(-80, 80)
        assert lib.flux_interval(*u, omega_start, h) == python.interval_torque(*u, omega_start, h), k


def test_the_timing_weights_are_pythons_bit_for_bit(lib):
    out = (D * 4)()
    step = 1.0 / 64.0
    for d in [*DELAYS, *(x + step for x in DELAYS), *(x - step for x in DELAYS), 2.9, 3.7, 1.0 - 1e-17]:
        lib.weights(D(d), out)
        assert tuple(out) == timing_weights(d), d


def test_the_adhesion_limit_target_and_limit_are_pythons_bit_for_bit(lib):
    rng = random.Random(5)
    rig, contact, h = RigParams(), ContactParams(), 1e-4
    params = AdhesionLimitParams()
    python = AdhesionLimit(rig, contact, params, h)
    message = ctypes.create_string_buffer(600)
    assert lib.limit_init(_array(_fields(rig, RIG)), _array(_fields(contact, CONTACT)),
                          _array(_fields(params, LIMIT)), D(h), message) == 0
    out = (D * 6)()
    for k in range(600):
        V = rng.choice([-1, 1]) * 10.0 ** rng.uniform(-3, 1.6)
        mu0 = rng.choice([rng.uniform(0.01, 1.0), 0.06, 0.55, 0.3 * (1 + rng.uniform(-0.01, 0.01))])
        lib.limit_target(V, mu0, out)
        assert tuple(out)[:2] == python.target(V, mu0), (k, V, mu0)
        T_max = rng.choice([1000.0, rng.uniform(100, 1000)])
        args = (rng.uniform(-0.08, 0.08), rng.uniform(-1, 1), V, mu0, rng.random() < 0.3, rng.random() < 0.5,
                rng.uniform(-30, 30), rng.uniform(0.1, 0.2), rng.uniform(-1.2, 1.2) * T_max, T_max)
        lim = python.limit(*args)
        lib.limit_limit(*args, out)
        memory = python.memory
        assert tuple(out) == (lim.positive, lim.negative, lim.creepage_target, lim.adhesion_torque, lim.reason,
                              memory), (k, args)


def _observer_pair(lib, tuning):
    rig, contact = RigParams(), ContactParams()
    python = SlipObserver(rig, contact, 1e-4, tuning)
    message = ctypes.create_string_buffer(600)
    assert lib.observer_init(_array(_fields(rig, RIG)), _array(_fields(contact, CONTACT)), D(1e-4),
                             _array(_tuning_values(tuning)), message) == 0
    return python


def _python_observer_outputs(o: SlipObserver):
    e = o.estimates()
    return [*o.get_state(), *(getattr(e, f) for f in ESTIMATES), float(o.refitted), float(o.driven), o.innovation,
            o.innovation_std]


def test_the_slip_observer_predict_and_update_are_pythons(lib, products):
    """A driven wheel on a rail whose friction drops unannounced (gates, window refits,
    relaxation to the prior); the 3x3 products may differ in the last bits (numpy's BLAS)."""
    rng = random.Random(2)
    tuning = SlipObserverTuning()
    python = _observer_pair(lib, tuning)
    python.reset(6.0)
    lib.observer_reset(6.0)
    n = SlipObserver.STATE_SIZE + len(ESTIMATES) + 4
    out = (D * n)()
    omega, slip, refits = 6.0, 0.0, 0
    rows_c, rows_py = [], []
    for k in range(2000):
        phase = (k // 250) % 4  # quiet, driving, slipping (a friction drop), braking
        torque = (0.0, 300.0, 300.0, -250.0)[phase] + rng.gauss(0.0, 2.0)
        if phase == 2:
            slip += 0.02 + rng.uniform(0, 0.01)
        else:
            slip *= 0.7
        gain = 1e-4 * torque / python.J
        omega += gain
        z = omega + 0.9 * slip + rng.gauss(0.0, 1e-3)
        gain_variance = (0.03 * gain) ** 2
        python.predict(gain, 1e-4, gain_variance, torque)
        lib.observer_predict(gain, 1e-4, gain_variance, torque)
        python.update(z)
        lib.observer_update(z, out)
        rows_c.append(list(out))
        rows_py.append(_python_observer_outputs(python))
        refits += python.refitted
    c, py = np.array(rows_c), np.array(rows_py)
    flags = slice(SlipObserver.STATE_SIZE + len(ESTIMATES), SlipObserver.STATE_SIZE + len(ESTIMATES) + 2)
    assert (c[:, flags] == py[:, flags]).all()  # the refits and the driven flag, sample by sample
    assert refits > 0
    if products == "plain":
        assert (c == py).all()
        return
    span = np.maximum(py.max(axis=0) - py.min(axis=0), np.abs(py).max(axis=0))
    span[span == 0] = 1.0
    relative = np.abs(c - py) / span
    assert relative.max() < OBSERVER_TOLERANCE, relative.max(axis=0)


# ---- the whole controller on recorded inputs ------------------------------------------------
def _recorded():
    frame = pd.read_csv(INPUTS)
    return [tuple(row) for row in frame[["omega_ref", "omega_motor", "i_a", "i_b", "i_c", "u_a", "u_b", "u_c"]]
            .itertuples(index=False)]


def _setup(noise_current=0.0, noise_speed=0.0):
    """The controller FMU's robust set-up with its default parameters (ReadhesionController._start)."""
    rig = RigParams()
    speed = speed_loop(1e-4, 1000.0, rig.J_total)
    r_speed = max(noise_speed ** 2, 1e-6)
    tuning = SlipObserverTuning(q_momentum=max(noise_current ** 2 * 1e-4, 1e-8), r_speed=r_speed, mu0_start=0.55)
    return MachineParams(), rig, ContactParams(), speed, tuning, AdhesionLimitParams()


def _python_outputs(python: RobustController, decision):
    e, lim = decision.estimates, decision.limit
    return [decision.command, decision.torque, *(getattr(e, f) for f in ESTIMATES), lim.positive, lim.negative,
            lim.creepage_target, lim.adhesion_torque, float(lim.reason), float(decision.limited),
            float(python.observer.refitted), float(python.observer.driven)]


def _feed(samples, noise=None, seed=0):
    """(omega_ref, omega, i_alpha, i_beta, u_alpha, u_beta, fresh) per sample, as the FMU's _sample
    makes them (fresh from the raw inputs, then the sensor noise, then Clarke)."""
    rng = random.Random(seed)
    last, fed = None, []
    for omega_ref, omega, *rest in samples:
        inputs = (omega, *rest)
        fresh = inputs != last
        last = inputs
        i_abc, u_abc = rest[:3], rest[3:]
        if noise:
            i_abc = [i + rng.gauss(0.0, noise[0]) for i in i_abc]
            u_abc = [u + rng.gauss(0.0, noise[1]) for u in u_abc]
            omega = omega + rng.gauss(0.0, noise[2])
        fed.append((omega_ref, omega, *abc_to_alpha_beta(*i_abc), *abc_to_alpha_beta(*u_abc), fresh))
    return fed


def _run(lib, fed, setup, enabled=True, restore_at=None):
    """Python and C side by side: their outputs and states per sample (numpy arrays); with
    restore_at, both are saved after that many samples, run on, and restored there (the Python
    as the FMU does: get_state and extras through JSON into a new controller) for the rest."""
    machine, rig, contact, speed, tuning, limit = setup
    python = RobustController(machine, rig, contact, speed, tuning, limit)
    assert _c_init(lib, machine, rig, contact, speed, _tuning_values(tuning), _fields(limit, LIMIT)) == (0, "")
    n_state = lib.controller_state_size()
    assert n_state == RobustController.STATE_SIZE
    out, state = (D * len(OUTPUTS))(), (D * n_state)()
    rows = {"c": [], "py": [], "c_state": [], "py_state": []}
    saved = None
    for k, (omega_ref, omega, ia, ib, ua, ub, fresh) in enumerate(fed):
        if k == restore_at:
            saved = json.dumps({"state": python.get_state(), "extras": python.extras()})
            lib.controller_save()
            for more in fed[k:k + 300]:  # run on past the save point: the restore must undo it
                python.sample(*more[:6], more[6], enabled)
                lib.controller_sample(*more[:6], more[6], enabled, None, out)
            restored = json.loads(saved)
            python = RobustController(machine, rig, contact, speed, tuning, limit)
            python.set_state(restored["state"])
            python.restore_extras(restored["extras"])
            lib.controller_restore()
        decision = python.sample(omega_ref, omega, ia, ib, ua, ub, fresh, enabled)
        lib.controller_sample(omega_ref, omega, ia, ib, ua, ub, fresh, enabled, None, out)
        rows["py"].append(_python_outputs(python, decision))
        rows["c"].append(list(out))
        lib.controller_state(state)
        rows["c_state"].append(list(state))
        rows["py_state"].append(python.get_state())
        assert bool(lib.controller_finite()) == python.is_finite()
    return {key: np.array(value) for key, value in rows.items()}, python


def _compare(rows, products, tolerance=1e-9):
    """The discrete decisions equal sample by sample; with plain products every output and state
    bit for bit, with numpy's within tolerance of each signal's range. Returns (worst relative
    difference of the outputs, its signal, share of samples bit for bit, worst of the states)."""
    c, py = rows["c"], rows["py"]
    for name in DISCRETE:
        j = OUTPUTS.index(name)
        flips = np.flatnonzero(c[:, j] != py[:, j])
        assert flips.size == 0, f"{name} differs at samples {flips[:10]}"

    def relative(a, b):
        span = b.max(axis=0) - b.min(axis=0)
        span = np.where(span > 0, span, np.maximum(np.abs(b).max(axis=0), 1.0))
        return np.where(a == b, 0.0, np.abs(a - b)) / span

    diff, state_diff = relative(c, py), relative(rows["c_state"], rows["py_state"])
    worst = int(np.argmax(diff.max(axis=0)))
    stats = diff.max(), OUTPUTS[worst], float((c == py).all(axis=1).mean()), state_diff.max()
    if products == "plain":
        assert (c == py).all() and (rows["c_state"] == rows["py_state"]).all(), stats
    else:
        assert stats[0] < tolerance and stats[3] < tolerance, stats
    return stats


@pytest.fixture(scope="module")
def recorded():
    return _recorded()


def test_the_excerpt_has_a_slip_episode_and_a_recovery(recorded):
    frame = pd.read_csv(INPUTS)
    assert len(frame) < 10000 and INPUTS.stat().st_size < 1e6
    steps = frame["omega_ref"][frame["omega_ref"].diff() != 0]
    assert list(steps) == [6.283185307179586, 9.42477796076938, 6.283185307179586]  # the steps at 2.5 s, 3.0 s
    assert frame["time"].iloc[0] < 2.5 < 3.0 < frame["time"].iloc[-1]


def test_the_controller_on_recorded_inputs_is_pythons(lib, recorded, products):
    rows, python = _run(lib, _feed(recorded), _setup())
    _compare(rows, products)
    reasons = set(rows["py"][:, OUTPUTS.index("reason")])
    assert {1.0, 2.0, 3.0} <= reasons  # the drive's limit, the adhesion limit, the creepage feedback
    assert rows["py"][:, OUTPUTS.index("refitted")].any()  # the unannounced friction drop found by a refit
    assert python.rigid.onsets == 2 and python.rigid.manoeuvres == 1 and python.scale.value != 1.0
    counts = (D * 5)()
    lib.controller_counts(counts)
    assert list(counts[:2]) == [python.rigid.onsets, python.rigid.manoeuvres]


def test_the_controller_with_measurement_noise_is_pythons(lib, recorded, products):
    noise = (0.5, 2.0, 2e-3)  # current [A], voltage [V], speed [rad/s]
    rows, _ = _run(lib, _feed(recorded, noise=noise, seed=42), _setup(noise[0], noise[2]))
    _compare(rows, products)


def test_the_controller_with_repeated_inputs_is_pythons(lib, recorded, products):
    """A plant stepping every other sample: each input twice, the second not fresh."""
    twice = [row for row in recorded[::2] for _ in range(2)]
    fed = _feed(twice)
    assert sum(not f[-1] for f in fed) == len(fed) // 2
    rows, _ = _run(lib, fed, _setup())
    _compare(rows, products, REFIT_TOLERANCE)


def test_the_controller_without_readhesion_control_is_pythons(lib, recorded, products):
    rows, _ = _run(lib, _feed(recorded[:2500]), _setup(), enabled=False)
    _compare(rows, products)
    assert (rows["c"][:, OUTPUTS.index("positive")] == 1000.0).all()


@pytest.mark.parametrize("at", [310, 420])  # in the slip episode (an onset being scored; the refit)
def test_a_state_saved_and_restored_gives_the_same_continuation(lib, recorded, at, products):
    fed = _feed(recorded[:1500])
    straight, _ = _run(lib, fed, _setup())
    rows, _ = _run(lib, fed, _setup(), restore_at=at)
    for key in rows:  # the Python's own restore continues as if uninterrupted, and so does the C
        assert (rows[key] == straight[key]).all(), key
    _compare(rows, products)


def test_the_initial_outputs_are_pythons(lib):
    machine, rig, contact, speed, tuning, limit = _setup()
    python = RobustController(machine, rig, contact, speed, tuning, limit)
    _c_init(lib, machine, rig, contact, speed, _tuning_values(tuning), _fields(limit, LIMIT))
    for omega in (0.0, 6.283185307179586, -9.42477796076938, 150.0):
        V = omega * rig.R_wheel / rig.gear_ratio
        assert lib.controller_initial_target(V, tuning.mu0_start) == python.limiter.target(V, tuning.mu0_start)[0]
    assert lib.controller_mu0_std() == python.observer.tuning.mu0_std
    assert lib.controller_finite() == 1
    lib.controller_poison_J()
    assert lib.controller_finite() == 0


# ---- parameter errors ---------------------------------------------------------------------
@pytest.mark.parametrize("changes", [{"force_share": 1.0}, {"force_share": -0.1}, {"creepage_cap": 0.0},
                                     {"creepage_cap": 1.5}, {"probe_share": math.nan},
                                     {"response_samples": 0.5}, {"probe_growth": math.inf}])
def test_a_bad_limit_is_refused_with_pythons_message(lib, changes):
    with pytest.raises(ParameterError) as python:
        AdhesionLimitParams(**changes)
    values = {**{f: getattr(AdhesionLimitParams(), f) for f in LIMIT}, **changes}
    machine, rig, contact, speed, tuning, _ = _setup()
    assert _c_init(lib, machine, rig, contact, speed, _tuning_values(tuning), [values[f] for f in LIMIT]) == (
        -1, f"ParameterError: {python.value}")


@pytest.mark.parametrize("changes", [{"momentum_error": -1.0}, {"q_momentum": 0.0}, {"q_slip": -1e-6},
                                     {"r_speed": math.inf}, {"mu0_std": math.nan}, {"refit_std": 0.0},
                                     {"innovation_gate": -9.0}, {"mu0_range": (0.5, 0.1)},
                                     {"mu0_range": (0.0, 1.0)}, {"mu0_start": 2.0}, {"mu0_start": 0.005}])
def test_a_bad_tuning_is_refused_with_pythons_message(lib, changes):
    with pytest.raises(ParameterError) as python:
        SlipObserverTuning(**changes)
    machine, rig, contact, speed, _, limit = _setup()
    assert _c_init(lib, machine, rig, contact, speed, _default_tuning_values(**changes), _fields(limit, LIMIT)) == (
        -1, f"ParameterError: {python.value}")


@pytest.mark.parametrize("changes", [{"quiet_samples": 1}, {"quiet_torque": 0.0}, {"voltage_error": math.nan},
                                     {"model_error": -0.03}])
def test_a_bad_rigid_body_tuning_is_refused_with_pythons_message(lib, changes):
    with pytest.raises(ParameterError) as python:
        RigidBodyTuning(**changes)
    values = {**{f: getattr(RigidBodyTuning(), f) for f in RIGID}, **changes}
    machine, rig, contact, speed, tuning, limit = _setup()
    assert _c_init(lib, machine, rig, contact, speed, _tuning_values(tuning), _fields(limit, LIMIT),
                   [float(values[f]) for f in RIGID]) == (-1, f"ParameterError: {python.value}")


def test_a_quiet_spell_beyond_the_c_capacity_is_refused(lib):
    message = ctypes.create_string_buffer(600)
    values = {**{f: getattr(RigidBodyTuning(), f) for f in RIGID}, "quiet_samples": 10000}
    RigidBodyModel(1.0, RigidBodyTuning(quiet_samples=10000))  # the Python has no bound
    assert lib.rigid_check(_array([float(values[f]) for f in RIGID]), message) == -1
    assert message.value.decode() == "ParameterError: RigidBodyTuning.quiet_samples must be at most 256, got 10000"


def test_a_bad_sample_time_and_machine_are_refused_with_pythons_message(lib):
    rig, contact = RigParams(), ContactParams()
    with pytest.raises(ParameterError) as python:
        SlipObserver(rig, contact, 0.0)
    message = ctypes.create_string_buffer(600)
    assert lib.observer_init(_array(_fields(rig, RIG)), _array(_fields(contact, CONTACT)), D(0.0),
                             _array(_tuning_values(SlipObserverTuning())), message) == -1
    assert message.value.decode() == f"ParameterError: {python.value}"
    with pytest.raises(ParameterError) as python:
        MachineParams(L_m=0.5)
    _, rig, contact, speed, tuning, limit = _setup()
    bad = SimpleNamespace(**{**{f: getattr(MachineParams(), f) for f in MACHINE}, "L_m": 0.5})
    assert _c_init(lib, bad, rig, contact, speed, _tuning_values(tuning), _fields(limit, LIMIT)) == (
        -1, f"ParameterError: {python.value}")

