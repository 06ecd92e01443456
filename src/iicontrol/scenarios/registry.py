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

import os
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import ConfigError, UnknownNameError, did_you_mean
from ..overrides import apply_overrides, flatten_tables, table_keys
from .runner_options import (
    FIGURE_SETS,
    RUNNER_SECTIONS,
    RunnerSection,
    check_names,
    section_name,
    validate_section,
)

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
                f"--variant: unknown variant {variant!r} of {self.name}{did_you_mean(variant, self.variants)}; "
                f"allowed: {', '.join(self.variants)}"
            )
        data = apply_overrides(self.base, self.variants.get(variant, {}))
        data = apply_overrides(data, overrides or {})
        data.setdefault("scenario", {})["name"] = self.name
        return data

    def config_from(self, data: dict[str, Any]) -> QuadrotorConfig | DrillingConfig:
        """Validate resolved plain data with the plant's model (the runner's settings table left out).

        Raises:
            UnknownNameError: For a table that is neither the plant's nor the runner's (naming the
                allowed ones, and the runner's key closest to what the table holds).
            ConfigError: Naming every bad field (and an unknown runner or figure set).

        """
        data = dict(data)
        check_names(data.get("scenario", {}), self.plant)
        if self.section is not None:
            data.pop(self.section, None)
        if self.plant == "drilling":
            from ..drilling.config import DrillingConfig, validate_config

            self._check_tables(data, table_keys(DrillingConfig))
            return validate_config(data)
        from ..quadrotor.config import QuadrotorConfig, validate_quadrotor

        self._check_tables(data, table_keys(QuadrotorConfig))
        return validate_quadrotor(data)

    def _check_tables(self, data: dict[str, Any], plant_tables: list[str]) -> None:
        """Reject a top-level table that neither the plant's configuration nor this scenario's runner has."""
        allowed = plant_tables + ([self.section] if self.section else [])
        for key, value in data.items():
            if key in allowed:
                continue
            hint = did_you_mean(key, allowed)
            owners = [runner for runner, (table, _) in RUNNER_SECTIONS.items() if table == key]
            if owners:
                hint += f" ([{key}] holds the settings of runner {owners[0]!r}; this scenario's runner is "
                hint += f"{self.runner!r})"
            elif not hint and self.section is not None and isinstance(value, dict) and value:
                # e.g. the runner's settings given under an old or wrong table name: --set extra.amplitud=0.3
                section_model = RUNNER_SECTIONS[self.runner][1]
                hint = did_you_mean(next(iter(value)), table_keys(section_model), prefix=f"{self.section}.")
            raise UnknownNameError(
                f"{key}: unknown key (allowed keys of the configuration: {', '.join(allowed)}){hint}"
            )

    def validate(self, variant: str, overrides: dict[str, Any] | None = None) -> QuadrotorConfig | DrillingConfig:
        """Resolve and validate the configuration of one variant (quadrotor or drilling model)."""
        data = self.resolve(variant, overrides)
        try:
            return self.config_from(data)
        except ConfigError as exc:
            raise type(exc)(f"{self.name}/{variant}: {exc}") from None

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
            raise type(exc)(f"{self.name}: {exc}") from None

    def with_controller_variant(self, controller: str) -> Scenario:
        """Scenario whose only variant runs ``controller`` (the ``--controller`` alias)."""
        if controller in self.variants:
            return Scenario(self.name, self.base, {controller: self.variants[controller]}, self.path)
        if self.plant == "quadrotor":
            from ..quadrotor.controllers.registry import controller_names

            if controller not in controller_names():
                raise UnknownNameError(
                    f"--controller: unknown controller {controller!r}{did_you_mean(controller, controller_names())}; "
                    f"allowed: {', '.join(controller_names())}"
                )
        return Scenario(self.name, self.base, {controller: {"inner.controller": controller}}, self.path)


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load a shipped scenario by name, or a TOML file by path; check its runner, figures and settings.

    Raises:
        UnknownNameError: For a name that is not shipped (and not a ``.toml`` path).
        ConfigError: For invalid TOML, malformed variants, an unknown plant, runner or figure set,
            or bad runner settings.

    """
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ConfigError(
            f"scenario: must be a scenario name or a path to a .toml file (got {type(name_or_path).__name__} "
            f"{name_or_path!r:.60})"
        )
    text_path = os.fspath(name_or_path)
    raw_bytes, name = _read_scenario_file(text_path)
    try:
        raw = tomllib.loads(raw_bytes.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{text_path}: not UTF-8 text (byte {exc.start}); save the file as UTF-8") from None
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
        raise type(exc)(f"{text_path}: {exc}") from None
    scn = Scenario(
        name=meta.get("name", name),
        base=raw,
        variants={k: flatten_tables(v) for k, v in variants.items()},
        path=text_path,
    )
    scn.options()  # the runner's settings, checked now
    return scn


def _read_scenario_file(text_path: str) -> tuple[bytes, str]:
    """Bytes and name of a scenario file given by path (``*.toml``) or shipped name."""
    if text_path.endswith(".toml") and "\0" not in text_path:
        path = Path(text_path)
        try:
            return path.read_bytes(), path.stem
        except FileNotFoundError:
            pass  # maybe a shipped name ending in .toml: looked up below
        except OSError as exc:
            raise ConfigError(f"{text_path}: cannot read the scenario file ({exc.strerror or exc})") from None
    names = scenario_names()
    if text_path.removesuffix(".toml") in names:
        name = text_path.removesuffix(".toml")
        return _data_dir().joinpath(f"{name}.toml").read_bytes(), name
    raise UnknownNameError(
        f"unknown scenario {text_path!r:.200}{did_you_mean(text_path, names)}; "
        f"allowed: {', '.join(names)} (or a path to a .toml file)"
    )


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
