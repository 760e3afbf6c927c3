"""Physics of the Zhao & Liang wheelset roller rig, shared by every FMU and by ``cosim``.

Plain functions and frozen parameter dataclasses; no FMI, no fmpy, no pythonfmu.
Modules: ``parameters`` (the parameter set), ``clarke`` (phase transforms),
``machine`` (induction machine, eq. 2-4 to 2-7), ``foc`` (indirect field-oriented
control), ``speed_control`` (speed PI), ``polach`` (creep force, eq. 2-8 to 2-12),
``mechanics`` (wheelset-roller mechanics, eq. 2-1 to 2-3).
"""

#: The one version of the distribution: pyproject.toml reads it, cosim re-exports it, the FMUs carry it
__version__ = "0.1.0"
