"""The paper's figures and a Markdown report of the headline numbers (Zhao & Liang).

Fig. 2 comes from the Polach model itself; Figs. 4-7 (estimates against truth)
from the run without re-adhesion control, as in the paper's section 3; Figs.
10-14 compare the runs (the study draws them whole; here they are zoomed on the
first low-adhesion step, where the slip happens): without control, with the
robust controller and, when given, with the paper's published one. A figure of
the robust controller's own outputs at that step shows why it acts. Every number
in the report is computed from the result tables by ``cosim.analysis.metrics``.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from traction_physics.parameters import ContactParams, RigParams
from traction_physics.polach import TABLE1, optimum_creepage, polach_force

from cosim.analysis import metrics
from cosim.analysis.plotting import mark_friction_changes, pyplot
from cosim.analysis.style import run_style

F_N = 5000.0
ESTIMATES = (  # figure number, estimate, truth, label, unit, scale
    (4, "controller.T_e_est", "motor.T_e", "electric torque", "N.m", 1.0),
    (5, "controller.creepage_est", "rig.creepage", "creepage", "%", 100.0),
    (6, "controller.creep_force_est", "rig.creep_force", "creep force per wheel", "N", 1.0),
    (7, "controller.mu_est", "rig.mu", "traction coefficient", "1", 1.0),
)
COMPARISONS = (
    (10, "rig.omega_wheel", "wheel speed", "rad/s", 1.0),
    (11, "rig.omega_roller", "roller speed", "rad/s", 1.0),
    (12, "rig.creepage", "creepage", "%", 100.0),
    (13, "rig.creep_force", "creep force per wheel", "N", 1.0),
)


def figure_2(path: Path, contact: ContactParams = ContactParams()) -> Path:
    """Creep curves of the Table 1 conditions at 5 kN, at 10 m/s (Fig. 2) and at the rig's speed."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
    gamma = np.linspace(1e-5, 0.4, 800)
    for ax, V, title in ((axes[0], 10.0, "10 m/s (the paper's Fig. 2)"),
                         (axes[1], 0.25, "0.25 m/s (the rig's speed)")):
        for name, cond in TABLE1.items():
            F = [polach_force(cond, contact, F_N, g, V) for g in gamma]
            line, = ax.plot(100 * gamma, F, label=f"{name.replace('_', ' ')} (mu0 = {cond.mu0:g})")
            g_opt, F_opt = optimum_creepage(cond, contact, F_N, V)
            ax.plot(100 * g_opt, F_opt, "o", color=line.get_color())
            ax.annotate(f"{100 * g_opt:.1f} %", (100 * g_opt, F_opt), xytext=(4, 4),
                        textcoords="offset points", fontsize=8, color=line.get_color())
        ax.set_xlabel("creepage [%]")
        ax.set_ylabel("creep force per wheel [N]")
        ax.set_title(f"Creep curves at {title}")
        ax.grid(True, lw=0.3)
    axes[0].set_xlim(0, 20)
    axes[0].legend(loc="lower right", fontsize=8)
    fig.suptitle("Fig. 2: creepage - creep force, Polach model, F_N = 5 kN, optimum creepage marked")
    return _save(fig, path)


def estimate_figure(frame: pd.DataFrame, spec, path: Path, zoom: tuple[float, float]) -> Path:
    """Estimate against truth over the run, the error, and a zoom on a slip episode."""
    number, estimate, truth, label, unit, scale = spec
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), constrained_layout=True)
    t = frame["time"]
    axes[0].plot(t, scale * frame[truth], lw=1.0, label="true")
    axes[0].plot(t, scale * frame[estimate], lw=0.8, ls="--", label="estimated")
    axes[1].plot(t, scale * (frame[estimate] - frame[truth]), lw=0.8, color="tab:red")
    near = (t >= zoom[0]) & (t <= zoom[1])
    axes[2].plot(1000 * (t[near] - zoom[0]), scale * frame[truth][near], lw=1.2, label="true")
    axes[2].plot(1000 * (t[near] - zoom[0]), scale * frame[estimate][near], lw=1.0, ls="--",
                 label="estimated")
    axes[0].set_ylabel(f"{label} [{unit}]")
    axes[1].set_ylabel(f"error [{unit}]")
    axes[2].set_ylabel(f"{label} [{unit}]")
    axes[0].set_xlabel("time [s]")
    axes[1].set_xlabel("time [s]")
    axes[2].set_xlabel(f"time after {zoom[0]:g} s [ms]")
    axes[2].set_title(f"zoom: the speed step at {zoom[0]:g} s, mu0 = 0.06")
    for ax in axes[:2]:
        mark_friction_changes(ax, frame)
    for ax in axes:
        ax.grid(True, lw=0.3)
    axes[0].legend(loc="upper right")
    fig.suptitle(f"Fig. {number}: estimation of the {label} (no re-adhesion control)")
    return _save(fig, path)


