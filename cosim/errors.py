"""The tool's exception family: each error carries what the user must fix.

``InputError`` means bad input (exit code 2), ``RunError`` a run that failed
(exit code 1). ``traction_physics.parameters.ParameterError`` (a meaningless
physical parameter) counts as bad input.
"""
import sys


class CosimError(Exception):
    """Base of every error the tool reports to its user in one line."""

    exit_code = 1


class InputError(CosimError):
    """A file, key, option or value the user gave is wrong."""

    exit_code = 2


class RunError(CosimError):
    """A run started but could not complete."""

    exit_code = 1


def is_parameter_error(exc: Exception) -> bool:
    """A physics parameter refused (bad input). Only a process that imported the physics can
    raise one, so it is looked up, not imported (a run on native FMUs imports no physics)."""
    physics = sys.modules.get("traction_physics.parameters")
    return physics is not None and isinstance(exc, physics.ParameterError)


def install_hint(extra: str, requirement: str) -> str:
    """How to install an optional extra: the command for the source checkout the README installs
    from, and the package itself for any other install."""
    return (f"python -m pip install \".[{extra}]\" in the source checkout "
            f"(or python -m pip install \"{requirement}\")")
