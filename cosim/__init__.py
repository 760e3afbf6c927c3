"""Co-simulation tool for re-adhesion control of a railway wheelset roller rig."""

from traction_physics import __version__  # noqa: F401 (the distribution's one version, kept there)
