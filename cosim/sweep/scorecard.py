"""The scorecard of a sweep of named cases (docs/robustness.md): each named case's run with
control against its run without, criterion by criterion (``scorecard_criteria``).

After the cases have run, ``score_sweep`` pairs every named case's two runs (the grid name
``scorecard.control`` true and false) and evaluates each criterion of the sweep file's
``scorecard`` with that case's limits. A criterion that cannot be evaluated (a run that did not
complete, a result without a column it needs, no rig parameters, nothing to measure) is a cell
marked not evaluated with the reason, never an error. ``write_scorecard`` writes
``scorecard.csv`` (a row per case: each criterion's value, limit, pass and note),
``scorecard.md`` (the table, with the command that made it) and ``scorecard.png``
(``scorecard_figure``) into the sweep's output folder.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import pandas as pd

from cosim.analysis.roles import read_role_table

from cosim.analysis.criteria import COLUMNS, CRITERIA, Criterion, NotEvaluated, Vacuous, control_of, settings_for
from cosim.sweep.sweep_file import Sweep
from cosim.sweep.runner import NOT_RUN, Outcome
from cosim.sweep.rig_parameters import rig_parameters

SCORECARD_CSV = "scorecard.csv"
SCORECARD_MD = "scorecard.md"
SCORECARD_PNG = "scorecard.png"
TRACES = "traces"  # the folder of the failing cases' figures
ENVELOPE_CSV = "envelope-cases.csv"  # what each drawn case of an envelope drew
TRACES_PER_GROUP = 3  # trace figures of an envelope's failing cases: this many of each group of what failed
ORACLE_NOTE = ("Each case was also run by the oracle (a controller that sees the rig's true creepage and cuts "
               "a loop delay late; docs/robustness.md, \"The oracle\"), in the same coupling, order, rates and "
               "process placement: \"oracle\" is its value in the case, the physical bound, and the case's "
               "limit is at least oracle_margin times it.")


@dataclass(frozen=True)
class Run:
    """One run of a named case, as the sweep left it."""

    case_id: str
    status: str
    message: str
    csv: Path
    document: dict  # the case's scenario document


@dataclass(frozen=True)
class Pair:
    """A named case's run with control, without, and by the oracle (None: the sweep has no such run)."""

    label: str  # the case name, and the case's other grid or random values if any
    name: str  # the case name: whose limits apply
    on: Optional[Run]
    off: Optional[Run]
    oracle: Optional[Run] = None  # the oracle in the controller's place (scorecard.oracle)


@dataclass(frozen=True)
class Cell:
    value: float  # nan when not evaluated
    limit: float
    passed: Optional[bool]  # None: not evaluated
    note: str = ""  # why it was not evaluated
    bound: float = math.nan  # the oracle's value in the case (criteria bounded by it), nan: none
    vacant: bool = False  # not evaluated because the run has nothing it measures (no such phase, no step)


@dataclass(frozen=True)
class Row:
    pair: Pair
    cells: dict[str, Cell]  # criterion key -> cell, in the scorecard's order

    @property
    def passed(self) -> bool:
        return all(cell.passed for cell in self.cells.values())


@dataclass(frozen=True)
class Scorecard:
    name: str
    rows: list[Row]
    defaults: dict[str, float]  # criterion key -> the limit of every case without its own
    stop_time: float = math.nan  # [s] of the sweep's scenario

    @property
    def passed(self) -> bool:
        return all(row.passed for row in self.rows)

    @property
    def verdict(self) -> str:
        return f"{sum(row.passed for row in self.rows)} of {len(self.rows)} cases pass every criterion"


# ---- pairing ---------------------------------------------------------------------

def pairs(sweep: Sweep, outcomes: dict[str, Outcome]) -> list[Pair]:
    """Every named case's runs with control and without, in case order; a case with other grid
    or random values is a pair for each of their combinations."""
    control = control_of(sweep.scorecard, sweep.scenario.roles)
    found: dict[tuple[str, str], dict] = {}
    for case in sweep.cases:
        others = ", ".join(f"{name}={case.values[name]}" for name in sweep.varied if name != control)
        outcome = outcomes.get(case.id) or Outcome(NOT_RUN, "", math.nan)
        run = Run(case.id, outcome.status, outcome.message, case.csv, case.document)
        found.setdefault((case.name, f"{case.name} ({others})" if others else case.name), {})[
            "oracle" if case.oracle_lag is not None else bool(case.values[control])] = run
    return [Pair(label, name, runs.get(True), runs.get(False), runs.get("oracle"))
            for (name, label), runs in found.items()]


# ---- what a pair's criteria read --------------------------------------------------

def _frame(run: Optional[Run], which: str) -> pd.DataFrame | str:
    """The columns the criteria read of ``run``'s result, or why there is none."""
    if run is None:
        return f"the sweep has no run {which}"
    if run.status != "completed":
        return f"the run {which} is {run.status}" + (f": {run.message}" if run.message else "")
    try:
        return read_role_table(run.csv, COLUMNS)
    except (OSError, ValueError) as exc:
        return f"the result {which} cannot be read: {exc}"


