"""Exception types of iicontrol.

Every error raised for bad input names the offending field and the allowed
values, so that the command line can print it as one line and exit with code 2.
"""

from __future__ import annotations


class IIControlError(Exception):
    """Base class of every iicontrol error."""


class ConfigError(IIControlError, ValueError):
    """A configuration value, CLI argument or API argument is invalid.

    Args:
        message: One line that names the field and the allowed range.

    """


class UnknownNameError(ConfigError, KeyError):
    """An unknown scenario, variant, controller or configuration key."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class SimulationError(IIControlError, RuntimeError):
    """The simulator was asked to do something it cannot do (not divergence)."""
