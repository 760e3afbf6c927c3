"""The robustness matrix of scenarios/robustness.yaml, run and scored as ``cosim sweep`` runs and
scores it (the paper scenario, 3.5 s, each case without control, with it and by the oracle, all
native): a representative
subset in the normal suite (nominal, one noise seed, Jacobi, F_N +10 %, inertia -10 %, 1e-3 s,
recovery) and the whole matrix under --runslow. One test per case and criterion. Where the
robust controller does not meet a criterion the test is a strict xfail whose reason is the
value measured and why (docs/estimator.md, "Known limits"): it turns into a failure the day
the criterion is met, so that the mark comes off."""
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from scenario_util import write_scenario

PROJECT = Path(__file__).resolve().parents[2]
CAMPAIGN = yaml.safe_load((PROJECT / "scenarios" / "robustness.yaml").read_text())
CASES = list(CAMPAIGN["cases"])
SUBSET = ["nominal", "noise-1", "jacobi", "F_N+10", "inertia-10", "controller-1ms", "recovery"]
CRITERIA = list(CAMPAIGN["scorecard"]["criteria"])

_LOOP_DELAY = ("the loop is {extra} longer than under Gauss-Seidel controller-motor-rig: "
               "python bench/oracle_bound.py --torque 452 (an oracle that knows the true creepage) peaks at "
               "5.11 % for a cut one sample after the slip begins, 9.12 % two samples after "
               "(docs/estimator.md, 'Loop delay')")
_STEADY_SLIP = ("a short slip is refitted to too low a friction and the wheel then holds a steady slip estimate "
                "that the one speed measured cannot tell from adhesion, so the limit stays low "
                "(docs/estimator.md, 'Steady slip is unobservable')")
A, B_REL, B_BOUND, D_END, D_HALF, E = ("low_adhesion_peak_creepage", "t90_ratio_to_no_control", "t90_ratio_to_bound",
                                      "friction_estimate_error", "friction_estimate_below_half",
                                      "ample_adhesion_torque_ratio")
#: (case, criterion) -> why it fails, with the value the campaign measured at this commit
KNOWN = {
    ("noise-1", A): "10.1 % against 6 % (the lag-1 oracle peaks at 5.35 % in this case): with 0.01 rad/s of speed noise the onset needs about 4 standard "
    "deviations, which a slipping wheel shows a sample later: about the oracle's peak for a cut two samples "
    "after the slip begins, 9.1 % (docs/estimator.md, 'Speed noise')",
    ("noise-2", D_END): "41 % against 25 %: the friction refitted from three noisy samples at a slip's end",
    ("noise-3", B_REL): "2.03 against 1.25 (braking step at 3.0 s): " + _STEADY_SLIP,
    ("noise-3", B_BOUND): "2.07 against 1.3: as t90 against no control",
    ("noise-3", D_END): "83 % against 25 %: " + _STEADY_SLIP,
    ("F_N-10", D_END): "20.5 % against 15 %: the friction is read off F_N, 10 % low; the limit it gives is right "
    "(mu0 F_N is what the speed shows)",
    ("R_r-20", B_REL): "3.46 against 1.25 (braking step at 3.0 s): the current model's torque is off by a few "
    "N.m at low torque with the rotor resistance 20 % low; " + _STEADY_SLIP,
    ("R_r-20", B_BOUND): "3.53 against 1.3: as t90 against no control",
    ("L_m-10", B_REL): "1.36 against 1.25 (wet steps at 1.5 and 2.0 s): the torque estimate 19 % low until the "
    "torque scale has been learnt at the adhesion limit; a phantom slip at the end of the 1.0 s braking sets "
    "the adhesion memory",
    ("L_m-10", B_BOUND): "1.65 against 1.3: as t90 against no control",
    ("L_m-10", D_HALF): "39 ms against 20 ms: the phantom slip's friction, at the floor",
    ("controller-500us", D_END): "817 % against 15 %: at a 2 kHz sample the estimate at a slip episode's end "
    "is already back at the prior 0.55 (true 0.06)",
    ("plant-50us", D_END): "39 % against 15 %: the friction refitted at a short episode's end, the controller "
    "sampling every second plant step",
    ("late-drop", A): "6.8 % against 6.24 % (1.1 x the lag-1 oracle's 5.67 %): the drop meets the drive at full torque 2 ms into the step; the cut "
    "comes a sample after the slip begins, as in the nominal case (5.1 % there)",
    ("recovery", B_REL): "1.30 against 1.25 (2.5 s step, the rail dry again): the wet rail's remembered limit "
    "(108 N.m) is probed up threefold a sample once the motor gives 90 % of it, which costs four samples",
    ("combined", A): "21 % against 15.7 % (1.1 x the lag-1 oracle's 14.25 % under Jacobi): the noise's late cut "
    "on top of Jacobi's loop delay",
    ("combined", B_REL): "1.69 against 1.25: noise, Jacobi and inertia together",
    ("combined", D_HALF): "53 ms against 20 ms: noise, Jacobi and inertia together",
    ("combined", E): "88 % against 95 %: the limit cut a dry step's torque (noise, Jacobi and inertia together; "
    "not analysed further)",
}
for _order in ("order-controller-rig-motor", "order-motor-controller-rig", "order-rig-motor-controller"):
    KNOWN[(_order, D_END)] = "35 % against 15 %: the friction refitted at a slip's end with the motor's torque " \
        "a sample late"


