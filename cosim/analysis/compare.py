"""Comparing two result tables signal by signal, in a tube around the reference.

The tube is pyfunnel's (LBNL's funnel library, the algorithm of csv-compare used
for Modelica regression tests): around every reference point a rectangle of
half-width ``time_tolerance`` [s] and half-height max(``abs_tolerance``,
``rel_tolerance`` x range of the reference signal); the test signal passes where it
stays inside the union of those rectangles. So the two files may have different time grids, and a
jump may be shifted by up to the time tolerance. Both files must span the same
time interval.
"""
from __future__ import annotations

import fnmatch
import math
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Sequence

import numpy as np
import pandas as pd

from cosim.analysis.csvio import TableError, read_result_table
from cosim.errors import InputError


@dataclass(frozen=True)
class Tolerances:
    time: float = 0.0  # [s]
    relative: float = 1e-3  # of the reference signal's range
    absolute: float = 1e-9  # in the signal's unit

    def __post_init__(self):
        for name in ("time", "relative", "absolute"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"{name} tolerance must be a number >= 0, got {value!r}")


@dataclass(frozen=True)
class SignalResult:
    name: str
    passed: bool
    max_excess: float  # largest distance of the test outside the tube (0 inside)
    at_time: float  # where it occurs [s]
    max_difference: float  # largest |test - reference| at the test's time points (interpolated)
    reason: str = ""

    def verdict(self) -> str:
        """One line: PASS or FAIL, the signal, and by how much."""
        if self.passed:
            return f"PASS  {self.name}  (largest difference {self.max_difference:.3g})"
        if self.reason:
            return f"FAIL  {self.name}  {self.reason}"
        return (f"FAIL  {self.name}  outside the tube by up to {self.max_excess:.3g} at t={self.at_time:.6g} s "
                f"(largest difference {self.max_difference:.3g})")


def _read(path: Path) -> pd.DataFrame:
    try:
        frame = read_result_table(path)
    except TableError as exc:
        raise InputError(str(exc)) from None
    if len(frame) < 2:
        raise InputError(f"{path}: needs at least two rows, has {len(frame)}")
    time = pd.to_numeric(frame["time"], errors="coerce").to_numpy(float)
    if not np.isfinite(time).all() or (np.diff(time) < 0).any():
        raise InputError(f"{path}: the time column must be finite numbers that do not decrease")
    return frame


def _after_first_row(frame: pd.DataFrame, path: Path) -> pd.DataFrame:
    if len(frame) < 3:
        raise InputError(f"{path}: needs at least two rows after the first, has {len(frame) - 1}")
    return frame.iloc[1:].reset_index(drop=True)


def _funnel(x_ref, y_ref, x_test, y_test, tol: Tolerances, workdir: Path):
    import pyfunnel

    status = pyfunnel.compareAndReport(list(x_ref), list(y_ref), list(x_test), list(y_test),
                                       outputDirectory=str(workdir), atolx=tol.time, atoly=tol.absolute,
                                       rtoly=tol.relative)
    if status != 0:
        raise InputError(f"the tube comparison failed (funnel status {status})")
    errors = pd.read_csv(workdir / "errors.csv")
    bounds = (pd.read_csv(workdir / "lowerBound.csv"), pd.read_csv(workdir / "upperBound.csv"))
    return errors, bounds


def _inside_pointwise(y_ref: np.ndarray, y_test: np.ndarray, tol: Tolerances) -> bool:
    """On one time grid: is every test value within the tube's half-height of the reference
    value at the same time, max(absolute, relative x the reference's range)?"""
    half_height = max(tol.absolute, tol.relative * float(np.ptp(y_ref)))
    return bool(np.all(np.abs(y_test - y_ref) <= half_height))