# ---- scoring ---------------------------------------------------------------------

def _oracle_bound(criterion: Criterion, settings: dict, oracle, rig) -> float:
    """The criterion's value in the oracle's run, nan where there is none or it is not bounded by it."""
    if not criterion.oracle_bounded or oracle is None or isinstance(oracle, str):
        return math.nan
    try:
        return float(criterion.measure(oracle, None, rig, settings))
    except (NotEvaluated, ArithmeticError, LookupError, ValueError):
        return math.nan


def _cell(criterion: Criterion, settings: dict, on, off, rig, oracle=None) -> Cell:
    """``oracle``: the oracle's frame (or why there is none; None: the sweep has no oracle): where
    the criterion is bounded by it, the limit is at least oracle_margin times its value (0: the
    limit alone, the oracle's value shown beside it)."""
    bound = _oracle_bound(criterion, settings, oracle, rig)
    margin = settings.get("oracle_margin", 0.0) if criterion.oracle_bounded else 0.0
    limit = settings["limit"] if math.isnan(bound) or not margin else max(settings["limit"], margin * bound)
    cell = _evaluated(criterion, {**settings, "limit": limit}, on, off, rig)
    note = cell.note
    if isinstance(oracle, str) and margin:
        note = "; ".join(filter(None, [note, f"no oracle bound ({oracle}): judged against the limit alone"]))
    return Cell(cell.value, cell.limit, cell.passed, note, bound, cell.vacant)


def _evaluated(criterion: Criterion, settings: dict, on, off, rig) -> Cell:
    limit = settings["limit"]
    for frame, which in [(on, "with control")] + ([(off, "without control")] if criterion.compares else []):
        if isinstance(frame, str):
            return Cell(math.nan, limit, None, frame)
        missing = sorted(criterion.columns - set(frame.columns))
        if missing:
            return Cell(math.nan, limit, None, f"the result {which} has no column {', '.join(missing)}")
    if criterion.needs_rig and isinstance(rig, str):
        return Cell(math.nan, limit, None, rig)
    try:
        value = float(criterion.measure(on, off if criterion.compares else None, rig, settings))
    except Vacuous as why:
        return Cell(math.nan, limit, True, str(why))
    except NotEvaluated as why:
        return Cell(math.nan, limit, None, str(why), vacant=True)
    except (ArithmeticError, LookupError, ValueError) as exc:  # a malformed table
        return Cell(math.nan, limit, None, f"cannot be computed: {type(exc).__name__}: {exc}")
    return Cell(value, limit, criterion.passes(value, limit))


def score(pair: Pair, settings: dict[str, dict], roles: dict[str, str]) -> Row:
    """The pair's cell of every criterion in ``settings`` (key -> settings with its limit);
    ``roles``: the scenario's {role: instance}."""
    on, off = _frame(pair.on, "with control"), _frame(pair.off, "without control")
    oracle = None if pair.oracle is None else _frame(pair.oracle, "of the oracle")
    rig = (rig_parameters(pair.on.document, roles.get("rig", "rig")) if pair.on is not None
           else "the sweep has no run with control")
    return Row(pair, {key: _cell(CRITERIA[key], given, on, off, rig, oracle) for key, given in settings.items()})


def score_sweep(sweep: Sweep, outcomes: dict[str, Outcome]) -> Scorecard:
    """The scorecard of the sweep's named cases after their runs (``outcomes``: case id -> outcome)."""
    spec = sweep.scorecard
    rows = [score(pair, settings_for(spec, pair.name), sweep.scenario.roles) for pair in pairs(sweep, outcomes)]
    return Scorecard(sweep.name, rows, {key: given["limit"] for key, given in spec["criteria"].items()},
                     sweep.scenario.stop_time)


# ---- outputs ---------------------------------------------------------------------

def scorecard_table(card: Scorecard) -> pd.DataFrame:
    """A row per case: the runs' case ids, whether every criterion passed, then each criterion's
    value, limit, pass (empty: not evaluated) and note."""
    rows = []
    for row in card.rows:
        entry = {"case": row.pair.label, "with_control": row.pair.on.case_id if row.pair.on else "",
                 "without_control": row.pair.off.case_id if row.pair.off else "",
                 **({"oracle": row.pair.oracle.case_id} if row.pair.oracle else {}), "passed": row.passed}
        for key, cell in row.cells.items():
            entry.update({key: cell.value, f"{key}_limit": cell.limit,
                          **({f"{key}_oracle": cell.bound} if CRITERIA[key].oracle_bounded else {}),
                          f"{key}_pass": "" if cell.passed is None else cell.passed, f"{key}_note": cell.note})
        rows.append(entry)
    return pd.DataFrame(rows)