def _cases(names):
    params = []
    for case in names:
        for criterion in CRITERIA:
            reason = KNOWN.get((case, criterion))
            # raises=AssertionError: only the criterion failing is the expected failure, a crash is not
            marks = [pytest.mark.xfail(strict=True, raises=AssertionError, reason=reason)] if reason else []
            params.append(pytest.param(case, criterion, marks=marks, id=f"{case}-{criterion}"))
    return params


def _scorecard(folder: Path, built_fmus, names) -> pd.DataFrame:
    """robustness.yaml with the named cases only, on the session's FMUs: its scorecard."""
    scenario = yaml.safe_load((PROJECT / "scenarios" / CAMPAIGN["scenario"]).read_text())
    for spec in scenario["fmus"].values():
        spec["path"] = str(built_fmus[Path(spec["path"]).stem])
        spec.pop("build")
    write_scenario(folder, scenario, CAMPAIGN["scenario"])
    campaign = yaml.safe_load((PROJECT / "scenarios" / "robustness.yaml").read_text())
    campaign["cases"] = {name: campaign["cases"][name] for name in names}
    campaign["scorecard"]["cases"] = {name: limits for name, limits in campaign["scorecard"]["cases"].items()
                                      if name in names}
    path = write_scenario(folder, campaign, "robustness.yaml")
    result = subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--workers", "2",
                             "--out", str(folder / "out"), "--quiet"], capture_output=True, text=True)
    assert result.returncode in (0, 1) and "Traceback" not in result.stderr, result.stderr
    card = pd.read_csv(folder / "out" / "scorecard.csv", keep_default_na=False).set_index("case")
    assert list(card.index) == names
    return card


def _native(folder: Path, native_fmus) -> dict:
    """The session's native FMUs in ``folder``/fmus/native/, where the campaign's oracle is built
    native beside them (cosim.sweep.oracle.oracle_fmu): the campaign as scenarios/robustness.yaml
    runs it (builds: native); the native builds' equality to the Python ones is
    the back-to-back tests' (tests/native/, tests/controller/test_native_*.py)."""
    import shutil

    target = folder / "fmus" / "native"
    target.mkdir(parents=True)
    return {name: Path(shutil.copy(path, target / path.name)) for name, path in native_fmus.items()}


@pytest.fixture(scope="module")
def subset(tmp_path_factory, native_fmus):
    folder = tmp_path_factory.mktemp("subset")
    return _scorecard(folder, _native(folder, native_fmus), SUBSET)


@pytest.fixture(scope="module")
def matrix(tmp_path_factory, native_fmus):
    folder = tmp_path_factory.mktemp("matrix")
    return _scorecard(folder, _native(folder, native_fmus), CASES)


def _verdict(card, case, criterion):
    row = card.loc[case]
    value, limit = row[criterion], row[f"{criterion}_limit"]
    assert str(row[f"{criterion}_pass"]) == "True", f"{case}: {criterion} = {value} against {limit}"


@pytest.mark.parametrize("case, criterion", _cases(SUBSET))
def test_the_subset_of_the_matrix_meets_each_criterion(subset, case, criterion):
    _verdict(subset, case, criterion)


@pytest.mark.slow
@pytest.mark.parametrize("case, criterion", _cases(CASES))
def test_the_whole_matrix_meets_each_criterion(matrix, case, criterion):
    _verdict(matrix, case, criterion)


def test_the_subset_and_the_known_failures_name_cases_and_criteria_of_the_campaign():
    assert set(SUBSET) <= set(CASES)
    assert {case for case, _ in KNOWN} <= set(CASES) and {c for _, c in KNOWN} <= set(CRITERIA)
