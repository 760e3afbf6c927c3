"""Key figures and a quick-look figure of a closed-loop result table."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from cosim.analysis.metrics import friction_phases, in_phase


#: The columns ``key_figures`` reads.
KEY_COLUMNS = ("time", "rig.mu0", "rig.creepage", "rig.creep_force", "motor.T_e")


CHUNK_ROWS = 100_000  # rows read at a time: memory does not grow with the run's length


def key_figures_of_file(csv: Path) -> list[str]:
    """``key_figures`` of a result CSV, reading only its key columns, in chunks; [] if it
    lacks one."""
    header = pd.read_csv(csv, nrows=0).columns
    if not set(KEY_COLUMNS) <= set(header):
        return []
    phases: list[list[float]] = []
    for chunk in pd.read_csv(csv, usecols=list(KEY_COLUMNS), chunksize=CHUNK_ROWS):
        for phase in phase_peaks(chunk):
            if phases and phases[-1][2] == phase[2]:  # a phase that a chunk boundary split
                last = phases[-1]
                last[1] = phase[1]
                last[3:] = [max(a, b) for a, b in zip(last[3:], phase[3:])]
            else:
                phases.append(phase)
    return [_line(*phase) for phase in phases]


def phase_peaks(frame: pd.DataFrame) -> list[list[float]]:
    """[t_start, t_end, mu0, peak |creepage|, peak |creep force|, peak |T_e|] per friction phase."""
    peaks = []
    for phase in friction_phases(frame):
        part = in_phase(frame, phase)
        peaks.append([*phase, float(part["rig.creepage"].abs().max()),
                      float(part["rig.creep_force"].abs().max()), float(part["motor.T_e"].abs().max())])
    return peaks


def key_figures(frame: pd.DataFrame) -> list[str]:
    """One line per friction phase: peak |creepage|, peak creep force, peak |T_e|."""
    return [_line(*phase) for phase in phase_peaks(frame)]


def _line(t0: float, t1: float, mu0: float, creepage: float, force: float, torque: float) -> str:
    return (f"mu0 = {mu0:.3g} ({t0:.3g}-{t1:.3g} s): peak |creepage| {100 * creepage:.2f} %, "
            f"peak creep force {force:.0f} N, peak |T_e| {torque:.0f} N.m")


def quick_look(frame: pd.DataFrame, path: Path, title: str) -> Path:
    """Speeds, creepage, creep force and torque against time, friction changes marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = frame["time"]
    fig, axes = plt.subplots(4, 1, sharex=True, figsize=(9, 10), constrained_layout=True)
    axes[0].plot(t, frame["rig.omega_motor"], label="motor")
    axes[0].plot(t, frame["controller.omega_ref"], "k--", lw=0.8, label="command")
    axes[0].set_ylabel("motor speed [rad/s]")
    ax_roller = axes[0].twinx()
    ax_roller.plot(t, frame["rig.omega_roller"], color="tab:green", lw=0.8, label="roller")
    ax_roller.set_ylabel("roller speed [rad/s]", color="tab:green")
    axes[0].legend(loc="upper left")
    axes[1].plot(t, 100 * frame["rig.creepage"])
    axes[1].set_ylabel("creepage [%]")
    axes[2].plot(t, frame["rig.creep_force"])
    axes[2].set_ylabel("creep force per wheel [N]")
    axes[3].plot(t, frame["motor.T_e"], label="T_e")
    axes[3].plot(t, frame["controller.T_e_ref"], lw=0.8, label="T_e*")
    axes[3].set_ylabel("torque [N.m]")
    axes[3].set_xlabel("time [s]")
    axes[3].legend(loc="upper right")
    for t0, _, mu0 in friction_phases(frame)[1:]:
        for ax in axes:
            ax.axvline(t0, color="grey", lw=0.8, ls=":")
        axes[1].annotate(f"mu0 = {mu0:g}", (t0, 0), xytext=(3, 3), textcoords="offset points",
                         fontsize=8, color="grey")
    fig.suptitle(title)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
