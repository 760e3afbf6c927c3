"""The robust controller's parts in-process, each safeguard on its own with a synthetic signal:
the flux observer and its volt-second torque, the torque scale, the rigid body's inertia and
timing, the slip observer's refit, window test, relaxation and idle consistency, and the
adhesion limit's target, memory, probe and creepage feedback (docs/estimator.md)."""
import math

import numpy as np
import pytest

from traction_physics import machine
from traction_physics.adhesion_limit import (ADHESION_LIMIT, CREEPAGE_FEEDBACK, DRIVE_LIMIT, AdhesionLimit,
                                             AdhesionLimitParams)
from traction_physics.flux_observer import FluxObserver, TorqueScale
from traction_physics.parameters import ContactParams, MachineParams, RigParams, speed_loop
from traction_physics.polach import TABLE1, optimum_creepage, polach_force
from traction_physics.rigid_body import DELAYS, RigidBodyModel, RigidBodyTuning, timing_weights
from traction_physics.robust_controller import RobustController
from traction_physics.slip_observer import SlipObserver, SlipObserverTuning

M, R, C = MachineParams(), RigParams(), ContactParams()
H = 1e-4
PSI = 5.0
I_D = PSI / M.L_m  # the magnetising current of 5 Wb


# ---- flux observer and torque scale ------------------------------------------------------

def test_the_flux_of_a_standing_current_is_L_m_i_and_gives_no_torque():
    flux = FluxObserver(M)
    flux.start(I_D, 0.0)
    for _ in range(2000):
        flux.step(I_D, 0.0, 0.0, H)
    assert flux.psi == pytest.approx(complex(PSI, 0.0), abs=1e-12)
    assert flux.torque(I_D, 0.0) == pytest.approx(0.0, abs=1e-9)


def test_a_quadrature_current_gives_eq_3_12_torque_k_T_psi_i_q():
    flux = FluxObserver(M)
    flux.start(I_D, 0.0)
    assert flux.torque(I_D, 20.0) == pytest.approx(M.torque_constant * PSI * 20.0, rel=1e-12)


def test_the_volt_second_torque_of_an_interval_is_the_machines_mean_torque():
    """A voltage step held over one interval: the machine integrated finely (exact ZOH in 1000
    pieces) gives the true mean torque; the observer, told the true flux at the start, gets it
    from the mean voltage and the end currents within 0.5 %, where the trapezoid of the end
    torques is off by several percent."""
    k = machine.MachineCoefficients.of(M)
    omega = 2 * math.pi
    x = (I_D, 0.0, PSI, 0.0)
    u = (40.0, 430.0)
    pieces, torques = 1000, []
    state = x
    for _ in range(pieces):
        torques.append(machine.torque(k, *state))
        state = machine.step_exact(k, *state, M.pole_pairs * omega, *u, H / pieces)
    torques.append(machine.torque(k, *state))
    true_mean = float(np.mean(0.5 * (np.array(torques[:-1]) + np.array(torques[1:]))))
    flux = FluxObserver(M)
    flux.start(x[0], x[1])
    flux.psi = complex(x[2], x[3])
    flux.step(state[0], state[1], omega, H)
    estimate = flux.interval_torque(*u, omega, H)
    trapezoid = 0.5 * (torques[0] + torques[-1])
    assert abs(estimate / true_mean - 1) < 0.005
    assert abs(trapezoid / true_mean - 1) > 0.02


def test_the_torque_scale_learns_from_a_steady_command_held_at_the_limit_only():
    scale = TorqueScale()
    for _ in range(50):  # not held: nothing learnt
        scale.observe(80.0, 100.0, held=False)
    assert scale.value == 1.0
    for _ in range(1000):  # held and steady: the estimate is 0.8 of the command
        scale.observe(80.0, 100.0, held=True)
    assert scale.value == pytest.approx(0.8, abs=1e-3)
    for k in range(100):  # held but changing (and the estimate now the command): nothing more
        command = 200.0 * 1.1 ** (k % 8)
        scale.observe(command, command, held=True)
    assert scale.value == pytest.approx(0.8, abs=1e-3)


# ---- the rigid body ------------------------------------------------------------------------

@pytest.mark.parametrize("d", DELAYS)
def test_the_timing_weights_share_the_interval_and_are_continuous(d):
    w = timing_weights(d)
    assert sum(w) == pytest.approx(1.0, abs=1e-15) and min(w) >= 0.0
    assert timing_weights(d + 1e-9) == pytest.approx(w, abs=1e-7)


