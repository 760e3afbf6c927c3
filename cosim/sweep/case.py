"""One sweep case, in a process of its own: ``python -m cosim.sweep.case CASE_FOLDER``.

The sweep runner starts this for every case (locally or on a Dask worker), so
each case loads its FMUs into a fresh interpreter: pythonfmu imports an FMU's
modules by name into the host's one interpreter, and a fresh process per case
means no case sees another's modules or FMU state. The case runs its folder's
``scenario.yaml`` as ``cosim run`` would; then its key figures and its plan
(``case.json``: id, values, input hash) are added to the run's metadata under
``sweep``, which is what a rerun reads to skip the case. SIGINT and SIGTERM
end the run cleanly at a step boundary (``interrupts``), as for ``cosim run``.

Exit codes as for ``cosim run``: 0 completed, 1 not completed, 2 bad input
(one line on stderr).
"""
from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Optional

from cosim.fmu import pythonfmu_exit
from cosim.sweep.cases import CASE_DOCUMENT, CASE_PLAN


def run_case(folder: Path, timeout: Optional[float]) -> bool:
    """Run the case in ``folder`` and record its figures; True if it completed."""
    from cosim.analysis.csvio import write_json_atomically
    from cosim.master.run import run_scenario
    from cosim.analysis.key_figures import key_figures

    plan = json.loads((folder / CASE_PLAN).read_text())
    # force: the case folder is the sweep's own, its result may be replaced
    summary = run_scenario(folder / CASE_DOCUMENT, force=True, progress=False, timeout=timeout)
    figures = key_figures(summary.csv) if summary.status.completed else {}
    metadata = json.loads(summary.metadata.read_text())
    metadata["sweep"] = {**plan, "figures": figures}
    write_json_atomically(metadata, summary.metadata)
    return summary.status.completed


def main(argv: Optional[list[str]] = None) -> int:
    import argparse

    from traction_physics.parameters import ParameterError

    from cosim.errors import CosimError

    parser = argparse.ArgumentParser(prog="python -m cosim.sweep.case",
                                     description="Run one case folder of a sweep (cosim sweep does this).")
    parser.add_argument("folder", type=Path)
    parser.add_argument("--timeout", type=float, default=None, help="wall-clock seconds for the run")
    args = parser.parse_args(argv)
    pythonfmu_exit.register()  # this process loads pythonfmu FMUs: release them before exit
    try:
        return 0 if run_case(args.folder, args.timeout) else 1
    except (CosimError, ParameterError) as exc:
        for line in str(exc).splitlines():
            print(f"cosim: error: {line}", file=sys.stderr)
        return getattr(exc, "exit_code", 2)


if __name__ == "__main__":
    sys.exit(main())
