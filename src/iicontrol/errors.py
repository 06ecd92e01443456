"""Exception types of iicontrol (docs/errors.md).

Every error raised for bad input is one line that names the offending field (or argument,
or file), the value given and what is allowed, with a "did you mean" for a near miss of a
name (:func:`did_you_mean`). The command line prints it as ``error: <message>`` and exits
with code 2; the Python API raises it. The hierarchy::

    IIControlError
    ├── ConfigError (also a ValueError)      bad configuration value, CLI option or API argument
    │   ├── UnknownNameError (also KeyError)  unknown scenario, variant, controller or key
    │   ├── InputFileError                    a file read back is unreadable, corrupt or of the wrong shape
    │   └── OutputError                       an output folder cannot be written (disk full, I/O error)
    └── SimulationError (also RuntimeError)  the simulator cannot do what was asked (not divergence)

A diverging simulation is not an error: it is a result whose status says so.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class IIControlError(Exception):
    """Base class of every iicontrol error; catch it to handle any of them."""


class ConfigError(IIControlError, ValueError):
    """A configuration value, CLI argument or API argument is invalid.

    Raised before anything runs or is written. The message is one line naming the field
    (``plant.m``), the argument (``overrides``) or the option (``--set``), the value given and
    what is allowed: ``ConfigError(message)``.
    """


class UnknownNameError(ConfigError, KeyError):
    """An unknown scenario, variant, controller, runner, configuration key or settings key.

    The message lists the allowed names, or suggests the closest one ("did you mean").
    Also a :class:`KeyError`, so ``except KeyError`` catches it.
    """

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class InputFileError(ConfigError):
    """A file that iicontrol reads back (``metrics.json``, ``summary.json``, ``sweep.json``, a table) is unusable.

    The file is unreadable, truncated, not UTF-8, not valid JSON or Parquet, or of the wrong
    shape; the message names the file and what is wrong with it.
    """


class OutputError(ConfigError):
    """An output folder cannot be written (out of disk space, an I/O error, a file in the way).

    Nothing half-written is left behind and an earlier run in the folder is kept as it was; the
    message names the folder, the file and the system's reason (docs/run-directories.md).
    """


class SimulationError(IIControlError, RuntimeError):
    """The simulator was asked to do something it cannot do (not divergence, which is a result)."""


def did_you_mean(name: object, choices: Iterable[str], prefix: str = "") -> str:
    """Return `` (did you mean 'x'?)`` for the closest of ``choices`` to ``name``, or ``""`` when none is close.

    Args:
        name: The name given (converted with ``str``).
        choices: The allowed names.
        prefix: Written before the suggestion (``"plant."`` suggests ``'plant.m'``).

    Examples:
        >>> did_you_mean("ch5-nominl", ["ch5-nominal", "ch5-offset"])
        " (did you mean 'ch5-nominal'?)"

    """
    matches = difflib.get_close_matches(str(name), list(choices), n=1, cutoff=0.6)
    return f" (did you mean {prefix + matches[0]!r}?)" if matches else ""
