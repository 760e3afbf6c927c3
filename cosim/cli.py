"""The ``cosim`` command line.

Exit codes: 0 success, 1 the run failed, 2 bad input. Every error is one line
on stderr that names what to fix; no traceback reaches the user (COSIM_DEBUG=1
shows the traceback of an internal error).
"""
from __future__ import annotations

import os
import shlex
import sys
from pathlib import Path

import click

from cosim import __version__
from cosim.errors import CosimError, InputError, is_parameter_error
from cosim.master.algorithm import ALGORITHMS

DEFAULT_REFERENCE_OUT = Path("results/paper-reference.csv")


def _fail(message: str, code: int) -> None:
    """Every problem on a line of its own, each line complete."""
    for line in str(message).splitlines() or [""]:
        click.echo(f"cosim: error: {line}", err=True)
    sys.exit(code)


class _Group(click.Group):
    """Turns usage errors and the tool's own errors into one line and an exit code."""

    def main(self, args=None, prog_name=None, **extra):
        try:
            result = super().main(args=args, prog_name=prog_name, standalone_mode=False, **extra)
        except click.exceptions.NoArgsIsHelpError as exc:
            click.echo(exc.ctx.get_help())
            sys.exit(0)
        except click.UsageError as exc:
            command = exc.ctx.command_path if exc.ctx else "cosim"
            hint = f" (see '{command} --help')"
            _fail(f"{exc.format_message()}{hint}", 2)
        except click.exceptions.Exit as exc:
            sys.exit(exc.exit_code)
        except click.Abort:
            _fail("interrupted", 1)
        sys.exit(result if isinstance(result, int) else 0)

    def list_commands(self, ctx):
        """In the order of the work (COMMAND_SUMMARIES), then any other."""
        ordered = [name for name in COMMAND_SUMMARIES if name in self.commands]
        return ordered + sorted(set(self.commands) - set(ordered))

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except CosimError as exc:
            _fail(str(exc), exc.exit_code)
        except ArithmeticError as exc:
            _fail(f"run failed: {exc}", 1)
        except KeyboardInterrupt:
            _fail("interrupted", 1)
        except BrokenPipeError:  # cosim ... | head -1: the reader left before cosim finished writing
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())  # (nothing more to flush into the closed pipe at exit)
            _fail("standard output was closed before cosim finished writing to it (broken pipe)", 2)
        except (click.exceptions.ClickException, click.exceptions.Exit, click.Abort):
            raise  # usage errors: main() turns them into one line
        except Exception as exc:  # a bug of ours: still one line, the traceback on request
            if is_parameter_error(exc):
                _fail(str(exc), 2)
            if os.environ.get("COSIM_DEBUG"):
                raise
            _fail(f"internal error: {type(exc).__name__}: {exc} (set COSIM_DEBUG=1 for the traceback, "
                  f"and please report it)", 1)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="cosim")
def main():
    """Co-simulation of a railway wheelset roller rig with re-adhesion control."""


@main.command()
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path),
              default=DEFAULT_REFERENCE_OUT, show_default=True, help="CSV to write.")
@click.option("--stop-time", type=click.FloatRange(min=0, min_open=True), default=3.5,
              show_default=True, help="[s]")
@click.option("--output-interval", type=click.FloatRange(min=0, min_open=True), default=1e-4,
              show_default=True,
              help="Row spacing [s], a multiple of the current-control sample time.")
@click.option("--reading", type=click.Choice(["polach", "literal"]), default="polach",
              show_default=True, help="How Table 1 is read (docs/physics.md).")
@click.option("--method", type=click.Choice(["LSODA", "Radau", "BDF"]), default="LSODA",
              show_default=True, help="Stiff scipy solver.")
@click.option("--rtol", type=click.FloatRange(min=0, min_open=True), default=1e-9,
              show_default=True)
@click.option("--plot/--no-plot", default=True, show_default=True,
              help="Also draw a PNG beside the CSV.")
def reference(out, stop_time, output_interval, reading, method, rtol, plot):
    """Run the monolithic reference of the paper scenario (eq. 3-10, 3-11) to a CSV."""
    from cosim.reference import run_reference

    run_reference(reading, stop_time, output_interval, method, rtol, out, plot, click.echo)


@main.command()
@click.argument("names", nargs=-1)
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("fmus"),
              show_default=True, help="Folder for the built FMUs.")
@click.option("--source", type=click.Path(file_okay=False, exists=True, path_type=Path),
              default=None, help="Folder with the FMU sources (default: the installed pythonfmu_src).")
@click.option("--force", is_flag=True, help="Rebuild even when up to date.")
@click.option("--native", is_flag=True,
              help="Build the native (C) FMUs (motor, rig, controllers, the SSP export's signal source) into "
                   "OUT/native/ instead (docs/native.md).")
