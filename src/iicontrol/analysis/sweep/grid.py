"""Grid axes of a sweep: ``--grid`` syntax and the Cartesian product of the axes.

Syntax (several ``--grid`` options form their Cartesian product)::

    key=start:stop:num        inclusive linear grid (numpy.linspace)
    key=start:stop:num:log    geometric grid, start > 0 and stop > 0 (numpy.geomspace)
    key=v1,v2,...             explicit values, each a TOML literal (bare words are strings)

``key`` is any dotted configuration path (``uncertainty.k_r.amplitude``, ``inner.mu``).
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ConfigError
from ...overrides import finite_number, parse_value

MAX_AXIS_POINTS = 200_000
"""Most points of one ``start:stop:num`` axis (checked before the values are allocated)."""


@dataclass(frozen=True)
class GridAxis:
    """One ``--grid`` axis: a dotted key and its values."""

    key: str
    values: tuple[Any, ...]


def _split_top_level(text: str) -> list[str]:
    """Split on commas outside brackets (so ``[0.5, 0, 0]`` stays one value)."""
    parts, depth, cur = [], 0, []
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    parts.append("".join(cur))
    return [p.strip() for p in parts]



def parse_grid(text: str) -> GridAxis:
    """Parse one ``--grid`` option (syntax in the module docstring).

    Raises:
        ConfigError: Naming the option and the expected syntax.

    """
    if "=" not in text:
        raise ConfigError(f"--grid: expected key=start:stop:num[:log] or key=v1,v2,... (got {text!r})")
    key, _, spec = text.partition("=")
    key, spec = key.strip(), spec.strip()
    if not key or any(not p for p in key.split(".")):
        raise ConfigError(f"--grid {text}: malformed key {key!r}")
    if not spec:
        raise ConfigError(f"--grid {text}: no values")
    if ":" in spec and not spec.startswith(("[", '"', "'")):
        parts = spec.split(":")
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3].strip() != "log"):
            raise ConfigError(f"--grid {text}: expected start:stop:num or start:stop:num:log")
        start = finite_number(parts[0], "start", f"--grid {text}")
        stop = finite_number(parts[1], "stop", f"--grid {text}")
        try:
            num = int(parts[2])
        except ValueError:
            raise ConfigError(f"--grid {text}: num must be an integer >= 1 (got {parts[2]!r})") from None
        if num < 1:
            raise ConfigError(f"--grid {text}: num must be an integer >= 1 (got {num})")
        if num > MAX_AXIS_POINTS:
            raise ConfigError(f"--grid {text}: num = {num} points; at most {MAX_AXIS_POINTS} on one axis")
        if len(parts) == 4:
            if start <= 0 or stop <= 0:
                raise ConfigError(f"--grid {text}: a log grid needs start > 0 and stop > 0")
            values = np.geomspace(start, stop, num)
        else:
            values = np.linspace(start, stop, num)
        return GridAxis(key, tuple(float(v) for v in values))
    return GridAxis(key, tuple(parse_value(v) for v in _split_top_level(spec)))


def grid_points(axes: Sequence[GridAxis]) -> list[dict[str, Any]]:
    """Cartesian product of the axes (first axis outermost), as dotted-key dicts."""
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise ConfigError(f"--grid: key {dup!r} is given twice")
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(a.values for a in axes))]



def needs_text(values: Sequence[Any]) -> bool:
    """Whether an axis's values go into the table as JSON text (lists, tables or mixed types)."""
    if all(isinstance(v, bool) for v in values) or all(isinstance(v, str) for v in values):
        return False
    return not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def column_value(value: Any, text: bool) -> Any:
    """Return a grid value as it goes into the table: JSON text when the axis needs it (:func:`needs_text`)."""
    return json.dumps(value) if text else value
