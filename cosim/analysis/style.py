"""One look for every figure (issue 27: a colour meant "without control" in one figure and "with"
in the next): each kind of run is always drawn in the same colour and line, whichever figure,
study, report or sweep draws it; and a variable's axis label from what its FMU declares.

The kinds are told by the run's label, as the studies, reports and sweeps name their runs
("without controller", "paper's method", "with control", "controller.readhesion_enabled = True").
"""
from __future__ import annotations

import re
from typing import Optional

#: kind of run -> its matplotlib style; the run without control drawn wider, so a run on top of it
#: (the same values: sweep-mu0 today, docs/sweeps.md) leaves it visible at both edges
RUN_STYLES = {
    "without control": {"color": "tab:red", "linestyle": "-", "linewidth": 2.2, "marker": "o"},
    "paper method": {"color": "tab:orange", "linestyle": "--", "linewidth": 1.2, "marker": "^"},
    "robust controller": {"color": "tab:blue", "linestyle": "-", "linewidth": 1.0, "marker": "s"},
    "oracle": {"color": "tab:green", "linestyle": "-.", "linewidth": 1.2, "marker": "D"},
    "reference": {"color": "black", "linestyle": ":", "linewidth": 1.2, "marker": "x"},
}
#: runs of no known kind, in turn: colours and lines none of the kinds above uses
OTHER_STYLES = tuple({"color": c, "linestyle": ls, "linewidth": 1.0, "marker": m}
                     for c, ls, m in (("tab:purple", "-", "v"), ("tab:brown", "--", "P"), ("tab:pink", "-.", "*"),
                                      ("tab:olive", ":", "h"), ("tab:cyan", "--", "X")))

_KINDS = (  # (pattern in the lowercased label, kind), the first that matches
    (r"without|readhesion_enabled = (false|0)\b|\bno control|\boff\b", "without control"),
    (r"oracle", "oracle"),
    (r"paper|published|method = 0\b", "paper method"),
    (r"reference|monolithic", "reference"),
    (r"robust|with|readhesion_enabled = (true|1)\b|\bon\b", "robust controller"),
)


def run_kind(label: str) -> Optional[str]:
    """The kind of run a label names, or None."""
    text = str(label).lower()
    return next((kind for pattern, kind in _KINDS if re.search(pattern, text)), None)


def run_style(label: str, index: int = 0, markers: bool = False) -> dict:
    """The keyword arguments of ``ax.plot`` for the run ``label`` (``index``: its place among
    the figure's runs, for a run of no known kind); with ``markers`` (points, as a sweep's
    figure draws them) its marker too."""
    kind = run_kind(label)
    style = dict(RUN_STYLES[kind] if kind else OTHER_STYLES[index % len(OTHER_STYLES)])
    if not markers:
        style.pop("marker")
    elif kind == "without control":
        style.update(markersize=9, fillstyle="none", markeredgewidth=1.5)  # a ring around a point on top
    return style


def variable_label(description: str, unit: str, name: str) -> tuple[str, float]:
    """(axis label, scale) of a variable: its description's first clause (without an equation
    reference) and its unit; a creepage (unit 1) in %."""
    text = re.sub(r"\s*\(eq\.[^)]*\)", "", description or "").split(", ")[0].strip() or name
    if name.rsplit(".", 1)[-1].startswith("creepage") and unit in ("1", ""):
        return f"{text} [%]", 100.0
    return (f"{text} [{unit}]" if unit else text), 1.0