@click.option("--fmi3", is_flag=True, help="With --native (implied): as FMI 3.0 FMUs, into OUT/native-fmi3/.")
def build(names, out, source, force, native, fmi3):
    """Build the FMUs (all of the kind, or the NAMES given), rebuilding only what changed."""
    from cosim.fmu.command import build_command

    build_command(names, out, source, force, native, fmi3, click.echo)


def _echo_warnings(warnings) -> None:
    for w in warnings:
        click.echo(f"cosim: warning: {w}", err=True)


@main.command()
@click.argument("scenario", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Result CSV (default: the scenario's output.csv).")
@click.option("--set", "set_values", multiple=True, metavar="INSTANCE.VARIABLE=VALUE",
              help="Set a parameter or hold an input at a value; repeatable.")
@click.option("--stop-time", type=float, default=None, help="Override stop_time [s].")
@click.option("--step", "steps", multiple=True, metavar="INSTANCE=SECONDS",
              help="Override an FMU's communication step; repeatable.")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Stop the run after this many wall-clock seconds.")
@click.option("--force", is_flag=True, help="Overwrite an output file that is not a cosim result.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
@click.option("--native-plant", is_flag=True,
              help="Run the motor and the rig as their native (C) builds, fmus/native/; the result "
                   "CSV's name (a study's CSVs, figures and report folder) gains -native-plant (docs/native.md).")
@click.option("--native", is_flag=True,
              help="Run every FMU that has a native (C) build as that build (motor, rig, controller: no "
                   "Python in any FMU); the result CSV's name (a study's: every file) gains -native (docs/native.md).")
@click.option("--profile", is_flag=True,
              help="Also say where the wall time went: each FMU's doStep, get/set, the master.")
@click.option("--algorithm", type=click.Choice(list(ALGORITHMS)), default=None,
              help="The master algorithm instead of the scenario's (jacobi: as libcosim's fixedStep).")
def run(scenario, out, set_values, stop_time, steps, timeout, force, quiet, native_plant, native, profile,
        algorithm):
    """Run a SCENARIO (or a study of several) and write CSV results, metadata and figures."""
    from cosim.scenario.document import document_kind
    from cosim.scenario.model import Overrides
    from cosim.master.native_library import notices

    overrides = Overrides.from_options(set_values, stop_time, steps, out, native_plant, algorithm, native)
    progress = False if quiet else None
    kind = document_kind(scenario)  # (the sweep package only for a sweep or a study: a plain run needs none of it)
    if kind == "sweep":
        raise InputError(f"{scenario}: this is a sweep (it names a scenario and the values to run it with): "
                         f"run it with cosim sweep {scenario}")
    if kind == "study":
        from cosim.sweep.study import run_study

        _echo_warnings(notices())
        result = run_study(scenario, overrides, force=force, progress=progress, timeout=timeout,
                           echo=click.echo, warn=_echo_warnings, profile=profile)
        sys.exit(0 if result else 1)
    from cosim.master.run import run_scenario
    from cosim.scenario.load import load_scenario
    from cosim.master.summary import print_run_summary

    loaded = load_scenario(scenario, overrides)
    _echo_warnings([*loaded.warnings, *notices()])
    summary = run_scenario(scenario, force=force, progress=progress, timeout=timeout, scenario=loaded)
    print_run_summary(summary, click.echo, profile=profile)
    sys.exit(0 if summary.status.completed else 1)


@main.command()
@click.argument("sweep_file", metavar="SWEEP", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Cases run at once (default: the number of CPUs; with --scheduler, the cluster's threads).")
@click.option("--dask", "use_dask", is_flag=True,
              help="Run the cases on Dask: a local cluster of --workers processes, or --scheduler's.")
@click.option("--scheduler", metavar="ADDRESS", default=None,
              help="A running Dask scheduler, e.g. tcp://host:8786 (implies --dask); the workers "
                   "must share the output folder and the FMUs' filesystem.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Output folder (default: the sweep's output.folder).")
@click.option("--timeout", type=click.FloatRange(min=0, min_open=True), default=None,
              help="Stop a case's run after this many wall-clock seconds.")
@click.option("--rerun", is_flag=True, help="Run every case, also those complete and unchanged.")
@click.option("--fmu", "fmus", multiple=True, metavar="INSTANCE=PATH",
              help="Run the cases on this FMU file for INSTANCE instead of the scenario's (not built); "
                   "repeatable.")
@click.option("--python", "builds", flag_value="python", default=None, help="Every project FMU as its Python build.")
@click.option("--native-plant", "builds", flag_value="native-plant", help="The motor and rig as their C builds.")
@click.option("--native", "builds", flag_value="native", help="Every FMU with a C build as that build (docs/native.md).")
@click.option("--case", "case_name", metavar="NAME", default=None,
              help="Run and score only the named case NAME (a drawn envelope case such as env-007, say).")
@click.option("--quiet", is_flag=True, help="No progress bar.")
def sweep(sweep_file, workers, use_dask, scheduler, out, timeout, rerun, fmus, builds, case_name, quiet):
    """Run the scenario of a SWEEP file over a grid, random samples, named or drawn cases.

    Each case writes its own folder (OUT/cases/<id>/: scenario, CSV, metadata); cases complete
    for unchanged inputs are skipped; OUT/summary.csv has a row per case (values, status, key
    figures), printed too, and a figure draws a key figure against the values (docs/sweeps.md).
    A sweep file with a scorecard also writes OUT/scorecard.csv, .md and .png and prints the
    table (docs/robustness.md). Exit code 0 if every case completed (and, with a scorecard,
    every criterion of every case passed), 1 if not, 2 for a bad sweep file.
    """
    from cosim.sweep.sweep_file import load_sweep, only_case
    from cosim.sweep.runner import DaskWorkers, LocalWorkers, plan_sweep, run_pending

    from cosim.scenario.model import parse_assignments

    loaded = load_sweep(sweep_file, out, parse_assignments(fmus, "--fmu"), builds)
    if case_name is not None:
        loaded = only_case(loaded, case_name)
    _echo_warnings(loaded.scenario.warnings)
    plan = plan_sweep(loaded, rerun)
    from cosim.sweep.report import plan_line, report_scorecard, report_summary

    click.echo(plan_line(loaded, plan))
    if plan.pending:
        count = workers or os.cpu_count() or 1
        backend = (DaskWorkers(scheduler, workers if scheduler else count) if use_dask or scheduler
                   else LocalWorkers(count))
        with backend:
            click.echo(f"running on {backend.description}")
            run_pending(plan, loaded, backend, timeout, progress=False if quiet else None)
    completed = report_summary(loaded, plan, click.echo)
    scored = report_scorecard(loaded, plan, click.echo, shlex.join(["cosim", *sys.argv[1:]]))
    sys.exit(0 if scored and completed else 1)


@main.command()
@click.argument("scenario", type=click.Path(dir_okay=False, path_type=Path))
def validate(scenario):
    """Check a SCENARIO (or study, or sweep) against the schema and its FMUs, without running it."""
    from cosim.scenario.document import document_kind

    kind = document_kind(scenario)
    if kind == "sweep":
        _validate_sweep(scenario)
        return
    if kind == "study":
        from cosim.sweep.study import validate_study

        for warning_list in validate_study(scenario):
            _echo_warnings(warning_list)
        click.echo(f"{scenario}: valid study")
        return
    from cosim.scenario.load import load_scenario

    loaded = load_scenario(scenario)
    _echo_warnings(loaded.warnings)
    steps = ", ".join(f"{n} {f.step_ns / 1e9:g} s" for n, f in loaded.fmus.items())
    click.echo(f"{scenario}: valid ({len(loaded.fmus)} FMUs: {steps}; {loaded.algorithm}; "
               f"{loaded.start_time:g} to {loaded.stop_time:g} s)")


def _validate_sweep(path: Path) -> None:
    from cosim.sweep.report import validity_line
    from cosim.sweep.sweep_file import load_sweep

    loaded = load_sweep(path)
    _echo_warnings(loaded.scenario.warnings)
    click.echo(validity_line(path, loaded))


@main.command()
@click.argument("fmu", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--markdown", is_flag=True, help="As a Markdown table (as in docs/fmus.md).")
def info(fmu, markdown):
    """List the variables of an FMU: causality, type, unit, start, description."""
    from cosim.fmu.fmu_info import describe, markdown_table

    click.echo(markdown_table(fmu) if markdown else describe(fmu))


@main.command()
@click.argument("csv", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("columns", nargs=-1)
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="PNG to write (default: beside the CSV).")
def plot(csv, columns, out):
    """Plot COLUMNS (default: all) of a result CSV against time."""
    from cosim.analysis.plotting import plot_csv

    path = plot_csv(csv, columns, out or csv.with_suffix(".png"))
    click.echo(f"wrote {path}")


@main.command()
@click.argument("reference", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("test", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--time-tolerance", type=float, default=0.0, show_default=True,
              help="Half-width of the tube in time [s]: jumps may shift by this much.")
@click.option("--rel-tolerance", type=float, default=1e-3, show_default=True,
              help="Half-height of the tube relative to the reference signal's range "
                   "(the larger of this and the absolute tolerance applies).")
@click.option("--abs-tolerance", type=float, default=1e-9, show_default=True,
              help="Half-height of the tube in the signal's unit (the larger applies).")
@click.option("--signals", "patterns", multiple=True, metavar="PATTERN",
              help="Compare only columns matching these wildcards (repeatable; default all).")
@click.option("--exclude", multiple=True, metavar="PATTERN",
              help="Leave out columns matching these wildcards (repeatable), e.g. inputs another tool logs.")
@click.option("--skip-first", is_flag=True,
              help="Leave out each file's first row (libcosim logs inputs as 0 before their first exchange).")
@click.option("--rename", multiple=True, metavar="OLD=NEW",
              help="Columns beginning with OLD begin with NEW, in both files (repeatable), e.g. plant.rig.=rig.")
@click.option("--plot", "plot_dir", type=click.Path(file_okay=False, path_type=Path), default=None,
              help="Draw each failing signal with its tube into this folder.")
def compare(reference, test, time_tolerance, rel_tolerance, abs_tolerance, patterns, exclude, skip_first, rename, plot_dir):
    """Compare TEST against REFERENCE signal by signal; exit 0 if every signal passes, 1 if not."""
    from cosim.analysis.compare import Tolerances, compare_files

    tol = Tolerances(time=time_tolerance, relative=rel_tolerance, absolute=abs_tolerance)
    results = compare_files(reference, test, tol, patterns or ("*",), plot_dir, exclude, skip_first, rename)
    failed = [r for r in results if not r.passed]
    for r in results:
        click.echo(r.verdict())
    click.echo(f"{len(results) - len(failed)} of {len(results)} signals pass")
    sys.exit(1 if failed else 0)


@main.command()
@click.argument("scenario", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--format", "kind", type=click.Choice(["osp", "ssp", "container"]), default="osp", show_default=True,
              help="osp: libcosim's system structure and scenario; ssp: an SSP 1.0 archive (Ecos, libcosim); "
                   "container: INSTANCES as one FMU.")
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), required=True,
              help="Folder for the export.")
@click.option("--instances", default=None, metavar="A,B",
              help="With --format container: the instances to put in it (default: the plant's rig and motor).")
@click.option("--native-plant", is_flag=True, help="Export the motor and the rig as their native (C) builds.")
@click.option("--native", is_flag=True, help="Export every FMU that has a native (C) build as that build.")
def export(scenario, kind, out, instances, native_plant, native):
    """Export SCENARIO for libcosim (OspSystemStructure.xml and a libcosim scenario), as an SSP
    archive, or some of its FMUs as one FMU with the scenario around it (docs/third-party.md)."""
    from cosim.interop.export import export_scenario
    from cosim.scenario.load import load_scenario
    from cosim.scenario.document import document_kind
    from cosim.scenario.model import Overrides

    kind_of_file = document_kind(scenario)
    if kind_of_file != "scenario":
        raise InputError(f"{scenario}: this is a {kind_of_file}, not a scenario: export one of the scenarios it runs")
    instances = instances.split(",") if instances else None
    loaded = load_scenario(scenario, Overrides(native_plant=native_plant, native=native))
    for path in export_scenario(loaded, kind, out, instances,
                                lambda note: click.echo(f"cosim: note: {note}", err=True), native):
        click.echo(f"wrote {path}")


@main.command(name="libcosim-csv")
@click.argument("log_dir", type=click.Path(file_okay=False, exists=True, path_type=Path))
@click.option("--out", type=click.Path(dir_okay=False, path_type=Path), required=True)
def libcosim_csv(log_dir, out):
    """Merge libcosim's per-simulator CSV logs into one result table (time, instance.variable)."""
    from cosim.interop.libcosim_logs import read_libcosim_logs
    from cosim.analysis.csvio import write_csv_atomically

    frame = read_libcosim_logs(log_dir)
    write_csv_atomically(frame, out)
    click.echo(f"wrote {out} ({len(frame)} rows, {len(frame.columns) - 1} signals)")


#: ``cosim --help``: one line a command (at most 62 characters: whole in 80 columns), in the
#: order of the work
COMMAND_SUMMARIES = {
    "run": "Run a scenario or a study: results, figures, a summary.",
    "sweep": "Run a scenario over a grid, samples or named cases.",
    "validate": "Check a scenario, study or sweep file without running it.",
    "compare": "Compare two result CSVs signal by signal in a tube.",
    "plot": "Plot columns of a result CSV against time.",
    "reference": "Run the monolithic reference (the ground truth).",
    "build": "Build the FMUs (--native: the C builds); only what changed.",
    "info": "List an FMU's variables with causality, type, unit, start.",
    "export": "Export for libcosim or Ecos, or the plant as one FMU.",
    "libcosim-csv": "Merge libcosim's CSV logs into one result table.",
}
for _name, _summary in COMMAND_SUMMARIES.items():
    main.commands[_name].short_help = _summary

if __name__ == "__main__":
    main()