def _numbers(column: pd.Series) -> np.ndarray:
    """A column as numbers; the words true and false (a Boolean as the Reference FMUs' results and
    fmpy write it) as 1 and 0, anything else not a number as NaN."""
    if column.dtype == object:
        column = column.replace({"true": 1.0, "false": 0.0, "True": 1.0, "False": 0.0})
    return pd.to_numeric(column, errors="coerce").to_numpy(float)


def selected(columns, patterns: Sequence[str] = ("*",), exclude: Sequence[str] = ()) -> list[str]:
    """The signal columns matching one of ``patterns`` and none of ``exclude``."""
    def matches(c, ps):
        return any(fnmatch.fnmatchcase(c, p) for p in ps)
    return [c for c in columns if c != "time" and matches(c, patterns) and not matches(c, exclude)]


def compare_frames(reference: pd.DataFrame, test: pd.DataFrame, tol: Tolerances,
                   patterns: Sequence[str] = ("*",), keep_tubes: bool = False, exclude: Sequence[str] = ()):
    """One SignalResult per reference column matching ``patterns`` and not ``exclude`` (and the
    tubes if asked)."""
    columns = selected(reference.columns, patterns, exclude)
    x_ref, x_test = reference["time"].to_numpy(float), test["time"].to_numpy(float)
    span_ok = math.isclose(x_ref[0], x_test[0], abs_tol=1e-9) and math.isclose(x_ref[-1], x_test[-1], abs_tol=1e-9)
    same_grid = bool(np.array_equal(x_ref, x_test))
    results, tubes = [], {}
    with tempfile.TemporaryDirectory(prefix="cosim-compare-") as tmp:
        test_only = [c for c in test.columns if c not in reference.columns]
        for k, name in enumerate(columns):
            if name not in test.columns:
                results.append(SignalResult(name, False, math.inf, math.nan, math.inf,
                                            "missing in the test file" + prefix_hint(name, test_only)))
                continue
            if not span_ok:
                results.append(SignalResult(name, False, math.inf, math.nan, math.inf,
                                            f"time spans differ: reference {x_ref[0]:g}-{x_ref[-1]:g} s, "
                                            f"test {x_test[0]:g}-{x_test[-1]:g} s"))
                continue
            y_ref, y_test = _numbers(reference[name]), _numbers(test[name])
            if not (np.isfinite(y_ref).all() and np.isfinite(y_test).all()):
                results.append(SignalResult(name, False, math.inf, math.nan, math.inf,
                                            "not a finite number in every row"))
                continue
            inside = same_grid and _inside_pointwise(y_ref, y_test, tol)
            if inside and not keep_tubes:
                # every test point inside the rectangle of the reference point at its own time: inside
                # the tube, exactly (pyfunnel's tube, built in floating point, can miss it by rounding
                # at tolerances near the signal's resolution)
                results.append(SignalResult(name, True, 0.0, float(x_ref[0]),
                                            float(np.max(np.abs(y_test - y_ref)))))
                continue
            errors, bounds = _funnel(x_ref, y_ref, x_test, y_test, tol, Path(tmp) / str(k))
            if inside:  # (the tube is drawn, the verdict exact)
                errors = errors.assign(y=0.0)
            excess = errors["y"].abs().to_numpy()
            worst = int(np.argmax(excess))
            difference = float(np.max(np.abs(y_test - np.interp(x_test, x_ref, y_ref))))
            results.append(SignalResult(name, bool(excess.max() == 0.0), float(excess[worst]),
                                        float(errors["x"].iloc[worst]), difference))
            if keep_tubes:
                tubes[name] = bounds
    return (results, tubes) if keep_tubes else results


def parse_rename(text: str) -> tuple[str, str]:
    """``OLD=NEW`` of --rename: a column-name prefix and what it becomes."""
    old, equals, new = text.partition("=")
    if not equals or not old or "=" in new:
        raise InputError(f"--rename {text}: expected OLD=NEW, a column-name prefix and its replacement "
                         f"(e.g. plant.rig.=rig.)")
    return old, new


