"""Dotted-key configuration overrides and validation messages, shared by both plants' configurations.

A configuration is plain TOML data (nested dicts). Every key is addressed by its dotted path
(``inner.mu``, ``uncertainty.k_r.amplitude``); ``--set``, ``--grid`` and a scenario's
``[variants.<name>]`` tables are dotted-key overrides applied in that order by
:func:`apply_overrides` (:func:`check_overrides` checks what an API caller passed). Values
given on the command line are TOML literals (:func:`parse_value`).
:func:`format_validation_error` turns a pydantic error into one line per problem, each naming
the dotted field; an unknown key names the keys allowed in its table and the closest one.
"""

from __future__ import annotations

import copy
import math
import re
import tomllib
import types
import typing
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from .errors import ConfigError, did_you_mean

if TYPE_CHECKING:
    from pydantic import BaseModel, ValidationError


def format_validation_error(exc: ValidationError, prefix: str = "", model: type[BaseModel] | None = None) -> str:
    """One line per problem, joined by ``; ``: ``dotted.field: message (got value)``.

    Args:
        exc: The pydantic error.
        prefix: Prepended to every field path (``"uncertain."`` for a section validated on its own).
        model: The model that raised ``exc``; with it, an unknown key lists the keys allowed in its
            table and suggests the closest one (a word outside a fixed set, ``sim.integrator = "rk5"``,
            gets the closest allowed word in any case).

    """
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"] if p != "__root__")
        where = f"{prefix}{loc}" if loc else prefix.rstrip(".") or "config"
        msg = err["msg"].removeprefix("Value error, ")
        if err["type"] == "extra_forbidden":
            msg = "unknown key" + (unknown_key_hint(model, err["loc"], prefix) if model is not None else "")
        got = err.get("input")
        shown = (
            ""
            if err["type"] in ("extra_forbidden", "missing") or isinstance(got, dict)
            else f" (got {got!r})"
        )
        ctx = err.get("ctx", {})
        if err["type"] == "literal_error" and isinstance(got, str):  # a near miss of an allowed word
            shown += did_you_mean(got, re.findall(r"'([^']*)'", str(ctx.get("expected", ""))))
        elif err["type"] == "union_tag_invalid":  # the drilling [inner] controller
            shown = did_you_mean(ctx.get("tag", ""), re.findall(r"'([^']*)'", str(ctx.get("expected_tags", ""))))
        lines.append(f"{where}: {msg}{shown}")
    return "; ".join(lines)


def unknown_key_hint(model: type[BaseModel], loc: tuple[str | int, ...], prefix: str = "") -> str:
    """Return `` (allowed keys of [table]: a, b) (did you mean 'table.a'?)`` for the unknown key at ``loc``.

    Args:
        model: The model validated.
        loc: Path of the unknown key in the data (pydantic's ``loc``: keys, union tags).
        prefix: Dotted path of ``model``'s data in the whole configuration (``"uncertain."``).

    """
    table, path = _table_at(model, [str(p) for p in loc[:-1]])
    if table is None:
        return ""
    keys = table_keys(table)
    dotted = (prefix + ".".join(path)).rstrip(".")
    where, base = (f"[{dotted}]", f"{dotted}.") if dotted else ("the configuration", "")
    return f" (allowed keys of {where}: {', '.join(keys)}){did_you_mean(loc[-1], keys, prefix=base)}"


def table_keys(model: type[BaseModel]) -> list[str]:
    """Keys a table validated by ``model`` accepts (aliases where a field has one), in declaration order."""
    return [field.alias or name for name, field in model.model_fields.items()]


def _table_at(model: type[BaseModel], parts: list[str]) -> tuple[type[BaseModel] | None, list[str]]:
    """Model of the table at ``parts`` below ``model`` and its dotted path (union tags left out)."""
    path: list[str] = []
    current: type[BaseModel] | None = model
    while parts and current is not None:
        part = parts.pop(0)
        fields = {field.alias or name: field for name, field in current.model_fields.items()}
        if part not in fields:
            return None, path
        path.append(part)
        current, consumed = _table_of(fields[part].annotation, parts)
        path.extend(parts[:consumed])
        del parts[:consumed]
    return current, path


def _table_of(annotation: Any, rest: list[str]) -> tuple[type[BaseModel] | None, int]:
    """Model validating a field of type ``annotation`` and how many of ``rest`` its path consumes.

    A ``dict[str, Model]`` consumes the key; a tagged union of models consumes nothing from the
    dotted path but pydantic's location holds the tag, which is skipped here.
    """
    from pydantic import BaseModel

    origin = typing.get_origin(annotation)
    if origin is typing.Annotated:
        return _table_of(typing.get_args(annotation)[0], rest)
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation, 0
    if origin is dict and rest:
        model, consumed = _table_of(typing.get_args(annotation)[1], rest[1:])
        return model, consumed + 1
    if origin in (typing.Union, types.UnionType):
        models = [a for a in typing.get_args(annotation) if isinstance(a, type) and issubclass(a, BaseModel)]
        if len(models) == 1:
            return models[0], 0
        for candidate in models:
            tags = [
                value
                for field in candidate.model_fields.values()
                if typing.get_origin(field.annotation) is typing.Literal
                for value in typing.get_args(field.annotation)
            ]
            if rest and rest[0] in tags:
                rest.pop(0)  # pydantic's location holds the union tag; the dotted path does not
                return candidate, 0
    return None, 0


def check_overrides(overrides: Any, argument: str = "overrides") -> dict[str, Any]:
    """Check that an API caller's overrides are a mapping of dotted string keys; return them as a dict.

    Args:
        overrides: What was passed (None: no overrides).
        argument: Name of the argument, for the message.

    Raises:
        ConfigError: Naming ``argument`` and what was given, for anything but a mapping whose keys
            are non-empty dotted strings (``{"inner.mu": 10.0}``).

    """
    if overrides is None:
        return {}
    if not isinstance(overrides, Mapping):
        raise ConfigError(
            f"{argument}: must be a mapping of dotted keys to values such as {{'inner.mu': 10.0}} "
            f"(got {type(overrides).__name__} {overrides!r:.80})"
        )
    for key in overrides:
        if not isinstance(key, str):
            raise ConfigError(
                f"{argument}: keys must be dotted strings such as 'inner.mu' (got {key!r} of type {type(key).__name__})"
            )
        if not key or any(not part.strip() for part in key.split(".")):
            raise ConfigError(f"{argument}: malformed key {key!r}; expected a dotted path such as 'inner.mu'")
    return dict(overrides)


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
        ConfigError: When ``overrides`` is not a mapping of dotted string keys
            (:func:`check_overrides`), or a path goes through a value that is not a table.

    """
    out = copy.deepcopy(dict(data))
    for key, value in check_overrides(overrides).items():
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


def finite_number(text: str, what: str, option: str) -> float:
    """Parse ``text`` as a finite float for the command-line option ``option`` (e.g. ``"--grid mu=1:2:3"``).

    Raises:
        ConfigError: Naming the option, the part ``what`` and the text when it is not a finite number.

    """
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"{option}: {what} must be a number (got {text!r})") from None
    if not math.isfinite(value):
        raise ConfigError(f"{option}: {what} must be finite (got {text!r})")
    return value
