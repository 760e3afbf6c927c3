"""A plain ``cosim run`` imports only what the run needs: nothing of the sweep package, of pandas
or matplotlib (no figure asked for), of jsonschema once the schema has accepted the scenario, of
numpy or fmpy (the model descriptions come from the cache folder, the FMI calls from
``cosim.master.fmi2``). Run on the native FMUs: a Python FMU's own interpreter imports numpy and
scipy for its physics, in the same process."""
import json
import os
import subprocess
import sys

import pytest
import yaml

from scenario_util import paper_document, write_scenario

#: Top-level packages (and the sweep subpackage) a plain run must not import
NOT_FOR_A_PLAIN_RUN = ("pandas", "matplotlib", "jsonschema", "cosim.sweep", "numpy", "fmpy", "scipy", "lxml",
                       "tqdm", "pythonfmu")

_LOADED = """
import json, sys
from cosim.cli import main
sys.argv = ["cosim", *sys.argv[1:]]
try:
    main()
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "modules": sorted(sys.modules)}))
"""


def _run(scenario, cache, out):
    env = {**os.environ, "COSIM_CACHE": str(cache)}
    done = subprocess.run([sys.executable, "-c", _LOADED, "run", "--quiet", "--force", str(scenario), "--out", str(out)],
                          capture_output=True, text=True, env=env, timeout=300)
    report = json.loads(done.stdout.strip().splitlines()[-1])
    assert report["code"] == 0, done.stderr
    return set(report["modules"])


def _forbidden(modules: set[str]) -> list[str]:
    return sorted(m for m in modules if any(m == p or m.startswith(p + ".") for p in NOT_FOR_A_PLAIN_RUN))


@pytest.fixture(scope="module")
def native_paper(native_fmus, tmp_path_factory):
    folder = tmp_path_factory.mktemp("imports")
    return write_scenario(folder, paper_document(native_fmus, stop_time=0.01), "paper.yaml"), folder


def test_a_second_plain_run_imports_no_sweep_schema_table_plot_numpy_or_fmpy_module(native_paper):
    scenario, folder = native_paper
    cache = folder / "cache"
    first = _run(scenario, cache, folder / "first.csv")  # validates, reads the model descriptions
    assert "jsonschema" in first and "fmpy" in first  # (so the second run has something to skip)
    second = _run(scenario, cache, folder / "second.csv")
    assert _forbidden(second) == []
    assert (folder / "first.csv").read_bytes() == (folder / "second.csv").read_bytes()


def test_a_scenario_changed_since_is_checked_by_the_schema_again(native_paper, tmp_path):
    """The schema's verdict is kept per document: another document (a bad key) is checked and refused."""
    scenario, folder = native_paper
    cache = tmp_path / "cache"
    _run(scenario, cache, tmp_path / "ok.csv")
    doc = yaml.safe_load(scenario.read_text())
    doc["stop_tme"] = 1.0
    bad = write_scenario(tmp_path, doc, "bad.yaml")
    done = subprocess.run([sys.executable, "-m", "cosim.cli", "run", "--quiet", str(bad)], capture_output=True,
                          text=True, env={**os.environ, "COSIM_CACHE": str(cache)}, timeout=300)
    assert done.returncode == 2 and "stop_tme" in done.stderr, done.stderr


def test_a_physics_parameter_refused_is_still_bad_input_though_the_cli_does_not_import_the_physics(monkeypatch):
    """cosim.cli no longer imports traction_physics for ParameterError: a command that raises one
    (the reference with a meaningless parameter) still ends in one line and exit 2."""
    from click.testing import CliRunner

    import cosim.reference
    from cosim.cli import main
    from traction_physics.parameters import ParameterError

    def refuse(*args, **kwargs):
        raise ParameterError("rig.J_w = -1 kg m^2: expected > 0")

    monkeypatch.setattr(cosim.reference, "run_reference", refuse)
    result = CliRunner().invoke(main, ["reference", "--no-plot"])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == ["cosim: error: rig.J_w = -1 kg m^2: expected > 0"]