def comparison_zoom(frames: dict[str, pd.DataFrame], spec, path: Path, zoom: tuple[float, float]) -> Path:
    number, column, label, unit, scale = spec
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 4.5), constrained_layout=True)
    for name, frame in frames.items():
        near = (frame["time"] >= zoom[0]) & (frame["time"] <= zoom[1])
        ax.plot(1000 * (frame["time"][near] - zoom[0]), scale * frame[column][near], label=name, **run_style(name))
    ax.set_xlabel(f"time after {zoom[0]:g} s [ms]")
    ax.set_ylabel(f"{label} [{unit}]")
    ax.set_title(f"Fig. {number} (zoom): {label} at the speed step at {zoom[0]:g} s, mu0 = 0.06")
    ax.grid(True, lw=0.3)
    ax.legend()
    return _save(fig, path)


def creepage_force_plane(frames: dict[str, pd.DataFrame], path: Path) -> Path:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 5), constrained_layout=True)
    for name, frame in frames.items():
        low = frame["rig.mu0"] == 0.06
        ax.plot(100 * frame["rig.creepage"][low], frame["rig.creep_force"][low], ".", ms=2, label=name,
                color=run_style(name)["color"])
    ax.set_xlabel("creepage [%]")
    ax.set_ylabel("creep force per wheel [N]")
    ax.set_title("Fig. 14: creepage - creep force in the low-adhesion phase (mu0 = 0.06)")
    ax.grid(True, lw=0.3)
    ax.legend(markerscale=5)
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    pyplot().close(fig)
    return path


def controller_figure(frame: pd.DataFrame, path: Path, zoom: tuple[float, float]) -> Path:
    """Why the controller acts at a slip: the torque command and its limit with the reason,
    the creepage (true, estimated, the target), the friction estimate with its standard
    deviation, over the zoom."""
    plt = pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(10, 9), sharex=True, constrained_layout=True)
    near = (frame["time"] >= zoom[0]) & (frame["time"] <= zoom[1])
    f = frame[near]
    t = 1000 * (f["time"] - zoom[0])
    axes[0].plot(t, f["motor.T_e"], label="T_e (motor)")
    axes[0].plot(t, f["controller.T_e_ref"], label="T_e_ref (command)")
    axes[0].plot(t, f["controller.T_e_limit"], ls="--", label="T_e_limit")
    reason = axes[0].twinx()
    reason.step(t, f["controller.limit_reason"], where="post", color="grey", lw=0.8)
    reason.set_yticks([0, 1, 2, 3], ["none", "drive", "adhesion", "creepage"])
    reason.set_ylim(-0.5, 6)
    axes[0].set_ylabel("torque [N.m]")
    axes[0].set_title("torque, its limit and what limits it (grey, right axis)")
    axes[1].plot(t, 100 * f["rig.creepage"], label="true")
    axes[1].plot(t, 100 * f["controller.creepage_est"], ls="--", label="estimated")
    axes[1].plot(t, -100 * f["controller.creepage_opt"], ls=":", label="target (driving)")
    axes[1].fill_between(t, -100 * f["controller.creepage_opt"], 100 * f["controller.creepage_opt"],
                         color="grey", alpha=0.1)
    axes[1].set_ylabel("creepage [%]")
    axes[1].set_title("creepage; shaded where the estimate counts as adhesion, slip_detected outside")
    axes[2].plot(t, f["rig.mu0"], label="true mu0")
    axes[2].plot(t, f["controller.mu0_est"], label="estimated mu0")
    axes[2].fill_between(t, f["controller.mu0_est"] - f["controller.mu0_std"],
                         f["controller.mu0_est"] + f["controller.mu0_std"], alpha=0.2, label="+- one std")
    axes[2].set_ylabel("friction coefficient [1]")
    axes[2].set_xlabel(f"time after {zoom[0]:g} s [ms]")
    axes[2].set_title("friction estimate and its confidence")
    for ax in axes:
        ax.grid(True, lw=0.3)
        ax.legend(loc="best", fontsize=8)
    fig.suptitle(f"The robust controller at the speed step at {zoom[0]:g} s (mu0 = 0.06): why it acts")
    return _save(fig, path)


SOURCES = ("results/paper-without-controller.csv", "results/paper-with-controller.csv")


