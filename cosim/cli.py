"""The ``cosim`` command line.

Exit codes: 0 success, 1 the run failed, 2 bad input. Every error is one line
on stderr that names what to fix; no traceback reaches the user.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import click

from traction_physics.parameters import ParameterError

from . import __version__
from .errors import CosimError, InputError

DEFAULT_REFERENCE_OUT = Path("results/paper-reference.csv")


def _fail(message: str, code: int) -> None:
    click.echo(f"cosim: error: {message}", err=True)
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

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except ParameterError as exc:
            _fail(str(exc), 2)
        except CosimError as exc:
            _fail(str(exc), exc.exit_code)
        except ArithmeticError as exc:
            _fail(f"run failed: {exc}", 1)
        except KeyboardInterrupt:
            _fail("interrupted", 1)


@click.group(cls=_Group)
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
    from tqdm import tqdm

    from .csvio import write_csv_atomically
    from .reference import ReferenceSetup, simulate_closed_loop
    from .reference_report import key_figures, quick_look
    from .schedules import paper_friction

    setup = ReferenceSetup(friction=paper_friction(reading), t_stop=stop_time, method=method,
                           rtol=rtol, atol=rtol / 10, output_interval=output_interval)
    started = time.perf_counter()
    with tqdm(total=stop_time, unit="s", unit_scale=True, desc="reference",
              bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}<{remaining}]",
              file=sys.stderr, disable=None) as bar:
        frame = simulate_closed_loop(setup, progress=lambda t: bar.update(t - bar.n))
    wall = time.perf_counter() - started
    write_csv_atomically(frame, out)
    click.echo(f"wrote {out} ({len(frame)} rows)")
    if plot:
        png = quick_look(frame, out.with_suffix(".png"),
                         f"Monolithic reference, paper scenario (Table 1, {reading} reading)")
        click.echo(f"wrote {png}")
    click.echo(f"wall time {wall:.1f} s, real-time factor {stop_time / wall:.2f}")
    for line in key_figures(frame):
        click.echo(line)


@main.command()
@click.argument("names", nargs=-1)
@click.option("--out", type=click.Path(file_okay=False, path_type=Path), default=Path("fmus"),
              show_default=True, help="Folder for the built FMUs.")
@click.option("--source", type=click.Path(file_okay=False, exists=True, path_type=Path),
              default=None, help="Folder with the FMU sources (default: the installed pythonfmu_src).")
@click.option("--force", is_flag=True, help="Rebuild even when up to date.")
def build(names, out, source, force):
    """Build the FMUs (all three, or the NAMES given), rebuilding only what changed."""
    from .fmu_build import FMU_NAMES, build_all, built_digest

    unknown = [n for n in names if n not in FMU_NAMES]
    if unknown:
        raise InputError(f"unknown FMU {unknown[0]!r}: expected one of {', '.join(FMU_NAMES)}")
    for path, rebuilt in build_all(out, names or FMU_NAMES, source, force):
        state = "built" if rebuilt else "up to date"
        click.echo(f"{path}  {state}  (sources sha256:{built_digest(path)})")


if __name__ == "__main__":
    main()