def renamed(frame: pd.DataFrame, renames: Sequence[tuple[str, str]], path: Path) -> pd.DataFrame:
    """The columns beginning with a rename's OLD begin with its NEW instead (the first rename that
    applies); two columns ending up with one name is bad input."""
    def rename(column: str) -> str:
        for old, new in renames:
            if column.startswith(old):
                return new + column[len(old):]
        return column
    names = [rename(c) for c in frame.columns]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise InputError(f"{path}: --rename gives two columns the name {twice[0]}")
    return frame.set_axis(names, axis=1)


def prefix_hint(name: str, candidates: Sequence[str]) -> str:
    """Where ``name`` is in ``candidates`` under another prefix (the longest shared dotted tail,
    one candidate only), the rename that maps it: a container's run names its plant's columns
    ``plant.rig.*`` where the run of the separate FMUs has ``rig.*``."""
    parts = name.split(".")

    def shared_tail(candidate: str) -> int:
        other, k = candidate.split("."), 0
        while k < min(len(parts), len(other)) and parts[-1 - k] == other[-1 - k]:
            k += 1
        return k

    tails = {c: shared_tail(c) for c in candidates}
    longest = max(tails.values(), default=0)
    best = [c for c, k in tails.items() if k == longest]
    if longest == 0 or len(best) != 1:
        return ""
    # the differing heads, with the tail's first part if it is not the last (so a rename reads
    # plant.rig.=rig., an instance's new name)
    keep = 1 if longest > 1 else 0

    def head(names: list[str]) -> str:
        n = len(names) - longest + keep
        return ".".join(names[:n]) + "." if n else ""
    return f" (the test file has {best[0]}: --rename {head(best[0].split('.'))}={head(parts)})"


def compare_files(reference: Path, test: Path, tol: Tolerances = Tolerances(),
                  patterns: Sequence[str] = ("*",), plot_dir: Optional[Path] = None,
                  exclude: Sequence[str] = (), skip_first: bool = False,
                  renames: Sequence[str] = ()) -> list[SignalResult]:
    """Compare two result CSVs; with ``plot_dir``, draw every failing signal there. ``exclude``:
    patterns of signals left out; ``skip_first``: each file's first row left out (another tool's
    log may hold inputs as 0 before their first exchange: libcosim's does); ``renames``: "OLD=NEW"
    column-name prefixes renamed in both files before anything is matched."""
    pairs = [parse_rename(text) for text in renames]
    ref, tst = (renamed(_read(path), pairs, path) for path in (reference, test))
    if skip_first:
        ref, tst = (_after_first_row(frame, path) for frame, path in ((ref, reference), (tst, test)))
    if not selected(ref.columns, patterns, exclude):
        raise InputError(f"{reference}: no column matches {', '.join(patterns)}"
                         + (f" but not {', '.join(exclude)}" if exclude else ""))
    results, tubes = compare_frames(ref, tst, tol, patterns, keep_tubes=True, exclude=exclude)
    if plot_dir is not None:
        for r in results:
            if not r.passed and r.name in tubes:
                _draw(ref, tst, r, tubes[r.name], Path(plot_dir))
    return results


def _draw(ref: pd.DataFrame, test: pd.DataFrame, result: SignalResult, bounds, folder: Path) -> Path:
    from cosim.analysis.plotting import pyplot

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    lower, upper = bounds
    ax.fill_between(lower["x"], lower["y"], np.interp(lower["x"], upper["x"], upper["y"]), color="tab:blue",
                    alpha=0.2, label="tolerance tube")
    ax.plot(ref["time"], ref[result.name], lw=1.0, label="reference")
    ax.plot(test["time"], test[result.name], lw=1.0, ls="--", label="test")
    ax.axvline(result.at_time, color="tab:red", lw=0.8, ls=":")
    ax.set_title(f"{result.name}: largest excess {result.max_excess:.3g} at t = {result.at_time:.6g} s")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(result.name)
    ax.legend()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{result.name}.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