def cell_text(criterion: Criterion, cell: Cell, default_limit: float) -> str:
    """'pass 4.10 %', 'fail 7.20 % (≤ 5.50 %)' where the case's limit is its own, 'pass 9.0 %
    (≤ 10.0 %; oracle 9.1 %)' where the oracle's value in the case set it, 'n/e' if not evaluated."""
    if cell.passed is None:
        return "n/e"
    own = [criterion.limit_text(cell.limit)] if cell.limit != default_limit else []
    oracle = [] if math.isnan(cell.bound) else [f"oracle {criterion.text(cell.bound)}"]
    brackets = f" ({'; '.join(own + oracle)})" if own + oracle else ""
    return f"{'pass' if cell.passed else 'FAIL'} {criterion.text(cell.value)}{brackets}"


def markdown_table(card: Scorecard) -> str:
    """The table: a row per case, a column per criterion headed by its default limit."""
    keys = list(card.defaults)
    heads = [f"{CRITERIA[k].label} {CRITERIA[k].limit_text(card.defaults[k])}" for k in keys]
    lines = ["| case | " + " | ".join(heads) + " |", "|---" * (len(keys) + 1) + "|"]
    for row in card.rows:
        cells = [cell_text(CRITERIA[k], row.cells[k], card.defaults[k]) for k in keys]
        lines.append(f"| {row.pair.label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def markdown(card: Scorecard, command: str, figure: Optional[str], traces: Optional[dict] = None,
             rates: str = "") -> str:
    notes = [f"- {row.pair.label}, {CRITERIA[key].label}: {cell.note}"
             for row in card.rows for key, cell in row.cells.items() if cell.passed is None]
    links = [f"- [{label}]({path})" for label, path in (traces or {}).items()]
    return "\n".join([
        f"# {card.name}: scorecard", "",
        f"Made by `{command}`: {card.verdict}.", "",
        "Each named case's run with control against its run without (docs/robustness.md of "
        "readhesion-cosim defines every criterion). A cell is pass or FAIL and the "
        "value; a case's own limit, where it differs from the one in the column's heading, is in "
        "brackets; n/e: not evaluated (why: below the table).", "",
        *([ORACLE_NOTE, ""] if any(not math.isnan(c.bound) for r in card.rows for c in r.cells.values()) else []),
        *([rates] if rates else []),
        markdown_table(card), "",
        *([f"![scorecard]({figure})", ""] if figure else []),
        *(["Not evaluated:", "", *notes, ""] if notes else []),
        *(["The traces of the failing cases (with control against without and the oracle, the whole run "
           f"and around where it fails{'; of drawn cases the first %d of each group of what failed' % TRACES_PER_GROUP if rates else ''}):",
           "", *links, ""] if links else []),
    ])


def _examples(card: Scorecard) -> set[str]:
    """Of drawn cases, the first ``TRACES_PER_GROUP`` failing cases of each group of what failed: a
    figure each (a trace figure costs about a second; 200 drawn cases may fail 180 times)."""
    from cosim.sweep.pass_rates import failure_groups

    return {label for labels in failure_groups(card).values() for label in labels[:TRACES_PER_GROUP]}


def write_scorecard(card: Scorecard, folder: Path, command: str, envelope: Optional[dict] = None) -> list[Path]:
    """scorecard.csv, scorecard.png, scorecard.md and a trace figure of each failing case
    (traces/CASE.png) in ``folder``; with the sweep's ``envelope``, also the pass rates in
    scorecard.md and the drawn cases' parameters (envelope-cases.csv); their paths."""
    from cosim.sweep.scorecard_figure import draw_scorecard
    from cosim.sweep.scorecard_traces import draw_failing_cases
    from cosim.sweep.summary import write_exact_csv

    folder = Path(folder)
    csv = write_exact_csv(scorecard_table(card), folder / SCORECARD_CSV)
    png = draw_scorecard(card, folder / SCORECARD_PNG)
    traces = draw_failing_cases(card, folder / TRACES, _examples(card) if envelope else None)
    md = folder / SCORECARD_MD
    relative = {label: path.relative_to(folder).as_posix() for label, path in traces.items()}
    drawn = []
    rates = ""
    if envelope:
        from cosim.sweep.envelope import draws
        from cosim.sweep.pass_rates import markdown as pass_rates

        scored = {row.pair.name for row in card.rows}
        table = pd.DataFrame([d.row() for d in draws(envelope, card.stop_time) if d.name in scored])
        drawn = [write_exact_csv(table, folder / ENVELOPE_CSV)]
        rates = pass_rates(card) + f"\nWhat each drawn case drew: [{ENVELOPE_CSV}]({ENVELOPE_CSV}).\n"
    md.write_text(markdown(card, command, png.name, relative, rates), encoding="utf-8")
    return [csv, md, png, *drawn, *traces.values()]
