"""A copy of a scenario file for one benchmark run: its FMUs from a chosen folder, its files absolute.

The copy lives in the run's work folder, so every path the original gives relative to
itself (FMUs, CSV signals) is made absolute, and the result CSV goes to the work folder.
With ``fmu_dir`` every FMU is taken from that folder under its own file name (a
``build:`` key then builds it there when missing or stale, as ``cosim run`` does); with
``algorithm`` the copy runs that master algorithm (``jacobi`` to compare with libcosim);
the instances in ``own_process`` run in processes of their own (``process: own``).
"""
from __future__ import annotations

from pathlib import Path
from typing import Optional

import yaml

from cosim.scenario.document import read_document


def retarget(scenario_path: Path, work_dir: Path, fmu_dir: Optional[Path] = None,
             algorithm: Optional[str] = None, own_process: tuple = ()) -> Path:
    """Write the copy into ``work_dir`` and return its path."""
    scenario_path, work_dir = Path(scenario_path).resolve(), Path(work_dir).resolve()
    document = read_document(scenario_path)
    home = scenario_path.parent
    for spec in document.get("fmus", {}).values():
        source = home / spec["path"]
        spec["path"] = str((Path(fmu_dir).resolve() / source.name) if fmu_dir else source.resolve())
    for spec in document.get("inputs", {}).values():
        if isinstance(spec, dict) and "csv" in spec:
            spec["csv"]["file"] = str((home / spec["csv"]["file"]).resolve())
    copy = work_dir / f"{scenario_path.stem}{'-' + algorithm if algorithm else ''}.yaml"
    document.setdefault("output", {})["csv"] = str(copy.with_suffix(".csv"))
    if algorithm:
        document["algorithm"] = algorithm
    for name in own_process:
        document["fmus"][name]["process"] = "own"
    work_dir.mkdir(parents=True, exist_ok=True)
    copy.write_text(yaml.safe_dump(document, sort_keys=False))
    return copy
