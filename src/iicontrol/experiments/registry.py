"""The runner table: every name a scenario may give in ``[scenario] runner``, bound to its function.

The names (and each runner's settings table) are declared with the scenario format in
:mod:`iicontrol.scenarios.runner_options` and checked when a scenario is loaded; this
table binds them to the functions that run them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..scenarios.registry import Scenario, load_scenario
from ..sim.result import TIMESERIES_FORMATS
from .adaptive import run_adaptive
from .common import ProgressFactory, RunRequest, ScenarioOutcome, rich_progress
from .drilling import run_cf_table
from .observers import run_observers
from .robustness import run_k_sensitivity, run_robustness_bound, run_stability_map, run_uncertain
from .variants import run_variants

Runner = Callable[[RunRequest], ScenarioOutcome]

RUNNERS: dict[str, Runner] = {
    "variants": run_variants,
    "uncertain": run_uncertain,
    "stability_map": run_stability_map,
    "robustness_bound": run_robustness_bound,
    "k_sensitivity": run_k_sensitivity,
    "observers": run_observers,
    "adaptive": run_adaptive,
    "drilling-cf-table": run_cf_table,
}
"""Runner name -> function."""


def get_runner(name: str) -> Runner:
    """Return the runner called ``name``.

    Raises:
        ConfigError: For an unknown name, naming the allowed ones.

    """
    try:
        return RUNNERS[name]
    except KeyError:
        raise ConfigError(f"scenario.runner: unknown runner {name!r}; allowed: {', '.join(RUNNERS)}") from None


def run_request(request: RunRequest) -> ScenarioOutcome:
    """Run a request with its scenario's runner."""
    return get_runner(request.scenario.runner)(request)


def select_variants(scn: Scenario, variant: str | None, controller: str | None) -> tuple[Scenario, list[str]]:
    """Narrow ``scn`` to ``--variant`` or ``--controller`` (all variants when neither is given).

    Raises:
        ConfigError: When both are given and differ, or for an unknown variant or controller.

    """
    if variant is not None and controller is not None and variant != controller:
        raise ConfigError("--variant and --controller name different variants; give one")
    name = variant or controller
    if name is None:
        return scn, scn.variant_names()
    if variant is not None and scn.variants and variant in scn.variants:
        return scn, [variant]
    if variant is not None and scn.variants and controller is None:
        scn.resolve(variant)  # raises UnknownNameError naming the variants
    narrowed = scn.with_controller_variant(name)
    return narrowed, [name]


def run_scenario(
    scenario: str | Path,
    *,
    variant: str | None = None,
    controller: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    out: str | Path | None = None,
    fmt: str = "parquet",
    progress: bool | ProgressFactory | None = None,
    force: bool = False,
) -> ScenarioOutcome:
    """Load a scenario, check the request, and run it with its runner.

    Args:
        scenario: Shipped scenario name or a path to a TOML file.
        variant: Run one variant only.
        controller: Alias of ``variant`` for variants named after controllers; for other
            names, runs the base configuration with ``inner.controller`` set to it.
        overrides: Dotted-key overrides (``{"inner.mu": 10}``), applied after the variant's.
        out: Directory to write; None keeps results in memory only.
        fmt: Time-series format: ``parquet``, ``csv`` or ``mat``.
        progress: True for a progress bar on the terminal, a :data:`ProgressFactory`, or None/False.
        force: Replace the whole of ``out`` (docs/run-directories.md); otherwise variants of an earlier run
            there are kept when their configuration matches, and another scenario's run is refused.

    Raises:
        ConfigError: On bad input (before anything runs).

    """
    if fmt not in TIMESERIES_FORMATS:
        raise ConfigError(f"--format: unknown format {fmt!r}; allowed: {', '.join(TIMESERIES_FORMATS)}")
    scn, variants = select_variants(load_scenario(scenario), variant, controller)
    if progress is True:
        progress = rich_progress
    request = RunRequest(
        scenario=scn,
        variants=variants,
        overrides=dict(overrides or {}),
        out=Path(out) if out is not None else None,
        fmt=fmt,
        progress=progress or None,
        force=force,
    )
    return run_request(request)
