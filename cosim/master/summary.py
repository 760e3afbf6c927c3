"""What ``cosim run`` says about a finished run: where its results are, how fast it ran,
its key figures. One concept, used by the command line and by studies (cosim.sweep.study), so
neither imports the other."""
from __future__ import annotations

from typing import Callable

import click


def print_run_summary(summary, echo: Callable[[str], None], profile: bool = False) -> None:
    """The summary of one run (a ``run.RunSummary``); ``profile``: also where the wall time went."""
    from cosim.master.execution import time_shares

    s = summary.status
    echo(f"{summary.scenario.name}: {s.status} at t={s.time_reached:.6g} s; {s.rows} rows in {summary.csv}")
    echo(f"  wall time {s.wall_time:.2f} s, real-time factor {summary.real_time_factor:.2f} "
         f"(simulated seconds per wall-clock second; above 1 is faster than real time)")
    echo(f"  {what_ran(summary.scenario, s.loop, s.loop_note)}")
    if profile and s.wall_time > 0 and s.fmu_seconds:
        do_step, exchange, master = time_shares(s.wall_time, s.fmu_seconds)
        own = {name for name, seconds in s.fmu_seconds.items() if "wait" in seconds}  # cosim.master.remote
        shares = ", ".join(f"{name} {share:.0%}{' (own process)' if name in own else ''}"
                           for name, share in do_step.items())
        echo(f"  wall time in doStep: {shares}; in get/set {exchange:.0%}; in the master {master:.0%}")
    if not s.completed:
        if summary.csv != summary.scenario.output.csv and summary.scenario.output.csv.is_file():
            echo(f"  the last complete result, {summary.scenario.output.csv}, is as it was")
        click.echo(f"cosim: error: run {s.status}: {s.message}", err=True)
        return
    if s.message:  # a complete run that an FMU ended (FMI terminateSimulation)
        echo(f"  {s.message}")
    lines = summary.phase_lines
    if lines is None:  # (not kept by the run: read from its result, with pandas)
        from cosim.analysis.key_figures import phase_lines_of_file

        lines = phase_lines_of_file(summary.csv)
    for line in lines:
        echo(f"  {line}")
    for figure in summary.figures:
        echo(f"  figure {figure}")


def what_ran(scenario, loop: str, loop_note: str = "") -> str:
    """One line: each instance's build (Python, native) and FMI version when 3.0, its own process, the
    step loop (and why the Python one, where the compiled one is built), where the FMU files are and
    which of them were built for this run."""
    from cosim.fmu.fmu_info import build_kind

    fmus = scenario.fmus.values()
    builds = ", ".join(f"{f.name} {build_kind(f.model_description)}"
                       f"{' FMI 3.0' if f.model_description.fmiVersion == '3.0' else ''}"
                       f"{' (own process)' if f.own_process else ''}" for f in fmus)
    folders = ", ".join(dict.fromkeys(str(f.path.parent) for f in fmus))
    kind = "compiled (C)" if loop == "compiled" else f"Python ({loop_note})" if loop_note else "Python"
    line = f"ran: {builds}; loop {kind}; FMUs in {folders}"
    if scenario.built:
        line += f" (built now: {', '.join(path.name for path in scenario.built)})"
    return line
