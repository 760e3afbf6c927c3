"""Co-simulation tool for re-adhesion control of a railway wheelset roller rig."""

__version__ = "0.1.0"