def test_zero_delay_is_the_trapezoid_and_one_the_trapezoid_a_sample_late():
    assert timing_weights(0.0) == (0.5, 0.5, 0.0, 0.0)
    assert timing_weights(1.0) == (0.0, 0.5, 0.5, 0.0)


def drive_rigid_body(model, J_true, manoeuvres, delay=0, slip=lambda k: 0.0):
    """Quiet spells and torque pulses; the measured speed is the true rigid body's (its impulse
    delayed by ``delay`` samples) plus ``slip(k)`` (a wheel's excursion that returns)."""
    omega, torques, k = 5.0, [0.0] * 8, 0
    for quiet, pulse, level in manoeuvres:
        for torque in [0.0] * quiet + [level] * pulse:
            torques.insert(0, torque)
            impulse = H * 0.5 * (torques[delay] + torques[delay + 1])
            omega += impulse / J_true
            model.gain(torque, H)
            model.observe(omega + slip(k), settled=abs(torque) < 1.0 or slip(k) == 0.0, dt=H)
            k += 1


def test_the_inertia_is_learnt_from_momentum_between_quiet_spells_even_through_a_slip():
    J_true = R.J_total
    model = RigidBodyModel(1.1 * J_true, RigidBodyTuning(speed_variance=1e-10))
    # a slip of 0.3 rad/s in the middle of the first pulse, gone by its end
    bump = lambda k: 0.3 * math.sin(math.pi * (k - 40) / 20) if 40 <= k < 60 else 0.0
    drive_rigid_body(model, J_true, [(40, 20, 300.0), (40, 20, -300.0), (40, 1, 0.0)], slip=bump)
    assert model.manoeuvres >= 1
    assert model.J == pytest.approx(J_true, rel=0.02)  # the samples' impulse: the trapezoid, exact here


def test_the_delay_is_learnt_from_onsets_and_applied_at_the_next_quiet_spell():
    model = RigidBodyModel(R.J_total, RigidBodyTuning(speed_variance=1e-10))
    before = model.gain_variance()
    drive_rigid_body(model, R.J_total, [(40, 20, 300.0), (40, 20, -300.0), (40, 1, 0.0)], delay=1)
    assert model.delay == pytest.approx(1.0, abs=0.1)
    assert model.delay_var < 0.1 ** 2
    model.gain(300.0, H)  # a torque step: its gain's variance now the shape's, not the timing's
    after = model.gain_variance()
    model2 = RigidBodyModel(R.J_total)
    model2.gain(300.0, H)
    assert after < 0.1 * model2.gain_variance()
    assert before == 0.0


# ---- the slip observer ---------------------------------------------------------------------

def observer(r_speed=1e-8, **tuning):
    obs = SlipObserver(R, C, H, SlipObserverTuning(r_speed=r_speed, **tuning))
    obs.reset(6.0)
    return obs


def simulate(obs, truth, torques):
    """Run ``obs`` on the speeds a ``truth`` observer (the same model, its own friction, no
    measurement) predicts for the torque sequence; the gains are the rigid body's at the model's J."""
    for T in torques:
        gain = H * T / R.J_total
        truth.predict(gain, H, 0.0, T)
        z = float(truth.x[0] + (1 - truth._rho) * truth.x[1])
        obs.predict(gain, H, 0.0, T)
        obs.update(z)
        yield z


def test_in_adhesion_the_slip_stays_at_the_creep_laws_and_nothing_is_refitted():
    obs, truth = observer(), observer()
    refits = 0
    for _ in simulate(obs, truth, [200.0] * 50 + [0.0] * 50):
        refits += obs.refitted
    assert refits == 0
    assert abs(obs.estimates().creepage) < 1e-4 and obs.x[2] == pytest.approx(0.55)


def test_an_unannounced_friction_drop_is_refitted_within_two_samples():
    obs, truth = observer(), observer()
    truth.x[2] = 0.06
    refitted_at = None
    for k, _ in enumerate(simulate(obs, truth, [500.0] * 6)):
        if obs.refitted and refitted_at is None:
            refitted_at = k
    assert refitted_at is not None and refitted_at <= 1
    assert obs.x[2] == pytest.approx(0.06, rel=0.1)
    assert obs.estimates().creepage == pytest.approx(truth.estimates().creepage, abs=0.005)


