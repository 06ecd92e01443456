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
from typing import TYPE_CHECKING, Any

from .scenarios.registry import Scenario, list_scenarios, load_scenario, scenario_names

if TYPE_CHECKING:
    from .experiments.common import ProgressFactory, ScenarioOutcome
    from .quadrotor.config import QuadrotorConfig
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
    "Scenario",
]


def run_scenario(
    scenario: str | Path,
    *,
    variant: str | None = None,
    controller: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    out: str | Path | None = None,
    fmt: str = "parquet",
    progress: bool | ProgressFactory = False,
) -> ScenarioOutcome:
    """Run a scenario with its runner and return a :class:`~iicontrol.experiments.common.ScenarioOutcome`.

    Args:
        scenario: Shipped scenario name (``iicontrol list``) or a path to a TOML file.
        variant: Run one variant only.
        controller: Alias of ``variant`` for variants named after controllers; for other
            names, runs the base configuration with ``inner.controller`` set to it.
        overrides: Dotted-key overrides (``{"inner.mu": 10}``), applied after the variant's; the
            runner's settings too (``{"uncertain.a_max": 20.0}``, ``{"observers.compare": False}``).
        out: Directory to write (config, time series, metrics, figures); None keeps results in memory only.
        fmt: Time-series format: ``parquet``, ``csv`` or ``mat``.
        progress: Show a progress bar (True), or a progress factory
            (:data:`~iicontrol.experiments.common.ProgressFactory`).

    Raises:
        ConfigError: On bad input, before anything runs.

    """
    from .experiments.registry import run_scenario as _run_scenario

    return _run_scenario(
        scenario, variant=variant, controller=controller, overrides=overrides, out=out, fmt=fmt,
        progress=progress,
    )  # fmt: skip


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
    """Return a validated quadrotor configuration: the defaults, or a scenario's variant, with overrides.

    Overrides use dotted keys with ``__`` for dots: ``make_config(inner__mu=10)``.
    """
    dotted = {k.replace("__", "."): v for k, v in overrides.items()}
    if scenario is None:
        from .overrides import apply_overrides
        from .quadrotor.config import validate_quadrotor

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
    from .quadrotor.config import QuadrotorConfig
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
    """Theorem 5.2 as corrected (docs/errata.md, chapter 5; the ``iicontrol bound`` command).

    Returns a :class:`~iicontrol.analysis.robustness.BoundReport` (P, λmin/λmax(P), λmin(Q),
    admissible δ1, ``‖α‖`` of an amplitude, certification, corrected ultimate bound b);
    keyword arguments as :func:`~iicontrol.analysis.robustness.bound_report`.
    """
    from .analysis.robustness import bound_report

    return bound_report(mu, gamma, **kwargs)


def sweep(scenario: str | Path, grid: Sequence[str], **kwargs: Any):
    """Run a parameter sweep (the ``iicontrol sweep`` command).

    Returns a :class:`~iicontrol.analysis.sweep.SweepOutcome` whose ``table`` has one row per
    run; keyword arguments (``seeds``, ``variants``, ``overrides``, ``out``, ``executor``,
    ``scheduler``, ``chunk_size``, ...) as :func:`~iicontrol.analysis.sweep.run_sweep`.
    """
    from .analysis.sweep import run_sweep

    return run_sweep(scenario, grid, **kwargs)
