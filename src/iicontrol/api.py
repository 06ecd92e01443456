"""Public Python API.

Examples:
    >>> import iicontrol
    >>> res = iicontrol.run("ch5-nominal", variant="ii", overrides={"sim.duration": 5.0})
    >>> res.status, res.metrics["pos_err_rms"]            # doctest: +SKIP
    >>> both = iicontrol.run("ch5-nominal")                # {"ii": Result, "backstepping": Result}
    >>> res.to_dataframe().plot(x="t", y=["x", "x_ref"])   # doctest: +SKIP

"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .quadrotor.config import QuadrotorConfig, validate_quadrotor
from .scenarios.registry import (
    RunRequest,
    Scenario,
    get_runner,
    list_scenarios,
    load_scenario,
    scenario_names,
)
from .sim.result import Result

__all__ = [
    "run",
    "run_scenario",
    "list_scenarios",
    "load_scenario",
    "scenario_names",
    "simulate",
    "simulate_batch",
    "make_config",
    "bound",
    "sweep",
]


def _select(scn: Scenario, variant: str | None, controller: str | None) -> tuple[Scenario, list[str]]:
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
    progress: bool = False,
    options: Mapping[str, Any] | None = None,
):
    """Run a scenario with its runner and return a :class:`~iicontrol.scenarios.runners.ScenarioOutcome`.

    Args:
        scenario: Shipped scenario name (``iicontrol list``) or a path to a TOML file.
        variant: Run one variant only.
        controller: Alias of ``variant`` for variants named after controllers; for other
            names, runs the base configuration with ``inner.controller`` set to it.
        overrides: Dotted-key overrides (``{"inner.mu": 10}``), applied after the variant's.
        out: Directory to write (SPEC 6.14); None keeps results in memory only.
        fmt: Time-series format: ``parquet``, ``csv`` or ``mat``.
        progress: Show a progress bar.
        options: Runner-specific options.

    """
    from .sim.result import TIMESERIES_FORMATS

    if fmt not in TIMESERIES_FORMATS:
        raise ConfigError(f"--format: unknown format {fmt!r}; allowed: {', '.join(TIMESERIES_FORMATS)}")
    if out is not None and Path(out).exists() and not Path(out).is_dir():
        raise ConfigError(f"--out: {out} exists and is not a directory")
    scn = load_scenario(scenario)
    scn, variants = _select(scn, variant, controller)
    request = RunRequest(
        scenario=scn,
        variants=variants,
        overrides=dict(overrides or {}),
        out=Path(out) if out is not None else None,
        fmt=fmt,
        progress=progress,
        options=dict(options or {}),
    )
    return get_runner(scn.runner)(request)


def run(
    scenario: str | Path,
    variant: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    *,
    out: str | Path | None = None,
    fmt: str = "parquet",
) -> Result | dict[str, Result]:
    """Run a scenario; one :class:`Result` for a given variant, else a mapping variant -> Result."""
    outcome = run_scenario(scenario, variant=variant, overrides=overrides, out=out, fmt=fmt)
    if variant is not None and variant in outcome.results:
        return outcome.results[variant]
    return outcome.results


def make_config(scenario: str | None = None, variant: str | None = None, **overrides: Any) -> QuadrotorConfig:
    """Return a validated quadrotor configuration: SPEC defaults, or a scenario's variant, with overrides.

    Overrides use dotted keys with ``__`` for dots: ``make_config(inner__mu=10)``.
    """
    dotted = {k.replace("__", "."): v for k, v in overrides.items()}
    if scenario is None:
        from .quadrotor.config import apply_overrides

        return validate_quadrotor(apply_overrides({}, dotted))
    scn = load_scenario(scenario)
    return scn.validate(variant or scn.variant_names()[0], dotted)


def simulate(
    configs: QuadrotorConfig | Sequence[QuadrotorConfig],
    names: Sequence[str] | None = None,
    *,
    keep_timeseries: bool | None = None,
    trajectory=None,
) -> Result | list[Result]:
    """Simulate one configuration (returns a Result) or a batch (a list, one Result per element).

    Args:
        configs: Validated configuration(s) (:func:`make_config`).
        names: Names of the results.
        keep_timeseries: Keep time series (default: ``sim.keep_timeseries``).
        trajectory: Optional user :class:`~iicontrol.quadrotor.references.Trajectory` followed by
            every element instead of its ``[reference]``.

    """
    from .quadrotor.references import tabulate_trajectory
    from .quadrotor.simulate import simulate as _simulate

    single = isinstance(configs, QuadrotorConfig)
    batch = [configs] if single else list(configs)
    table = None
    if trajectory is not None:
        table = tabulate_trajectory(trajectory, batch[0].sim.duration, batch[0].sim.dt)
    results = _simulate(batch, names, keep_timeseries=keep_timeseries, table=table)
    return results[0] if single else results


def simulate_batch(configs: Sequence[QuadrotorConfig]):
    """Run a large batch keeping only metrics; returns a pandas DataFrame, one row per element."""
    from .quadrotor.simulate import metrics_table, run_kernel

    out = run_kernel(list(configs), keep_timeseries=False)
    return metrics_table(list(configs), out.metrics)


def bound(mu: float = 8.0, gamma: float = 20.0, **kwargs: Any):
    """Theorem 5.2 as corrected in SPEC §1 (the ``iicontrol bound`` command).

    Returns a :class:`~iicontrol.analysis.robustness.BoundReport` (P, λmin/λmax(P), λmin(Q),
    admissible δ1, ``‖α‖`` of an amplitude, certification, corrected ultimate bound b);
    keyword arguments as :func:`~iicontrol.analysis.robustness.bound_report`.
    """
    from .analysis.robustness import bound_report

    return bound_report(mu, gamma, **kwargs)


def sweep(scenario: str | Path, grid: Sequence[str], **kwargs: Any):
    """Run a parameter sweep (SPEC 6.15; the ``iicontrol sweep`` command).

    Returns a :class:`~iicontrol.analysis.sweep.SweepOutcome` whose ``table`` has one row per
    run; keyword arguments (``seeds``, ``variants``, ``overrides``, ``out``, ``executor``,
    ``scheduler``, ``chunk_size``, ...) as :func:`~iicontrol.analysis.sweep.run_sweep`.
    """
    from .analysis.sweep import run_sweep

    return run_sweep(scenario, grid, **kwargs)
