"""Two builds of one FMU from different sources, loaded in one process, each run their own code.

pythonfmu imports bundled modules by name into the host's interpreter; without
hash-suffixed names the second FMU would silently run the first one's physics
(design notes, section 5; pythonfmu issue #228).
"""
import subprocess
import sys
import textwrap

from cosim.fmu.fmu_build import build, built_digest
from scenario_util import HELPERS, copy_fmu_sources

VARIANT_PATCH = '''

# ---- test variant: report a marker value as the used adhesion ----
_original_outputs = outputs


def outputs(*args, **kwargs):
    return _original_outputs(*args, **kwargs)._replace(adhesion=-1.0)
'''

PROBE = textwrap.dedent('''
    import sys
    sys.path.insert(0, {tests!r})
    from fmu_util import LoadedFmu
    fmus = [LoadedFmu(path, instance_name=f"rig{{k}}") for k, path in enumerate({paths!r})]
    for fmu in fmus:
        fmu.set(T_e=5.0)
        assert fmu.step(1e-4) == 0
    print(" ".join(repr(fmu.get("adhesion")[0]) for fmu in fmus))
    for fmu in fmus:
        fmu.close()
''')


def _adhesion_in_one_process(paths, helpers):
    code = PROBE.format(tests=str(helpers), paths=[str(p) for p in paths])
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return [float(v) for v in result.stdout.split()]


def test_each_build_runs_its_own_bundled_code_in_one_process(tmp_path):
    variant_src = copy_fmu_sources(tmp_path / "variant-src")
    mechanics = variant_src / "traction_physics" / "mechanics.py"
    mechanics.write_text(mechanics.read_text() + VARIANT_PATCH)
    original, _ = build("RollerRig", tmp_path / "original")
    variant, _ = build("RollerRig", tmp_path / "variant", variant_src)
    assert built_digest(original) != built_digest(variant)
    for order in ([original, variant], [variant, original]):
        values = dict(zip(order, _adhesion_in_one_process(order, HELPERS)))
        assert values[variant] == -1.0
        assert values[original] > 0.0  # 5 N.m accelerates the roller: positive adhesion
