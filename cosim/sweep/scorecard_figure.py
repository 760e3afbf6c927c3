"""The scorecard as a figure: a grid of cases (rows) by criteria (columns), each cell green
(pass), red (fail) or grey (not evaluated) and annotated with its value."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from cosim.analysis.criteria import CRITERIA

#: pass, fail, not evaluated
COLOURS = ("#9bd69b", "#f29a9a", "#d9d9d9")


def _code(passed) -> int:
    return 2 if passed is None else 0 if passed else 1


def draw_scorecard(card, path: Path) -> Path:
    """``card`` (a ``scorecard.Scorecard``) drawn to the PNG ``path``."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    from cosim.analysis.plotting import pyplot

    keys = list(card.defaults)
    codes = np.array([[_code(row.cells[k].passed) for k in keys] for row in card.rows]).reshape(len(card.rows),
                                                                                              len(keys))
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(2.0 + 1.55 * len(keys), 1.9 + 0.34 * len(card.rows)), constrained_layout=True)
    ax.imshow(codes, cmap=ListedColormap(COLOURS), vmin=0, vmax=2, aspect="auto")
    for i, row in enumerate(card.rows):
        for j, key in enumerate(keys):
            cell = row.cells[key]
            text = "n/e" if cell.passed is None else CRITERIA[key].text(cell.value)
            own = cell.passed is not None and cell.limit != card.defaults[key]
            ax.text(j, i, text + (" *" if own else ""), ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(keys)), [f"{CRITERIA[k].short}\n{CRITERIA[k].limit_text(card.defaults[k])}" for k in keys],
                  fontsize=8)
    ax.xaxis.tick_top()
    ax.set_yticks(range(len(card.rows)), [row.pair.label for row in card.rows], fontsize=8)
    ax.set_xticks(np.arange(len(keys) + 1) - 0.5, minor=True)
    ax.set_yticks(np.arange(len(card.rows) + 1) - 0.5, minor=True)
    ax.grid(which="minor", color="white", linewidth=1.5)
    ax.tick_params(which="minor", length=0)
    ax.set_title(f"{card.name}: {card.verdict} (* the case's own limit)", fontsize=10)
    ax.legend(handles=[Patch(color=c, label=label) for c, label in zip(COLOURS, ("pass", "fail", "not evaluated"))],
              loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=3, fontsize=8, frameon=False)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
