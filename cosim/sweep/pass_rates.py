"""Pass rates of a scorecard with their 95 % confidence intervals, and its failing cases grouped by
what failed (docs/robustness.md, "The envelope"): what a campaign of drawn cases says about the
envelope they were drawn from, rather than about each row.

The interval is Wilson's score interval (E. B. Wilson, "Probable inference, the law of succession,
and statistical inference", J. Am. Stat. Assoc. 22, 1927), which, unlike the normal
approximation, stays inside [0, 1] and is not degenerate at 0 or N passes of N.

A criterion a case has nothing to measure for (no friction phase of its kind, no speed step:
``Cell.vacant``) is left out of that criterion's rate and does not fail the case; a criterion not
evaluated because a run failed or a column is missing counts as not passed, as in the verdict.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from cosim.analysis.criteria import CRITERIA

Z_95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson_interval(passes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson's score interval of a proportion ``passes``/``n``; (nan, nan) for n = 0."""
    if n == 0:
        return math.nan, math.nan
    p = passes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


@dataclass(frozen=True)
class PassRate:
    what: str  # "every criterion", or a criterion's label
    passes: int
    cases: int  # the cases it was judged on
    low: float
    high: float

    @property
    def rate(self) -> float:
        return self.passes / self.cases if self.cases else math.nan


def _rate(what: str, verdicts: list[bool]) -> PassRate:
    return PassRate(what, sum(verdicts), len(verdicts), *wilson_interval(sum(verdicts), len(verdicts)))


def case_passes(row) -> bool:
    """Every criterion passed or had nothing to measure."""
    return all(cell.passed or (cell.passed is None and cell.vacant) for cell in row.cells.values())


def pass_rates(card) -> list[PassRate]:
    """The overall rate, then each criterion's over the cases it measured."""
    rates = [_rate("every criterion", [case_passes(row) for row in card.rows])]
    for key in card.defaults:
        cells = [row.cells[key] for row in card.rows if not row.cells[key].vacant]
        rates.append(_rate(CRITERIA[key].label, [bool(cell.passed) for cell in cells]))
    return rates


def failure_groups(card) -> dict[tuple[str, ...], list[str]]:
    """Failing case labels by the criteria they fail (or could not be judged on), largest group first."""
    groups: dict[tuple[str, ...], list[str]] = {}
    for row in card.rows:
        failed = tuple(CRITERIA[key].label for key, cell in row.cells.items()
                       if not cell.passed and not (cell.passed is None and cell.vacant))
        if failed:
            groups.setdefault(failed, []).append(row.pair.label)
    return dict(sorted(groups.items(), key=lambda item: -len(item[1])))


def markdown(card) -> str:
    """The pass rates' table and the failing cases' groups."""
    lines = ["## Pass rates", "",
             "Over the cases the criterion measured (a case with nothing to measure for a criterion, such "
             "as no dry phase for (e), is left out of its rate), with Wilson's 95 % confidence interval:", "",
             "| criterion | passed | of | rate | 95 % interval |", "|---|---|---|---|---|"]
    for rate in pass_rates(card):
        lines.append(f"| {rate.what} | {rate.passes} | {rate.cases} | {_percent(rate.rate)} | "
                     f"{_percent(rate.low)} to {_percent(rate.high)} |")
    groups = failure_groups(card)
    if groups:
        lines += ["", "## Failing cases by what failed", ""]
        lines += [f"- {' + '.join(failed)} ({len(labels)}): {', '.join(labels)}" for failed, labels in groups.items()]
    return "\n".join(lines) + "\n"


def _percent(share: float) -> str:
    return "n/a" if math.isnan(share) else f"{100 * share:.1f} %"