def test_innovations_each_below_the_gate_but_beyond_it_together_refit_the_friction(monkeypatch):
    """A slow slip (a small excess of torque over the rail's) whose samples each miss by less
    than three standard deviations: the window of three catches it."""
    windows = []
    refit = SlipObserver._refit_window

    def spy(self, j):
        windows.append([normalised for _, _, normalised in self._history[-j:]])
        return refit(self, j)

    monkeypatch.setattr(SlipObserver, "_refit_window", spy)
    obs, truth = observer(r_speed=2e-5), observer()
    truth.x[2] = 0.2
    refitted_at = next(k for k, _ in enumerate(simulate(obs, truth, [380.0] * 12)) if obs.refitted)
    assert refitted_at == 2 and len(windows[-1]) == 3
    assert max(abs(v) for v in windows[-1]) < 3.0 < abs(sum(windows[-1])) / math.sqrt(3)
    assert obs.x[2] == pytest.approx(0.2, rel=0.1)


def test_a_single_outlier_in_adhesion_is_not_taken_for_a_friction_change():
    truth = observer()
    zs = list(simulate(observer(), truth, [300.0] * 10))
    obs2 = observer(r_speed=1e-6)
    for k, z in enumerate(zs):
        obs2.predict(H * 300.0 / R.J_total, H, 0.0, 300.0)
        obs2.update(z + (2.5e-3 if k == 5 else 0.0))  # 2.5 standard deviations once
        assert not obs2.refitted
    assert obs2.x[2] == pytest.approx(0.55, abs=0.01)


def test_at_zero_torque_a_phantom_slip_decays_and_the_friction_returns_to_its_prior():
    obs = observer()
    obs.x[1], obs.x[2] = -0.25, 0.01  # a slip estimated at near-zero friction
    for _ in range(800):  # 80 ms at zero torque, the speed constant
        obs.predict(0.0, H, 0.0, 0.0)
        obs.update(6.0 + (1 - obs._rho) * -0.25)
    assert abs(obs.estimates().creepage) < 1e-3
    assert obs.x[2] > 0.3


def test_at_idle_torque_a_lasting_speed_offset_moves_the_momentum_speed_not_the_slip():
    """The torque model got a transient wrong: the speed runs 0.05 rad/s (50 standard
    deviations of the measurement) above the momentum speed at zero torque. A wheel
    without torque cannot hold a slip, so the offset is the momentum's: the slip estimate
    stays near zero instead of growing with every sample."""
    obs = observer(r_speed=1e-6)
    for _ in range(300):  # 30 ms at rest: the filter's variances settle
        obs.predict(0.0, H, 0.0, 0.0)
        obs.update(6.0)
    worst = 0.0
    for _ in range(200):  # 20 ms at zero torque, the speed 0.05 rad/s off
        obs.predict(0.0, H, 0.0, 0.0)
        obs.update(6.05)
        worst = max(worst, abs(obs.estimates().creepage))
    assert worst < 1e-3  # taken for slip, the offset reads as 4.7 % creepage
    assert float(obs.x[0]) == pytest.approx(6.05, abs=1e-3)


def test_a_driven_miss_is_still_taken_for_slip():
    """The same offset while the wheel is driven at 300 N.m raises the slip's variance
    (the friction moved), not the momentum's: the momentum speed keeps its model."""
    obs = observer(r_speed=1e-6)
    gain = H * 300.0 / R.J_total
    obs.predict(gain, H, 0.0, 300.0)
    before = obs.P.copy()
    obs._history.clear()  # the gate alone, not the onset test's window
    obs._correct(float(obs.x[0]) + 0.05)
    assert obs.P[0, 0] <= before[0, 0]


def test_a_refit_keeps_at_least_refit_std_of_its_friction_as_uncertainty(monkeypatch):
    """Noise-free samples fix the fit's curvature to a few per mille of mu0; the variance the
    refit starts its replay from is still refit_std of the friction (the samples after it
    narrow it as far as they can)."""
    started = []
    replay = SlipObserver._replay

    def spy(self, window, mu0, variance):
        started.append((mu0, variance))
        return replay(self, window, mu0, variance)

    monkeypatch.setattr(SlipObserver, "_replay", spy)
    obs, truth = observer(), observer()
    truth.x[2] = 0.06
    list(simulate(obs, truth, [500.0] * 3))
    mu0, variance = started[0]
    assert mu0 == pytest.approx(0.06, rel=0.05)
    assert math.sqrt(variance) == pytest.approx(obs.tuning.refit_std * mu0, rel=1e-9)


