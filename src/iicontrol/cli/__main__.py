"""``python -m iicontrol.cli``: the command line."""

from __future__ import annotations

from . import entry

entry()
