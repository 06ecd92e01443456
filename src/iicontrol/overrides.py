"""Dotted-key configuration overrides and validation messages, shared by both plants' configurations.

A configuration is plain TOML data (nested dicts). Every key is addressed by its dotted path
(``inner.mu``, ``uncertainty.k_r.amplitude``); ``--set``, ``--grid`` and a scenario's
``[variants.<name>]`` tables are dotted-key overrides applied in that order by
:func:`apply_overrides`. Values given on the command line are TOML literals
(:func:`parse_value`). :func:`format_validation_error` turns a pydantic error into one line
per problem, each naming the dotted field.
"""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from .errors import ConfigError

if TYPE_CHECKING:
    from pydantic import ValidationError


def format_validation_error(exc: ValidationError, prefix: str = "") -> str:
    """One line per problem, joined by ``; ``: ``dotted.field: message (got value)``.

    Args:
        exc: The pydantic error.
        prefix: Prepended to every field path (``"uncertain."`` for a section validated on its own).

    """
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"] if p != "__root__")
        where = f"{prefix}{loc}" if loc else prefix.rstrip(".") or "config"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = "unknown key"
        got = err.get("input")
        shown = (
            ""
            if err["type"] in ("extra_forbidden", "missing") or isinstance(got, dict)
            else f" (got {got!r})"
        )
        lines.append(f"{where}: {msg}{shown}")
    return "; ".join(lines)


def parse_value(text: str) -> Any:
    """Parse a ``--set`` value as a TOML literal; bare words are strings."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_assignment(item: str) -> tuple[str, Any]:
    """Split ``dotted.key=value`` and parse the value (ConfigError if malformed)."""
    if "=" not in item:
        raise ConfigError(f"--set: expected dotted.key=value, got {item!r}")
    key, _, value = item.partition("=")
    key = key.strip()
    if not key or any(not part for part in key.split(".")):
        raise ConfigError(f"--set: malformed key {key!r}")
    return key, parse_value(value.strip())


def apply_overrides(data: Mapping[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Return a deep copy of ``data`` with dotted-path overrides applied, in order.

    Missing tables on the path are created. Unknown paths are not rejected here; validation
    rejects them with the field name.

    Raises:
        ConfigError: When a path goes through a value that is not a table.

    """
    out = copy.deepcopy(dict(data))
    for key, value in overrides.items():
        parts = key.split(".")
        node = out
        for part in parts[:-1]:
            nxt = node.get(part)
            if nxt is None:
                nxt = {}
                node[part] = nxt
            elif not isinstance(nxt, dict):
                raise ConfigError(f"{key}: {part!r} is a value, not a section")
            node = nxt
        node[parts[-1]] = value
    return out


def flatten_tables(table: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten nested tables into dotted keys (TOML may parse ``a.b = 1`` in an override table as nested).

    Empty tables are kept as values (``{"a": {}}`` -> ``{"a": {}}``).
    """
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, dict) and value:
            out.update(flatten_tables(value, dotted + "."))
        else:
            out[dotted] = value
    return out
