"""Checks that libcosim and CoFmuPy run the same system as this master: each engine's logged result against ours.

For each engine this master runs a copy of the scenario with the engine's algorithm
(libcosim's ``fixedStep`` is Jacobi; CoFmuPy runs the algorithm it is given, Jacobi
unless ``--algorithm`` says otherwise), the engine runs with logging on, and
``cosim.analysis.compare`` checks every output the scenario records in a tube of the engine's
tolerances (no time tolerance: the time grids are the same):

- libcosim: its CSV observer writes 6 significant digits, so relative 1e-4 of the
  signal's range, absolute 1e-5 (as tests/interop/test_third_party.py);
- CoFmuPy: exact floats, but its clock adds up the step, so the FMUs see communication
  points off by rounding (3e-12 s by 3.5 s) and the results differ in the last digits,
  growing through the run: relative 1e-6, absolute 1e-6 (with this master's clock,
  t_k = k x step in nanoseconds, CoFmuPy's Jacobi results equal ours bit for bit).

    python bench/check_engines.py SCENARIO --stop-time T --out DIR [--fmu-dir DIR] [--algorithm A]

prints one line per engine and exits 0 only if every engine passes.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Optional

import cofmupy_runner
import libcosim_runner
from cosim.analysis.compare import Tolerances, compare_files
from cosim.errors import CosimError
from cosim.master.run import run_scenario
from cosim.scenario.model import Overrides, Scenario
from cosim.scenario.load import load_scenario
from engines import EngineError
from scenario_copy import retarget

TOLERANCES = {"libcosim": Tolerances(time=0.0, relative=1e-4, absolute=1e-5),
              "cofmupy": Tolerances(time=0.0, relative=1e-6, absolute=1e-6)}
RUNNERS = {"libcosim": libcosim_runner.run, "cofmupy": cofmupy_runner.run}


def recorded_outputs(scenario: Scenario) -> list[str]:
    """The outputs among the scenario's recorded columns (inputs are copies of them, or schedules)."""
    return [f"{i}.{v}" for i, v in scenario.output.columns if scenario.fmus[i].variables[v].causality == "output"]


def _ours(scenario_path: Path, stop_time: float, fmu_dir: Optional[Path], work_dir: Path,
          algorithm: str) -> tuple[Path, Path]:
    """This master's run of a copy with ``algorithm``: (the copy, its result CSV)."""
    copy = retarget(scenario_path, work_dir, fmu_dir, algorithm)
    summary = run_scenario(copy, Overrides(stop_time=stop_time), progress=False)
    if not summary.status.completed:
        raise EngineError(f"this master's {algorithm} run failed: {summary.status.message}")
    return copy, summary.csv


def check(scenario_path: Path, stop_time: float, fmu_dir: Optional[Path], work_dir: Path,
          cofmupy_algorithm: str = "jacobi") -> dict:
    """{engine: {"passed", "algorithm", "tolerances", "signals", "failed", "largest_difference"}}."""
    work_dir = Path(work_dir).resolve()
    algorithms = {"libcosim": "jacobi", "cofmupy": cofmupy_algorithm}
    verdicts = {}
    for engine, algorithm in algorithms.items():
        copy, reference = _ours(scenario_path, stop_time, fmu_dir, work_dir / f"ours-{algorithm}", algorithm)
        record = RUNNERS[engine](copy, stop_time, None, work_dir / engine, log=True)
        outputs = recorded_outputs(load_scenario(copy, build=False))
        results = compare_files(reference, Path(record["csv"]), TOLERANCES[engine], outputs)
        worst = max(results, key=lambda r: r.max_difference)
        verdicts[engine] = {"passed": all(r.passed for r in results), "algorithm": algorithm,
                            "tolerances": vars(TOLERANCES[engine]), "signals": len(results),
                            "failed": [r.name for r in results if not r.passed],
                            "largest_difference": [worst.name, worst.max_difference],
                            "reference": str(reference), "test": record["csv"]}
    return verdicts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("--stop-time", type=float, required=True)
    parser.add_argument("--out", type=Path, required=True, help="work folder")
    parser.add_argument("--fmu-dir", type=Path, default=None)
    parser.add_argument("--algorithm", choices=["jacobi", "gauss-seidel"], default="jacobi",
                        help="CoFmuPy's algorithm, and this master's for its comparison")
    args = parser.parse_args()
    try:
        verdicts = check(args.scenario, args.stop_time, args.fmu_dir, args.out, args.algorithm)
    except (EngineError, CosimError) as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        sys.exit(2)
    for engine, v in verdicts.items():
        name, difference = v["largest_difference"]
        print(f"{engine}: {'PASS' if v['passed'] else 'FAIL'} against this master's {v['algorithm']} run, "
              f"{v['signals'] - len(v['failed'])} of {v['signals']} outputs in the tube {json.dumps(v['tolerances'])}; "
              f"largest difference {difference:.3g} ({name})" + (f"; failed: {', '.join(v['failed'])}" if v["failed"] else ""))
    sys.exit(0 if all(v["passed"] for v in verdicts.values()) else 1)


if __name__ == "__main__":
    main()
