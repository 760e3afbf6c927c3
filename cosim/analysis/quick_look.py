"""A quick-look figure of a closed-loop result table in role names (``cosim reference``)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from cosim.analysis.metrics import friction_phases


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
