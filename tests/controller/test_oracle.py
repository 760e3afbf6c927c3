"""The oracle (traction_physics.oracle, the OracleController FMU, docs/robustness.md "The oracle"):
the reference controller that sees the rig's true contact a loop delay late, whose peak creepage
is the physical bound criterion (a) judges a controller against. bench/oracle_bound.py gives the
bound from the same logic in a loop of its own; the FMU in a scenario must give the same peak."""
import math
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from cosim.fmu.fmu_info import variables_of
from cosim.master.run import run_scenario
from cosim.sweep.oracle import oracle_document
from traction_physics.adhesion_limit import AdhesionLimit, AdhesionLimitParams
from traction_physics.oracle import CUT, NO_LIMIT, RAIL_LIMIT, Oracle, OracleParams, RailCapacity
from traction_physics.parameters import ContactParams, ParameterError, RigParams

PROJECT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(PROJECT / "bench"))

from oracle_bound import peak_creepage  # noqa: E402

WET_LIMIT = 452.0  # N.m: the remembered limit the paper scenario's 2.5 s step starts with
RIG, CONTACT = RigParams(), ContactParams()


def oracle(lag=1, **given) -> Oracle:
    return Oracle(RIG, CONTACT, OracleParams(lag=lag, **given))


# ---- the logic --------------------------------------------------------------------

def test_dry_rail_adhesion_at_speed_is_no_slip():
    # the paper's dry phase without control peaks at 1.41 % creepage, 70 % of mu F_N: carried
    o = oracle(lag=0)
    limit = o.sample(-0.0141, 0.55, 742.0)
    assert (limit.torque, limit.reason, o.cutting) == (math.inf, NO_LIMIT, False)


def test_a_saturated_contact_under_a_command_beyond_the_peak_is_cut():
    o = oracle(lag=0)
    limit = o.sample(-0.0079, 0.06, 452.0)  # the first slipping sample of the low phase: eps 11
    assert (limit.torque, limit.reason) == (0.0, CUT)


def test_a_saturated_contact_under_a_command_it_carries_teaches_the_limit_without_a_cut():
    o = oracle(lag=0)
    carried = o.capacity.torque(0.55)
    limit = o.sample(-0.03, 0.55, 0.9 * o.capacity.peak_torque(0.55))
    assert (limit.torque, limit.reason, o.cutting) == (carried, RAIL_LIMIT, False)
    assert o.friction == 0.55


@pytest.mark.parametrize("lag", [0, 1, 2])
def test_the_cut_comes_lag_samples_after_the_contact_saturates(lag):
    o = oracle(lag=lag)
    creepages = [0.0, 0.0, -0.0079, -0.037, -0.076, -0.11, -0.15]
    cut_at = next(k for k, gamma in enumerate(creepages) if o.sample(gamma, 0.06, 452.0).reason == CUT)
    assert cut_at == 2 + lag


def test_the_cut_ends_when_the_wheel_it_sees_re_adheres_and_the_rail_s_limit_holds():
    o = oracle(lag=0)
    carried_creepage = o.capacity.creepage(0.06)
    reasons = [o.sample(gamma, 0.06, 452.0).reason for gamma in (-0.0079, -0.05, -0.04, 0.5 * -carried_creepage)]
    assert reasons == [CUT, CUT, CUT, RAIL_LIMIT]
    assert o.memory == pytest.approx(o.capacity.torque(0.06))


def test_what_the_rail_carries_is_the_robust_limiters_adhesion_torque_at_the_true_friction():
    # RailCapacity reads the creep curve at mu held (97 % of its asymptote); the robust limiter at
    # mu0, mu falling with the slip velocity (97 % of its peak): at the rig's speeds (0.2 to 0.6 m/s),
    # where mu falls by under 0.5 % over the creepage carried, the same T_adh within 1.5 %
    capacity = RailCapacity(RIG, CONTACT, OracleParams())
    limiter = AdhesionLimit(RIG, CONTACT, AdhesionLimitParams(), 1e-4)
    torque_per_force = 2.0 * RIG.R_wheel / RIG.gear_ratio / (1 - RIG.J_eqv / RIG.J_total)  # eq. 4-1
    for mu0 in (0.03, 0.06, 0.1, 0.3, 0.55):
        for V in (0.21, 0.63):
            assert capacity.torque(mu0) == pytest.approx(torque_per_force * limiter.target(V, mu0)[1], rel=0.015)


def test_the_oracle_state_round_trips():
    o = oracle(lag=2)
    for gamma in (0.0, -0.0079, -0.037):
        o.sample(gamma, 0.06, 452.0)
    state = o.get_state()
    assert len(state) == Oracle.STATE_SIZE
    copy = oracle(lag=2)
    copy.set_state(state)
    assert [copy.sample(g, 0.06, 0.0) for g in (-0.05, -0.01)] == [o.sample(g, 0.06, 0.0) for g in (-0.05, -0.01)]


