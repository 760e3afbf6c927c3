"""The line-speed report (docs/line-speed.md): the key figures of sustained traction with and
without re-adhesion control (``cosim.analysis.traction``), what the issue asks of them, and the
figures a traction engineer looks at: speeds, creepage, the creep force against the peak the
rail offers, torque against the drive's limit, and the low-adhesion patch close up.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from cosim.analysis import traction
from cosim.analysis.csvio import write_atomically
from cosim.analysis.plotting import mark_friction_changes, pyplot
from cosim.analysis.style import run_style

#: what the run with control must show (docs/line-speed.md)
UTILISATION_LIMIT = 0.90  # adhesion utilisation in the patch, at least
CREEPAGE_MARGIN = 0.01  # the patch's peak creepage at most the optimum plus this (1 percentage point)
RUNS = tuple((name, run_style(name)["color"]) for name in ("without control", "with control"))  # (style: one palette)
CREEPAGE_FLOOR = 1e-3  # [%] the log axis's floor: a coasting wheel's creepage is below it


def write(without: pd.DataFrame, with_control: pd.DataFrame, out_dir: Path, rig) -> Path:
    """Figures and report.md in ``out_dir`` (``rig``: the rig's parameters, cosim.sweep.rig_parameters.RigParameters);
    the path of the report."""
    out_dir.mkdir(parents=True, exist_ok=True)
    contact = traction.Contact.of(rig.contact_G, rig.contact_a, rig.contact_b, rig.contact_C11, rig.F_N)
    frames = {"without control": without, "with control": with_control}
    drawn = [overview(frames, contact, rig, out_dir / "line-speed-overview.png"),
             patch_figure(frames, contact, out_dir / "line-speed-patch.png")]
    try:
        figures = {name: traction.traction_figures(frame, contact, rig.R_wheel, rig.gear_ratio)
                   for name, frame in frames.items()}
    except traction.TractionError as why:
        text = (f"# Line speed: sustained traction with and without re-adhesion control\n\nNo key figures: {why}.\n\n"
                + "\n".join(f"![{p.name}]({p.name})" for p in drawn) + "\n")
    else:
        text = _markdown(figures, [p.name for p in drawn],
                         traction.target_speed(with_control, rig.R_wheel, rig.gear_ratio))
    return write_atomically(out_dir / "report.md", lambda f: f.write(text))


def overview(frames: dict, contact: traction.Contact, rig, path: Path) -> Path:
    """Speeds, creepage, creep force against the curve's peak, torque against the drive's limit."""
    plt = pyplot()
    fig, axes = plt.subplots(4, 1, figsize=(10, 11), sharex=True)
    for name, colour in RUNS:
        f = frames[name]
        t = f["time"]
        axes[0].plot(t, f["rig.v_roller"], color=colour, label=f"train (roller), {name}")
        axes[0].plot(t, f["rig.v_wheel"], color=colour, ls=":", label=f"wheel, {name}")
        axes[1].plot(t, np.maximum(100 * f["rig.creepage"].abs(), CREEPAGE_FLOOR), color=colour, label=name)
        axes[2].plot(t, f["rig.creep_force"], color=colour, label=name)
        axes[3].plot(t, f["motor.T_e"], color=colour, lw=0.6, label=f"T_e, {name}")
    peak, gamma_opt = traction.curve_peak(frames["with control"], contact)
    t = frames["with control"]["time"]
    axes[0].axhline(traction.target_speed(frames["with control"], rig.R_wheel, rig.gear_ratio), color="k",
                    ls="--", lw=0.8, label="target")
    axes[1].plot(t, 100 * gamma_opt, color="k", ls="--", lw=0.8, label="optimum (the curve's peak)")
    axes[2].plot(t, peak, color="k", ls="--", lw=0.8, label="peak the rail offers")
    if "motor.T_e_max" in frames["with control"]:
        axes[3].plot(t, frames["with control"]["motor.T_e_max"], color="k", ls="--", lw=0.8,
                     label="drive's limit (field weakening)")
    labels = ("surface speed [m/s]", "|creepage| [%]", "creep force per wheel [N]", "motor torque [N.m]")
    for ax, label in zip(axes, labels):
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
        mark_friction_changes(ax, frames["with control"])
    axes[1].set_yscale("log")
    axes[1].set_ylim(bottom=CREEPAGE_FLOOR)
    axes[-1].set_xlabel("time [s]")
    axes[0].set_title("Line speed: full tractive effort through a low-adhesion patch")
    return _save(fig, path)


def patch_figure(frames: dict, contact: traction.Contact, path: Path) -> Path:
    """The patch close up: utilisation over time, and the operating points on the creep curve."""
    plt = pyplot()
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.5))
    t0, t1 = traction.low_adhesion_patch(frames["with control"])
    for name, colour in RUNS:
        f = frames[name]
        near = (f["time"] >= t0 - 0.2) & (f["time"] <= t1 + 0.2)
        part = f[near]
        left.plot(part["time"], 100 * traction.utilisation(part, contact), color=colour, label=name)
        patch = f[(f["time"] > t0) & (f["time"] <= t1)]
        right.plot(100 * patch["rig.creepage"].abs(), patch["rig.creep_force"], ".", ms=2, color=colour,
                   label=name)
    patch = frames["with control"]
    patch = patch[(patch["time"] > t0) & (patch["time"] <= t1)]
    row = patch.iloc[len(patch) // 2]
    gamma = np.logspace(-4, 0, 400)
    curve = traction.creep_force_curve(gamma, row["rig.V"], row["rig.mu0"], row["rig.A"], row["rig.B"],
                                       row["rig.k_A"], row["rig.k_S"], contact)
    right.plot(100 * gamma, curve, "k--", lw=0.8, label=f"creep curve at V = {row['rig.V']:.1f} m/s")
    left.axhline(100 * UTILISATION_LIMIT, color="k", ls=":", lw=0.8, label="90 %")
    left.set(xlabel="time [s]", ylabel="adhesion utilisation [%]", ylim=(0, 105),
             title=f"Utilisation in the patch (mu0 = {row['rig.mu0']:g}, {t0:g} to {t1:g} s)")
    right.set(xscale="log", xlabel="|creepage| [%]", ylabel="creep force per wheel [N]",
              title="Operating points in the patch")
    for ax in (left, right):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path


def _value(value: float, unit: str) -> str:
    if math.isnan(value):
        return "n/a (the train reached its target before the patch)"
    if unit == "%":
        return f"{100 * value:.2f} %"
    if unit == "kJ":
        return f"{value / 1000:.1f} kJ"
    return f"{value:.2f} {unit}"


def _markdown(figures: dict, images: list[str], target: float) -> str:
    on, off = figures["with control"], figures["without control"]
    lines = ["# Line speed: sustained traction with and without re-adhesion control", "",
             f"Full tractive effort from 5 m/s to the target of {target:g} m/s, the drive in field weakening, "
             "through a low-adhesion patch and a drop to wet rail, measurement noise on "
             "(scenarios/line-speed.yaml, docs/line-speed.md). Every number below is computed from the "
             "result tables by `cosim.analysis.traction`.", "",
             "| key figure | without control | with control |", "|---|---|---|"]
    lines += [f"| {label} | {_value(getattr(off, key), unit)} | {_value(getattr(on, key), unit)} |"
              for key, label, unit in traction.TractionFigures.ROWS]
    in_patch = not math.isnan(on.patch_utilisation)  # (else the train reached its target before the patch)
    checks = [(f"adhesion utilisation in the patch at least {100 * UTILISATION_LIMIT:.0f} %",
               on.patch_utilisation >= UTILISATION_LIMIT if in_patch else None, _value(on.patch_utilisation, "%")),
              ("the target speed reached sooner than without control", on.time_to_target < off.time_to_target,
               f"{on.time_to_target:.2f} s against {off.time_to_target:.2f} s"),
              (f"peak creepage in the patch at most the optimum + {100 * CREEPAGE_MARGIN:.0f} point",
               on.patch_peak_creepage <= on.patch_optimum_creepage + CREEPAGE_MARGIN if in_patch else None,
               f"{_value(on.patch_peak_creepage, '%')} against {_value(on.patch_optimum_creepage, '%')}")]
    lines += ["", "## With control", ""]
    lines += [f"- {'N/A' if ok is None else 'PASS' if ok else 'FAIL'}: {what} ({measured})"
              for what, ok, measured in checks]
    lines += ["", "## Without control: what is lost", "",
              f"- adhesion utilisation in the patch {_value(off.patch_utilisation, '%')} (the wheel runs at "
              f"{_value(off.patch_peak_creepage, '%')} creepage, far past the curve's peak);",
              f"- {off.time_to_target - on.time_to_target:.2f} s and "
              f"{off.distance_to_target - on.distance_to_target:.1f} m more to reach 99 % of the target;",
              f"- {off.slip_energy / max(on.slip_energy, 1e-9):.0f} times the slip energy "
              f"({_value(off.slip_energy, 'kJ')} against {_value(on.slip_energy, 'kJ')}): heat and wear.", ""]
    lines += [f"![{name}]({name})" for name in images]
    return "\n".join(lines) + "\n"