def write(without: pd.DataFrame, with_control: pd.DataFrame, out_dir: Path,
          published: pd.DataFrame | None = None, sources: tuple[str, str] = SOURCES) -> Path:
    """All figures and report.md in ``out_dir``; returns the report's path. ``published``:
    the run with the paper's own algorithm (method 0), if there is one; ``sources``: the two
    runs' CSVs, as the report names them."""
    out_dir = Path(out_dir)
    low_steps = [s for s in metrics.command_steps(without)
                 if (metrics.phase_of(without, s) or (0, 0, 1))[2] == 0.06]
    zoom = (low_steps[0], low_steps[0] + 0.012) if low_steps else (2.5, 2.512)
    frames = {"without re-adhesion control": without}
    if published is not None:
        frames["the paper's controller"] = published
    frames["robust controller"] = with_control
    figures = [figure_2(out_dir / "fig02-creep-curves.png")]
    for spec in ESTIMATES:
        figures.append(estimate_figure(without, spec, out_dir / f"fig{spec[0]:02d}-estimate-{spec[1].split('.')[1]}.png",
                                       zoom))
    for spec in COMPARISONS:
        figures.append(comparison_zoom(frames, spec, out_dir / f"fig{spec[0]}-zoom-{spec[1].split('.')[1]}.png",
                                       zoom))
    figures.append(creepage_force_plane(frames, out_dir / "fig14-low-phase-plane.png"))
    if "controller.limit_reason" in with_control:
        figures.append(controller_figure(with_control, out_dir / "fig15-robust-controller.png",
                                         (zoom[0], zoom[0] + 0.006)))
    report = out_dir / "report.md"
    report.write_text(_markdown(without, with_control, figures, out_dir, published, sources))
    return report


def _markdown(without, with_control, figures, out_dir, published=None, sources=SOURCES) -> str:
    e = metrics.estimation_errors(without)
    lines = ["# Zhao & Liang reproduced: headline numbers", "",
             f"Computed from `{sources[0]}` and `{sources[1]}` "
             "by `cosim.analysis.metrics` (see docs/paper-results.md for what each number means and why).", "",
             "## Estimation (section 3; run without re-adhesion control)", "",
             "| quantity | RMS error outside the 20 ms after each speed step | scale |", "|---|---|---|",
             f"| electric torque | {e.torque_rms:.3g} N.m ({100 * e.torque_rms_share:.3g} % of peak) | peak {e.torque_peak:.0f} N.m |",
             f"| creepage | {e.creepage_rms:.3g} | |",
             f"| creep force | {e.creep_force_rms:.3g} N | |", "",
             "Traction coefficient at the end of each large-creepage episode (|creepage| > 1 %):", "",
             "| end of episode [s] | mu0 | true mu | estimated mu | error |", "|---|---|---|---|---|"]
    for t, mu0, mu, est in metrics.mu_at_episode_ends(without):
        lines.append(f"| {t:.4f} | {mu0:g} | {mu:.4f} | {est:.4f} | {100 * (est - mu) / mu:+.1f} % |")
    runs = {"without control": without}
    if published is not None:
        runs["paper's controller"] = published
    runs["robust controller"] = with_control
    lines += ["", "## Re-adhesion control (section 4)", "",
              "| friction phase | " + " | ".join(f"peak creepage, {name}" for name in runs) + " |",
              "|---|" + "---|" * len(runs)]
    peaks = [metrics.peak_creepage(frame) for frame in runs.values()]
    for row in zip(*peaks):
        lines.append(f"| mu0 = {row[0][0]:g} | " + " | ".join(f"{100 * peak:.2f} %" for _, peak in row) + " |")
    lines += ["", "Roller response to the speed steps in the low phase (mu0 = 0.06), t90 and mean used adhesion:",
              "", "| step at [s] | physical bound | " + " | ".join(runs) + " |", "|---|---|" + "---|" * len(runs)]
    for s in metrics.command_steps(without):
        phase = metrics.phase_of(without, s)
        if phase is None or phase[2] != 0.06:
            continue
        bound = metrics.fastest_roller_t90(math.pi, 0.06, RigParams())
        cells = [metrics.roller_step_response(frame, s) for frame in runs.values()]
        lines.append(f"| {s:g} | {1000 * bound:.2f} ms | " + " | ".join(
            f"{1000 * r.t90:.2f} ms, {r.mean_adhesion:.4f}" for r in cells) + " |")
    lines += ["", "The bound: the roller accelerates at most at 2 R_roller mu0 F_N / J_roller; "
              "the uncontrolled drive already reaches it (docs/paper-results.md).", "",
              "## Robustness", "",
              "The robust controller across noise, model error, other couplings, rates and friction "
              "schedules: `cosim sweep scenarios/robustness.yaml --workers 2` writes its scorecard to "
              "`results/robustness/scorecard.md` (docs/robustness.md; the latest in docs/paper-results.md).",
              "", "## Figures", ""]
    for f in figures:
        rel = Path(f).relative_to(out_dir)
        lines.append(f"![{rel.stem}]({rel})")
    return "\n".join(lines) + "\n"
