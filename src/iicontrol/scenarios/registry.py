"""Scenario registry: the shipped TOML files, variants, overrides and runners.

A scenario file (SPEC 6.13) holds a base configuration and ``[variants.<name>]``
tables of dotted-key overrides. Resolution order: file → variant → ``--set``.
``[scenario] runner`` names the function that runs it (default ``variants``:
each variant simulated, saved, and compared in figures); other runners
(bisection for ``A*``, stability maps, tables) register with :func:`register_runner`.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from ..errors import ConfigError, UnknownNameError
from ..quadrotor.config import CONTROLLER_NAMES, apply_overrides, validate_quadrotor

_DATA = "data"


def _data_dir():
    return resources.files("iicontrol.scenarios").joinpath(_DATA)


def scenario_names() -> list[str]:
    """Names of every shipped scenario, sorted."""
    return sorted(p.name[:-5] for p in _data_dir().iterdir() if p.name.endswith(".toml"))


@dataclass
class Scenario:
    """A loaded scenario file.

    Attributes:
        name: Scenario name.
        base: Configuration without the variants table.
        variants: Variant name -> dotted overrides.
        path: Where it was loaded from (for messages).

    """

    name: str
    base: dict[str, Any]
    variants: dict[str, dict[str, Any]]
    path: str

    @property
    def meta(self) -> dict[str, Any]:
        """The ``[scenario]`` table."""
        return self.base.get("scenario", {})

    @property
    def plant(self) -> str:
        """``quadrotor`` or ``drilling``."""
        return self.meta.get("plant", "quadrotor")

    @property
    def runner(self) -> str:
        """Name of the runner function."""
        return self.meta.get("runner", "variants")

    def variant_names(self) -> list[str]:
        """Variant names in file order (a file without variants has one, named after its controller)."""
        if self.variants:
            return list(self.variants)
        return [self.base.get("inner", {}).get("controller", "ii")]

    def resolve(self, variant: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
        """Plain configuration of one variant with user overrides applied (not yet validated)."""
        if self.variants and variant not in self.variants:
            raise UnknownNameError(
                f"--variant: unknown variant {variant!r} of {self.name}; allowed: {', '.join(self.variants)}"
            )
        data = apply_overrides(self.base, self.variants.get(variant, {}))
        data = apply_overrides(data, overrides or {})
        data.setdefault("scenario", {})["name"] = self.name
        return data

    def validate(self, variant: str, overrides: dict[str, Any] | None = None):
        """Resolve and validate the configuration of one variant (quadrotor or drilling model)."""
        data = self.resolve(variant, overrides)
        try:
            if self.plant == "drilling":
                from ..drilling.config import validate_config

                return validate_config(data)
            return validate_quadrotor(data)
        except ConfigError as exc:
            raise ConfigError(f"{self.name}/{variant}: {exc}") from None

    def with_controller_variant(self, controller: str) -> Scenario:
        """Scenario whose only variant runs ``controller`` (the ``--controller`` alias)."""
        if controller in self.variants:
            return Scenario(self.name, self.base, {controller: self.variants[controller]}, self.path)
        if self.plant == "quadrotor" and controller not in CONTROLLER_NAMES:
            raise UnknownNameError(
                f"--controller: unknown controller {controller!r}; allowed: {', '.join(CONTROLLER_NAMES)}"
            )
        return Scenario(self.name, self.base, {controller: {"inner.controller": controller}}, self.path)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name, or a TOML file by path."""
    text_path = str(name_or_path)
    path = Path(text_path)
    if text_path.endswith(".toml") and path.exists():
        raw_bytes = path.read_bytes()
        name = path.stem
    else:
        res = _data_dir().joinpath(f"{text_path}.toml")
        if not res.is_file():
            raise UnknownNameError(
                f"unknown scenario {text_path!r}; allowed: {', '.join(scenario_names())} (or a path to a .toml file)"
            )
        raw_bytes = res.read_bytes()
        name = text_path
    try:
        raw = tomllib.loads(raw_bytes.decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{text_path}: invalid TOML: {exc}") from None
    variants = raw.pop("variants", {})
    if not isinstance(variants, dict) or any(not isinstance(v, dict) for v in variants.values()):
        raise ConfigError(f"{text_path}: [variants.<name>] must be tables of dotted-key overrides")
    name = raw.get("scenario", {}).get("name", name)
    return Scenario(
        name=name, base=raw, variants={k: _flatten(v) for k, v in variants.items()}, path=text_path
    )


def _flatten(table: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten nested override tables into dotted keys (``a.b = 1`` may be parsed as nested)."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, dict) and value:
            out.update(_flatten(value, dotted + "."))
        else:
            out[dotted] = value
    return out


def list_scenarios() -> list[dict[str, str]]:
    """Name, thesis section, description and variants of every shipped scenario."""
    rows = []
    for name in scenario_names():
        scn = load_scenario(name)
        rows.append(
            {
                "name": name,
                "thesis": str(scn.meta.get("thesis", "")),
                "description": str(scn.meta.get("description", "")),
                "variants": ", ".join(scn.variant_names()),
            }
        )
    return rows


# --------------------------------------------------------------------------- runners
@dataclass
class RunRequest:
    """Everything a runner needs.

    Attributes:
        scenario: The loaded scenario (possibly narrowed to one variant).
        variants: Variant names to run.
        overrides: User ``--set`` overrides (dotted key -> value).
        out: Directory to write (None: do not write).
        fmt: Time-series format.
        progress: Show progress bars.
        options: Runner-specific options.

    """

    scenario: Scenario
    variants: list[str]
    overrides: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None
    fmt: str = "parquet"
    progress: bool = False
    options: dict[str, Any] = field(default_factory=dict)


RUNNERS: dict[str, Callable[[RunRequest], Any]] = {}
#: Modules of this package that register runners when imported (each optional).
RUNNER_MODULES = (
    "runners",
    "runners_robustness",
    "runners_observers",
    "runners_adaptive",
    "runners_drilling",
)


def register_runner(name: str) -> Callable[[Callable[[RunRequest], Any]], Callable[[RunRequest], Any]]:
    """Register a scenario runner under ``name`` (decorator)."""

    def deco(fn: Callable[[RunRequest], Any]) -> Callable[[RunRequest], Any]:
        RUNNERS[name] = fn
        return fn

    return deco


def get_runner(name: str) -> Callable[[RunRequest], Any]:
    """Look up a runner (importing the modules that define the built-in ones)."""
    import importlib
    import importlib.util

    for module in RUNNER_MODULES:
        full = f"{__package__}.{module}"
        if importlib.util.find_spec(full) is not None:
            importlib.import_module(full)  # registers its runners
    try:
        return RUNNERS[name]
    except KeyError:
        raise ConfigError(
            f"scenario.runner: unknown runner {name!r}; allowed: {', '.join(sorted(RUNNERS))}"
        ) from None