def test_the_friction_estimate_holds_for_mu0_hold_before_it_relaxes():
    obs = observer()
    obs.x[2] = 0.06
    obs.unobserved = 0.0
    for _ in range(int(0.015 / H)):  # 15 ms, less than mu0_hold
        obs.predict(0.0, H, 0.0, 0.0)
        obs.update(float(obs.x[0]))
    assert obs.x[2] == pytest.approx(0.06, abs=1e-9)
    for _ in range(int(0.1 / H)):
        obs.predict(0.0, H, 0.0, 0.0)
        obs.update(float(obs.x[0]))
    assert obs.x[2] == pytest.approx(0.55, abs=0.01)


# ---- the adhesion limit --------------------------------------------------------------------

def limiter():
    return AdhesionLimit(R, C, AdhesionLimitParams(), H)


def test_the_target_creepage_at_rig_speed_is_where_the_force_reaches_97_percent_of_its_peak():
    lim = limiter()
    gamma, F = lim.target(0.21, 0.06)
    cond = TABLE1["low"]
    peak = max(polach_force(cond, C, R.F_N, g, 0.21) for g in np.linspace(1e-4, 1.0, 4000))
    assert polach_force(cond, C, R.F_N, gamma, 0.21) == pytest.approx(0.97 * peak, rel=0.01)
    assert 0.015 < gamma < 0.03
    assert lim.target(0.21, 0.3)[0] == 0.03  # the curve levels off beyond the cap at wet


def test_at_line_speed_the_target_lies_on_the_stable_side_of_the_peak():
    gamma, _ = limiter().target(10.0, 0.3)
    gamma_opt, _ = optimum_creepage(TABLE1["wet"], C, R.F_N, 10.0)
    assert gamma < gamma_opt


def test_before_any_slip_there_is_no_limit_then_the_rails_adhesion_is_remembered():
    lim = limiter()
    args = dict(creepage=0.0, slip=0.0, V=0.21, omega_motor=6.3, inertia=R.J_total, torque=0.0, T_max=1000.0)
    free = lim.limit(mu0=0.55, saturated=False, limited=False, **args)
    assert free.positive == free.negative == 1000.0 and free.reason == DRIVE_LIMIT
    slipping = lim.limit(mu0=0.06, saturated=True, limited=False, **args)
    assert slipping.positive == pytest.approx(slipping.adhesion_torque) and slipping.reason == ADHESION_LIMIT
    later = lim.limit(mu0=0.55, saturated=False, limited=False, **args)
    assert later.positive == later.negative == pytest.approx(slipping.adhesion_torque)


def test_a_remembered_limit_that_holds_an_adhering_wheel_is_probed_up_until_released():
    lim = limiter()
    args = dict(creepage=0.0, slip=0.0, V=0.21, omega_motor=6.3, inertia=R.J_total, T_max=1000.0)
    lim.limit(mu0=0.06, saturated=True, limited=False, torque=0.0, **args)
    remembered = lim.memory
    lim.limit(mu0=0.55, saturated=False, limited=True, torque=0.5 * remembered, **args)
    assert lim.memory == remembered  # the motor has not reached the limit yet: no probe
    lim.limit(mu0=0.55, saturated=False, limited=True, torque=remembered, **args)
    assert lim.memory == pytest.approx(3 * remembered)
    for _ in range(5):
        lim.limit(mu0=0.55, saturated=False, limited=True, torque=lim.memory, **args)
    assert math.isinf(lim.memory)


def test_the_creepage_feedback_cuts_the_limit_in_the_slips_direction_only():
    lim = limiter()
    args = dict(V=0.21, mu0=0.06, saturated=True, limited=True, omega_motor=6.3, inertia=R.J_total,
                torque=100.0, T_max=1000.0)
    calm = lim.limit(creepage=-0.01, slip=0.06, **args)
    slipping = lim.limit(creepage=-0.05, slip=0.3, **args)
    assert slipping.reason == CREEPAGE_FEEDBACK
    assert slipping.positive < calm.positive and slipping.negative == calm.negative
    scale = lim._rho * R.J_total * 6.3
    expected = calm.positive - scale / (2 * H) * (0.05 - slipping.creepage_target)
    assert slipping.positive == pytest.approx(max(expected, 0.0), abs=1e-9)


# ---- the controller ------------------------------------------------------------------------

