"""The native (C) controller FMU back-to-back with the Python one: fed the same recorded
inputs (the paper scenario's, through fmpy, one step at a time), every output within
1e-9 of its range at every sample, for the robust method, the paper's method, plain
field-oriented control and a noisy sensor model (the same seeded noise in both)."""
from pathlib import Path

import pytest

from controller_replay_util import replay_outputs, worst_relative_difference

SCENARIOS = Path(__file__).resolve().parents[2] / "scenarios"
NOISY = {"noise_current": 0.5, "noise_voltage": 2.0, "noise_speed": 0.01, "quantum_current": 0.05,
         "quantum_speed": 0.002, "noise_seed": 11}
CASES = {
    "robust": ("paper-with-controller", {}),
    "paper method": ("paper-method", {}),
    "no control": ("paper-without-controller", {}),
    "robust, noisy sensors": ("paper-with-controller", NOISY),
    "paper method, noisy sensors": ("paper-method", NOISY),
}


#: slow (about 6 s each): the noisy runs of the same controllers pass through their code and more
_SLOW_CASES = ("paper method", "no control")


@pytest.mark.parametrize("case", [pytest.param(c, marks=pytest.mark.slow) if c in _SLOW_CASES else c for c in CASES])
def test_the_native_controller_gives_the_python_controllers_outputs_for_the_same_inputs(
        case, paper_study, built_fmus, native_fmus):
    name, parameters = CASES[case]
    scenario, csv = SCENARIOS / f"{name}.yaml", paper_study / f"{name}.csv"
    python = replay_outputs(built_fmus["ReadhesionController"], scenario, csv, parameters)
    native = replay_outputs(native_fmus["ReadhesionController"], scenario, csv, parameters)
    output, worst, step = worst_relative_difference(python, native)
    print(f"{case}: worst {output} {worst:.3g} of its range at step {step}")
    assert worst <= 1e-9, f"{output} differs by {worst:.3g} of its range at step {step}"


@pytest.mark.parametrize("name", ["paper-with-controller", "paper-method"])
def test_the_paper_scenario_all_native_matches_all_python_within_1e_6_of_range(name, paper_study_native):
    """Closed loop: motor, rig and controller all native against all Python (the paper study's run
    with --native against paper_study's)."""
    import pandas as pd

    from native_lib import worst_column_difference

    paper_study, _, _ = paper_study_native
    python = pd.read_csv(paper_study / f"{name}.csv")
    native = pd.read_csv(paper_study / f"{name}-native.csv")
    worst, column = worst_column_difference(python, native)
    print(f"{name}: worst {column} {worst:.3g} of its range")
    assert worst <= 1e-6, (column, worst)
    assert native["rig.creepage"].abs().max() > 0.04  # the run went through the slip episodes


@pytest.mark.slow  # 34 s: the campaign's subset twice; the two controllers' bit-for-bit runs (above, and
# tests/controller/test_native_robust_controller.py) are what makes their scorecards the same
def test_the_campaigns_scorecard_is_the_same_on_the_native_controller(tmp_path, built_fmus, native_fmus):
    """The cut-down robustness campaign (tests/controller/test_robustness_campaign.py: nominal and noise-1,
    0.6 s) unchanged, once with the Python controller and once with --fmu controller=<native>."""
    import subprocess
    import sys

    import numpy as np
    import pandas as pd

    from test_robustness_campaign import _campaign

    path = _campaign(tmp_path, built_fmus)
    cards = {}
    for build, extra in (("python", []), ("native", ["--fmu", f"controller={native_fmus['ReadhesionController']}"])):
        out = tmp_path / build
        result = subprocess.run([sys.executable, "-m", "cosim.cli", "sweep", str(path), "--workers", "2", "--out",
                                 str(out), "--quiet", *extra], capture_output=True, text=True)
        assert "Traceback" not in result.stderr and result.returncode in (0, 1), result.stderr
        cards[build] = pd.read_csv(out / "scorecard.csv", keep_default_na=False)
    python, native = cards["python"], cards["native"]
    assert list(python.columns) == list(native.columns) and list(python["case"]) == list(native["case"])
    flags = ["passed", *(c for c in python.columns if c.endswith("_pass"))]
    assert python[flags].equals(native[flags])
    values = [c for c in python.columns if python[c].dtype.kind == "f"]
    assert values and np.allclose(python[values], native[values], rtol=1e-9, atol=0, equal_nan=True)
