"""Scenario registry: the one loader of scenario files for both plants, their variants and overrides.

A scenario file holds a base configuration and ``[variants.<name>]`` tables of dotted-key
overrides. Resolution order: file → variant → ``--set`` (:func:`iicontrol.overrides.apply_overrides`).
``[scenario] plant`` (``quadrotor``, the default, or ``drilling``) picks the configuration model
that validates a resolved variant; ``[scenario] runner`` and ``figures`` name how the scenario is
run and drawn, and the runner's settings live in its own table (``[uncertain]``, ``[observers]``,
...; :mod:`iicontrol.scenarios.runner_options`). Names and settings are checked when the file is
loaded, the resolved variant when it is validated: nothing runs before both have passed.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import ConfigError, UnknownNameError
from ..overrides import apply_overrides, flatten_tables
from .runner_options import FIGURE_SETS, RunnerSection, check_names, section_name, validate_section

if TYPE_CHECKING:
    from ..drilling.config import DrillingConfig
    from ..quadrotor.config import QuadrotorConfig

_DATA = "data"
PLANTS = ("quadrotor", "drilling")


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
        """Name of the runner (``[scenario] runner``, default ``variants``)."""
        return self.meta.get("runner", "variants")

    @property
    def figures(self) -> str:
        """Name of the comparison figure set (``[scenario] figures``, default the plant's first set)."""
        return self.meta.get("figures", FIGURE_SETS[self.plant][0])

    @property
    def section(self) -> str | None:
        """Table of the runner's settings (None: the runner takes none)."""
        return section_name(self.runner)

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

    def config_from(self, data: dict[str, Any]) -> QuadrotorConfig | DrillingConfig:
        """Validate resolved plain data with the plant's model (the runner's settings table left out).

        Raises:
            ConfigError: Naming every bad field (and an unknown runner or figure set).

        """
        data = dict(data)
        check_names(data.get("scenario", {}), self.plant)
        if self.section is not None:
            data.pop(self.section, None)
        if self.plant == "drilling":
            from ..drilling.config import validate_config

            return validate_config(data)
        from ..quadrotor.config import validate_quadrotor

        return validate_quadrotor(data)

    def validate(self, variant: str, overrides: dict[str, Any] | None = None) -> QuadrotorConfig | DrillingConfig:
        """Resolve and validate the configuration of one variant (quadrotor or drilling model)."""
        data = self.resolve(variant, overrides)
        try:
            return self.config_from(data)
        except ConfigError as exc:
            raise ConfigError(f"{self.name}/{variant}: {exc}") from None

    def options(self, overrides: dict[str, Any] | None = None) -> RunnerSection | None:
        """Return the runner's settings with user overrides applied (None: the runner takes none).

        Raises:
            ConfigError: Naming ``<table>.<key>`` and the problem.

        """
        if self.section is None:
            return None
        data = apply_overrides(self.base, overrides or {})
        try:
            return validate_section(self.runner, data.get(self.section, {}))
        except ConfigError as exc:
            raise ConfigError(f"{self.name}: {exc}") from None

    def with_controller_variant(self, controller: str) -> Scenario:
        """Scenario whose only variant runs ``controller`` (the ``--controller`` alias)."""
        if controller in self.variants:
            return Scenario(self.name, self.base, {controller: self.variants[controller]}, self.path)
        if self.plant == "quadrotor":
            from ..quadrotor.controllers.registry import controller_names

            if controller not in controller_names():
                raise UnknownNameError(
                    f"--controller: unknown controller {controller!r}; allowed: {', '.join(controller_names())}"
                )
        return Scenario(self.name, self.base, {controller: {"inner.controller": controller}}, self.path)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name, or a TOML file by path; check its runner, figures and settings.

    Raises:
        UnknownNameError: For a name that is not shipped (and not a ``.toml`` path).
        ConfigError: For invalid TOML, malformed variants, an unknown plant, runner or figure set,
            or bad runner settings.

    """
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
    meta = raw.get("scenario", {})
    plant = meta.get("plant", "quadrotor") if isinstance(meta, dict) else None
    if plant not in PLANTS:
        raise ConfigError(f"{text_path}: scenario.plant: unknown plant {plant!r}; allowed: {', '.join(PLANTS)}")
    try:
        check_names(meta, plant)
    except ConfigError as exc:
        raise ConfigError(f"{text_path}: {exc}") from None
    scn = Scenario(
        name=meta.get("name", name),
        base=raw,
        variants={k: flatten_tables(v) for k, v in variants.items()},
        path=text_path,
    )
    scn.options()  # the runner's settings, checked now
    return scn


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
