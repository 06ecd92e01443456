"""The search space of a tuning: ``--param`` syntax, bounds, and the map between gains and the unit cube.

Syntax (one ``--param`` per tuned value)::

    key=low:high          linear range, low < high
    key=low:high:log      logarithmic range, 0 < low < high (searched uniformly in log10)
    key=decade            one decade either side of the scenario's value, log scale

``key`` is a dotted configuration path (``inner.mu``, ``observer.lambda``); an element of a
list-valued key is addressed by index (``observer.poles[1]``). A per-axis gain given as one
number (``inner.mu = 8``) is tuned as one number for the three axes. Keys starting with
``controller.`` are the attributes of a user's Python controller (:mod:`iicontrol.quadrotor.python_loop`)
and are passed to its factory, not to the configuration.

The optimisers search the unit cube ``[0, 1]^N``; :meth:`SearchSpace.values` maps a point to
gains and :meth:`SearchSpace.unit` maps gains back.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ConfigError
from ...overrides import finite_number

PYTHON_PREFIX = "controller."
_INDEXED = re.compile(r"^(?P<key>[A-Za-z_][\w.]*?)\[(?P<index>\d+)\]$")


@dataclass(frozen=True)
class TunedParam:
    """One tuned value.

    Attributes:
        key: Dotted configuration key (without the index), or ``controller.<attribute>``.
        low: Lower bound.
        high: Upper bound.
        log: Searched uniformly in log10 (both bounds positive).
        index: Element of a list-valued key, or None.
        decade: Bounds still to be set to one decade either side of the scenario's value.

    """

    key: str
    low: float = math.nan
    high: float = math.nan
    log: bool = False
    index: int | None = None
    decade: bool = False

    @property
    def name(self) -> str:
        """The key as written (``observer.poles[1]``)."""
        return self.key if self.index is None else f"{self.key}[{self.index}]"

    @property
    def python(self) -> bool:
        """An attribute of a user's Python controller."""
        return self.key.startswith(PYTHON_PREFIX)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (for ``tune.json``)."""
        return {"key": self.name, "low": self.low, "high": self.high, "log": self.log}



def parse_param(text: str) -> TunedParam:
    """Parse one ``--param`` option (syntax in the module docstring).

    Raises:
        ConfigError: Naming the option, the value and the expected syntax.

    """
    if "=" not in text:
        raise ConfigError(f"--param: expected key=low:high[:log] or key=decade (got {text!r})")
    raw_key, _, spec = (s.strip() for s in text.partition("="))
    index = None
    match = _INDEXED.match(raw_key)
    key = raw_key
    if match:
        key, index = match["key"], int(match["index"])
    if not key or any(not p for p in key.split(".")) or "[" in key:
        raise ConfigError(f"--param {text}: malformed key {raw_key!r} (a dotted key, optionally key[i])")
    if spec == "decade":
        return TunedParam(key, index=index, log=True, decade=True)
    parts = spec.split(":")
    if len(parts) not in (2, 3) or (len(parts) == 3 and parts[2].strip() != "log"):
        raise ConfigError(f"--param {text}: expected key=low:high, key=low:high:log or key=decade")
    low, high = finite_number(parts[0], "low", f"--param {text}"), finite_number(parts[1], "high", f"--param {text}")
    log = len(parts) == 3
    if not low < high:
        raise ConfigError(f"--param {text}: low must be smaller than high (got {low:g} >= {high:g})")
    if log and low <= 0:
        raise ConfigError(f"--param {text}: a log range needs low > 0 (got {low:g})")
    return TunedParam(key, low, high, log, index)


def lookup(data: Mapping[str, Any], param: TunedParam) -> Any:
    """Return the value of ``param`` in resolved configuration data (nested tables), or None if absent."""
    node: Any = data
    for part in param.key.split("."):
        if not isinstance(node, Mapping) or part not in node:
            return None
        node = node[part]
    if param.index is not None:
        if not isinstance(node, (list, tuple)) or param.index >= len(node):
            return None
        node = node[param.index]
    return node


def scalar_value(value: Any, name: str) -> float:
    """Return a tunable number: a float, or a per-axis list whose entries are all equal.

    Raises:
        ConfigError: For a value that is not one number.

    """
    if isinstance(value, (list, tuple)) and value and all(v == value[0] for v in value):
        value = value[0]
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(
            f"--param {name}: the scenario's value {value!r} is not one number "
            "(tune one element with key[i], or give equal per-axis values)"
        )
    return float(value)


@dataclass(frozen=True)
class SearchSpace:
    """The tuned values, their bounds and their defaults (the scenario's values).

    Attributes:
        params: The tuned values, in order.
        defaults: The scenario's value of each (None for a Python controller's attribute without one).

    """

    params: tuple[TunedParam, ...]
    defaults: tuple[float | None, ...]

    @property
    def names(self) -> list[str]:
        """Keys as written."""
        return [p.name for p in self.params]

    @property
    def dim(self) -> int:
        """Number of tuned values."""
        return len(self.params)

    def values(self, unit: np.ndarray) -> np.ndarray:
        """Gains of unit-cube points, shape (S, N) -> (S, N)."""
        u = np.clip(np.atleast_2d(np.asarray(unit, dtype=float)), 0.0, 1.0)
        out = np.empty_like(u)
        for j, p in enumerate(self.params):
            if p.log:
                out[:, j] = 10.0 ** (math.log10(p.low) + u[:, j] * (math.log10(p.high) - math.log10(p.low)))
            else:
                out[:, j] = p.low + u[:, j] * (p.high - p.low)
        return out

    def unit(self, values: Sequence[float]) -> np.ndarray:
        """Unit-cube coordinates of one set of gains, shape (N,) (outside the bounds: beyond [0, 1])."""
        out = np.empty(self.dim)
        for j, (p, v) in enumerate(zip(self.params, values, strict=True)):
            if p.log:
                out[j] = (math.log10(v) - math.log10(p.low)) / (math.log10(p.high) - math.log10(p.low))
            else:
                out[j] = (v - p.low) / (p.high - p.low)
        return out

    def default_unit(self) -> np.ndarray | None:
        """Unit-cube point of the defaults, or None when a default is missing or outside the bounds."""
        if any(d is None for d in self.defaults):
            return None
        u = self.unit([float(d) for d in self.defaults])  # type: ignore[arg-type]
        return u if bool(np.all((u >= -1e-12) & (u <= 1 + 1e-12))) else None

    def overrides(self, values: Sequence[float], data: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, float]]:
        """Split one set of gains into configuration overrides and Python-controller attributes.

        Args:
            values: One gain per tuned value.
            data: Resolved configuration data (for the other elements of an indexed list).

        Returns:
            ``(overrides, attributes)``: dotted key -> value, and attribute -> value.

        """
        overrides: dict[str, Any] = {}
        attributes: dict[str, float] = {}
        for p, v in zip(self.params, values, strict=True):
            v = float(v)
            if p.python:
                attributes[p.key[len(PYTHON_PREFIX) :]] = v
            elif p.index is None:
                overrides[p.key] = v
            else:
                base = overrides.get(p.key)
                if base is None:
                    base = list(lookup(data, TunedParam(p.key)) or [])
                base[p.index] = v
                overrides[p.key] = base
        return overrides, attributes


def build_space(
    params: Sequence[str | TunedParam], data: Mapping[str, Any], defaults: Mapping[str, float]
) -> SearchSpace:
    """Resolve the ``--param`` options against a scenario's resolved data.

    Args:
        params: ``--param`` strings or :class:`TunedParam` objects.
        data: Resolved (validated and dumped) configuration of the tuned variant.
        defaults: Defaults of Python-controller attributes (``controller.<name>`` -> value).

    Raises:
        ConfigError: For no parameter, a repeated one, an unknown key, or a ``decade`` range without a
            positive default.

    """
    parsed = [p if isinstance(p, TunedParam) else parse_param(p) for p in params]
    if not parsed:
        raise ConfigError("--param: give at least one key=low:high[:log] to tune")
    names = [p.name for p in parsed]
    dup = next((n for n in names if names.count(n) > 1), None)
    if dup:
        raise ConfigError(f"--param {dup}: given twice")
    resolved: list[TunedParam] = []
    values: list[float | None] = []
    for p in parsed:
        if p.python:
            default = defaults.get(p.key)
            default = None if default is None else float(default)
        else:
            raw = lookup(data, p)
            if raw is None:
                raise ConfigError(f"--param {p.name}: no such key in the scenario's configuration")
            default = scalar_value(raw, p.name)
        if p.decade:
            if default is None or default <= 0:
                raise ConfigError(f"--param {p.name}=decade: needs a positive scenario value (got {default!r})")
            p = TunedParam(p.key, default / 10.0, default * 10.0, True, p.index)
        resolved.append(p)
        values.append(default)
    return SearchSpace(tuple(resolved), tuple(values))
