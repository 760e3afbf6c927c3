"""What ``cosim sweep`` reports when its cases are done: the summary table (printed and written),
its figure, the cases that did not complete, and the scorecard where the sweep has one."""
from __future__ import annotations

import sys
from typing import Callable

from cosim.sweep.scorecard import markdown_table, score_sweep, write_scorecard
from cosim.sweep.summary import draw_figure, format_table, summary_table, write_summary


def plan_line(loaded, plan) -> str:
    """What the sweep will do: its cases, builds, and how many are skipped, invalid, to run."""
    return (f"{loaded.name}: {len(loaded.cases)} cases of {loaded.scenario.path} ({loaded.builds} builds); "
            f"{len(plan.skipped)} complete and unchanged (skipped), "
            f"{len(plan.outcomes) - len(plan.skipped)} invalid, {len(plan.pending)} to run")


def validity_line(path, loaded) -> str:
    """``cosim validate``'s line for a sweep file that loaded."""
    scored = (f"; a scorecard of {len(loaded.scorecard['criteria'])} criteria for {len(loaded.case_names)} named cases"
              if loaded.scorecard else "")
    return (f"{path}: valid sweep ({len(loaded.cases)} cases of {loaded.scenario.path.name}{scored}; "
            f"each case's values are checked when it runs)")


def report_summary(loaded, plan, echo: Callable[[str], None]) -> bool:
    """Print and write the summary table, draw the figure; True if every case completed."""
    table = summary_table(loaded, plan.outcomes)
    echo(format_table(table))
    echo(f"wrote {write_summary(table, loaded.folder)}")
    figure = draw_figure(loaded, table)
    echo(f"figure {figure}" if figure else f"no figure: no case has {loaded.figure['y']}")
    unfinished = table[table["status"] != "completed"]
    for _, row in unfinished.iterrows():
        print(f"cosim: error: case {row['case']}: {row['status']}: {row['message']}", file=sys.stderr)
    if plan.stopped:
        print("cosim: error: sweep interrupted; run it again to finish it", file=sys.stderr)
    return unfinished.empty


def report_scorecard(loaded, plan, echo: Callable[[str], None], command: str) -> bool:
    """With a scorecard: print its table, write its files (``command`` is how they were made);
    True if every criterion passed (and without a scorecard)."""
    if loaded.scorecard is None:
        return True
    card = score_sweep(loaded, plan.outcomes)
    paths = write_scorecard(card, loaded.folder, command, loaded.envelope)
    if loaded.envelope and len(card.rows) > 1:  # drawn cases: what the envelope says, not every row
        from cosim.sweep.pass_rates import markdown as pass_rates

        echo(f"\n{pass_rates(card)}\n{card.verdict}")
    else:
        echo(f"\n{markdown_table(card)}\n\n{card.verdict}")
    for path in paths:
        echo(f"wrote {path}")
    return card.passed