@pytest.mark.parametrize("given", [{"lag": -1}, {"lag": 9}, {"lag": 1.5}, {"force_share": 1.0},
                                   {"saturation_epsilon": 0.0}, {"creepage_cap": math.nan}])
def test_oracle_parameters_out_of_range_are_refused_by_name(given):
    with pytest.raises(ParameterError, match=f"OracleParams.{next(iter(given))}"):
        OracleParams(**given)


# ---- the bench bound --------------------------------------------------------------

def test_the_later_the_cut_the_higher_the_peak():
    peaks = [peak_creepage(0.06, 0.2, lag, torque=WET_LIMIT) for lag in range(3)]
    assert peaks[0] < peaks[1] < peaks[2]


def test_a_cut_one_sample_after_the_slip_begins_is_what_the_paper_figure_allows_and_no_more():
    # the robust controller's nominal peak is 5.11 %: the oracle's for a cut one sample late
    assert peak_creepage(0.06, 0.2, 1, torque=WET_LIMIT) == pytest.approx(0.0511, abs=0.0005)


def test_under_jacobi_even_an_instant_cut_peaks_above_6_percent():
    assert peak_creepage(0.06, 0.2, 0, jacobi=True, torque=531.0) > 0.06
    assert peak_creepage(0.06, 0.2, 0, jacobi=True, torque=300.0) < 0.06  # a lower start would hold it


# ---- the FMU in a scenario ----------------------------------------------------------

def _bound_scenario(folder: Path, fmus: dict, lag: int, algorithm: str) -> Path:
    """scenarios/speed-step.yaml run by the oracle from rest on the low rail, its speed PI held at
    WET_LIMIT (gains so large that it saturates), as bench/oracle_bound.py drives the plant."""
    document = yaml.safe_load((PROJECT / "scenarios" / "speed-step.yaml").read_text())
    for spec in document["fmus"].values():
        spec["path"] = str(fmus[Path(spec["path"]).stem])
        spec.pop("build", None)
    from fmpy import read_model_description

    oracle_fmu = fmus["OracleController"]
    names = set(variables_of(read_model_description(str(oracle_fmu))))
    document = oracle_document(document, {"controller": "controller", "rig": "rig"}, oracle_fmu, names, lag)
    document["fmus"]["controller"]["parameters"].update({"T_max": WET_LIMIT, "K_p": 1e6, "K_i": 1e6})
    document["inputs"]["controller.omega_ref"] = 100.0
    document.update(stop_time=0.01, algorithm=algorithm)
    document["output"] = {"csv": f"oracle-{lag}-{algorithm}.csv", "interval": 1e-4,
                          "variables": ["rig.creepage", "rig.mu", "controller.*"]}
    path = folder / f"oracle-{lag}-{algorithm}.yaml"
    path.write_text(yaml.safe_dump(document))
    return path


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_the_oracle_fmu_peaks_where_the_bench_bound_says_to_the_last_digit(plant_fmus, tmp_path, algorithm):
    fmus = {name: plant_fmus[name] for name in ("TractionMotor", "RollerRig", "OracleController")}
    fmus["ReadhesionController"] = plant_fmus["ReadhesionController"]
    for lag in (0, 1, 2):
        summary = run_scenario(_bound_scenario(tmp_path, fmus, lag, algorithm), progress=False)
        assert summary.status.completed, summary.status.message
        peak = pd.read_csv(summary.csv)["rig.creepage"].abs().max()
        assert peak == peak_creepage(0.06, 0.2, lag, jacobi=algorithm == "jacobi", torque=WET_LIMIT)


@pytest.mark.parametrize("lag", [0, 1, 2])
def test_the_oracle_fmu_cuts_lag_samples_after_the_contact_it_sees_saturates(built_fmus, tmp_path, lag):
    summary = run_scenario(_bound_scenario(tmp_path, built_fmus, lag, "gauss-seidel"), progress=False)
    table = pd.read_csv(summary.csv)
    capacity = RailCapacity(RIG, CONTACT, OracleParams())
    saturated = [capacity.saturated(g, m) for g, m in zip(table["rig.creepage"], table["rig.mu"])]
    first = saturated.index(True)
    # a row holds the outputs after the step ending there: the command of the sample at row k is in row k + 1
    cut_row = next(k for k, command in enumerate(table["controller.T_e_ref"]) if k and command == 0.0)
    assert cut_row == first + lag + 1
    assert table["controller.slip_detected"][cut_row]