def controller():
    return RobustController(M, R, C, speed_loop(H, 1000.0, R.J_total), SlipObserverTuning(),
                            AdhesionLimitParams())


def test_a_repeated_sample_is_not_a_measurement():
    ctrl = controller()
    args = (2 * math.pi, 2 * math.pi, I_D, 0.0, 0.0, 0.0)
    ctrl.sample(*args, fresh=True, enabled=True)
    ctrl.sample(*args[:2], I_D, 5.0, 0.0, 0.0, fresh=True, enabled=True)
    state = ctrl.observer.x.copy()
    ctrl.sample(*args[:2], I_D, 5.0, 0.0, 0.0, fresh=False, enabled=True)
    assert np.array_equal(ctrl.observer.x, state)
    assert ctrl.waited == pytest.approx(H)  # the next prediction spans both samples


def test_plain_control_reports_no_limit():
    ctrl = controller()
    decision = ctrl.sample(2 * math.pi + 1, 2 * math.pi, I_D, 0.0, 0.0, 0.0, fresh=True, enabled=False)
    assert decision.limit.positive == decision.limit.negative == 1000.0 and not decision.limited


def test_the_torque_scale_does_not_learn_at_the_drives_own_limit(monkeypatch):
    """The speed loop asks for T_max and the machine, at its voltage limit, gives 70 % of
    it: that is the drive's limit, not a scale of the torque estimate (at the adhesion
    limit the same ratio would be learnt: test_the_torque_scale_learns...)."""
    ctrl = controller()
    monkeypatch.setattr(ctrl.flux, "torque", lambda i_alpha, i_beta: 700.0)
    monkeypatch.setattr(ctrl.flux, "interval_torque", lambda *args: 700.0)
    omega = 2 * math.pi
    for _ in range(200):
        decision = ctrl.sample(omega + 50.0, omega, I_D, 0.0, 0.0, 0.0, fresh=True, enabled=True)
        omega += H * 700.0 / R.J_total
    assert decision.command == pytest.approx(1000.0) and decision.limit.reason == DRIVE_LIMIT
    assert ctrl.scale.value == 1.0


def _train_observer_run(J_model_factor: float, reference: bool, creepage: float = 0.0, seconds: float = 1.0) -> float:
    """The slip observer on a train (the line-speed rig: the vehicle at the roller) driven at a
    steady 100 N.m in adhesion at ``creepage``, its model's inertia ``J_model_factor`` times the
    train's; the estimated creepage at the end."""
    train = RigParams(J_roller=41.683)
    model = RigParams(J_roller=41.683 * J_model_factor)
    obs = SlipObserver(model, C, H, SlipObserverTuning(r_speed=1e-6))
    ratio = train.R_wheel / (train.gear_ratio * train.R_roller)
    omega, T = 300.0, 100.0
    roller_per_motor = (1.0 + 0.5 * creepage) / (1.0 - 0.5 * creepage)  # eq. 2-12, V the mean speed
    obs.reset(omega)
    rho = model.J_eqv / model.J_total  # the observer starts where the train is: slip s, momentum speed
    s = omega * (1.0 - roller_per_motor)
    obs.x[:2] = (omega - (1.0 - rho) * s, s)
    for _ in range(round(seconds / H)):
        omega += T * H / train.J_total  # the train accelerating as one body, at a steady creepage
        gain = T * H / model.J_total
        # the gain's variance as RobustController gives it with a speed reference: the inertia's prior spread
        obs.predict(gain, H, (0.15 * gain) ** 2 if reference else 0.0, T)
        obs.update(omega)
        if reference:
            obs.update_reference(omega * ratio * roller_per_motor, 1e-6)
    return obs.estimates().creepage


def test_a_speed_reference_keeps_a_heavier_models_train_from_reading_as_a_slip():
    """Sustained traction in adhesion, the model's train 10 % heavier: from the motor's speed alone the
    observer takes the train's extra acceleration for a creepage drifting away (docs/line-speed.md);
    with the roller's measured speed (the speed reference) it stays at the creepage the force needs."""
    needed = -0.00364  # the creepage of 1365 N a wheel at 10 m/s on dry rail (the right model settles there)
    assert _train_observer_run(1.0, reference=False, creepage=needed) == pytest.approx(needed, abs=3e-4)
    assert abs(_train_observer_run(1.1, reference=False, creepage=needed) - needed) > 3e-3
    assert _train_observer_run(1.1, reference=True, creepage=needed) == pytest.approx(needed, abs=3e-4)
