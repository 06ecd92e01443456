"""Public Python API.

Every function checks its arguments before anything runs: a wrong type or value raises
:class:`~iicontrol.errors.ConfigError` (an unknown name :class:`~iicontrol.errors.UnknownNameError`)
naming the argument, the value and what is allowed (docs/errors.md).

Examples:
    >>> import iicontrol
    >>> res = iicontrol.run("ch5-nominal", variant="ii", overrides={"sim.duration": 5.0})
    >>> res.status, res.metrics["pos_err_rms"]            # doctest: +SKIP
    >>> both = iicontrol.run("ch5-nominal")                # {"ii": Result, "backstepping": Result}
    >>> res.to_dataframe().plot(x="t", y=["x", "x_ref"])   # doctest: +SKIP

"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .errors import ConfigError
from .overrides import check_overrides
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
    "tune",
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
    force: bool = False,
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
        force: Replace the whole of ``out`` (the ``--force`` option; docs/run-directories.md).

    Raises:
        ConfigError: On bad input (a wrong type of any argument included), before anything runs.

    """
    from .experiments.registry import run_scenario as _run_scenario

    _check_name(variant, "variant")
    _check_name(controller, "controller")
    overrides = check_overrides(overrides)
    _check_path(out, "out")
    _check_name(fmt, "fmt", optional=False)
    if not (isinstance(progress, bool) or callable(progress)):
        raise ConfigError(f"progress: must be True, False or a progress factory (got {_shown(progress)})")
    if not isinstance(force, bool):
        raise ConfigError(f"force: must be True or False (got {_shown(force)})")
    return _run_scenario(
        scenario, variant=variant, controller=controller, overrides=overrides, out=out, fmt=fmt,
        progress=progress, force=force,
    )  # fmt: skip


def run(
    scenario: str | Path,
    variant: str | None = None,
    overrides: Mapping[str, Any] | None = None,
    *,
    out: str | Path | None = None,
    fmt: str = "parquet",
    force: bool = False,
) -> Result | dict[str, Result]:
    """Run a scenario; one :class:`Result` for a given variant, else a mapping variant -> Result.

    Arguments as :func:`run_scenario`.

    Raises:
        ConfigError: On bad input, before anything runs (as :func:`run_scenario`).

    """
    outcome = run_scenario(scenario, variant=variant, overrides=overrides, out=out, fmt=fmt, force=force)
    if variant is not None and variant in outcome.results:
        return outcome.results[variant]
    return outcome.results


def make_config(scenario: str | None = None, variant: str | None = None, **overrides: Any) -> QuadrotorConfig:
    """Return a validated quadrotor configuration: the defaults, or a scenario's variant, with overrides.

    Overrides use dotted keys with ``__`` for dots: ``make_config(inner__mu=10)``.

    Raises:
        ConfigError: For a bad argument or value, naming the field (``plant.m``) or argument.
        UnknownNameError: For an unknown scenario, variant or key.

    """
    _check_path(scenario, "scenario")
    _check_name(variant, "variant")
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
            every element instead of its ``[reference]``; the vehicle starts at its position at
            t = 0 unless the configuration starts off its own reference
            (:func:`~iicontrol.quadrotor.simulate.initial_position`).

    Raises:
        ConfigError: When ``configs`` is not a configuration or a non-empty sequence of them (a
            dict of settings included: validate it with :func:`make_config`), or another argument
            has the wrong type or length.

    """
    from .quadrotor.references import tabulate_trajectory
    from .quadrotor.simulate import simulate as _simulate

    single, batch = _check_configs(configs, "simulate")
    if names is not None:
        if isinstance(names, str) or not isinstance(names, Sequence) or not all(isinstance(n, str) for n in names):
            raise ConfigError(f"names: must be a sequence of strings, one per configuration (got {_shown(names)})")
        if len(names) != len(batch):
            raise ConfigError(f"names: {len(names)} names for {len(batch)} configurations; give one per configuration")
    if keep_timeseries is not None and not isinstance(keep_timeseries, bool):
        raise ConfigError(f"keep_timeseries: must be True, False or None (got {_shown(keep_timeseries)})")
    missing = [m for m in ("position", "velocity", "acceleration", "yaw") if not callable(getattr(trajectory, m, None))]
    if trajectory is not None and missing:
        raise ConfigError(
            f"trajectory: must have the methods position, velocity, acceleration and yaw of time "
            f"(iicontrol.quadrotor.references.Trajectory); {_shown(trajectory)} lacks {', '.join(missing)}"
        )
    table = None
    if trajectory is not None:
        table = tabulate_trajectory(trajectory, batch[0].sim.duration, batch[0].sim.dt)
    results = _simulate(batch, names, keep_timeseries=keep_timeseries, table=table)
    return results[0] if single else results


def simulate_batch(configs: Sequence[QuadrotorConfig]):
    """Run a large batch keeping only metrics; returns a pandas DataFrame, one row per element.

    Raises:
        ConfigError: When ``configs`` is not a non-empty sequence of configurations.

    """
    from .quadrotor.simulate import metrics_table, run_kernel

    _, batch = _check_configs(configs, "simulate_batch")
    out = run_kernel(batch, keep_timeseries=False)
    return metrics_table(batch, out.metrics)


def bound(mu: float = 8.0, gamma: float = 20.0, **kwargs: Any):
    """Theorem 5.2 as corrected (docs/errata.md, chapter 5; the ``iicontrol bound`` command).

    Returns a :class:`~iicontrol.analysis.robustness.BoundReport` (P, λmin/λmax(P), λmin(Q),
    admissible δ1, ``‖α‖`` of an amplitude, certification, corrected ultimate bound b);
    keyword arguments as :func:`~iicontrol.analysis.robustness.bound_report`.

    Raises:
        ConfigError: For a value that is not a number (``Q``: a number or a matrix of numbers) or
            out of its range.

    """
    from .analysis.robustness import bound_report

    for name, value in {"mu": mu, "gamma": gamma, **kwargs}.items():
        if value is None and name != "mu" and name != "gamma":
            continue
        if name == "Q" and isinstance(value, (list, tuple)):
            cells = [x for row in value for x in (row if isinstance(row, (list, tuple)) else [row])]
            if cells and all(_is_real(x) for x in cells):
                continue
        if not _is_real(value):
            raise ConfigError(f"{name}: must be a number (got {_shown(value)})")

    return bound_report(mu, gamma, **kwargs)


def sweep(scenario: str | Path, grid: Sequence[str], **kwargs: Any):
    """Run a parameter sweep (the ``iicontrol sweep`` command).

    Returns a :class:`~iicontrol.analysis.sweep.SweepOutcome` whose ``table`` has one row per
    run; keyword arguments (``seeds``, ``variants``, ``overrides``, ``out``, ``executor``,
    ``scheduler``, ``chunk_size``, ...) as :func:`~iicontrol.analysis.sweep.run_sweep`.

    Raises:
        ConfigError: On bad input (``grid`` not a sequence of axes, ``overrides`` not a mapping,
            ...), before anything runs.

    """
    from .analysis.sweep import run_sweep

    _check_path(scenario, "scenario", optional=False)
    if isinstance(grid, (str, bytes)) or not isinstance(grid, Sequence):
        raise ConfigError(f"grid: must be a list of axes such as ['inner.mu=4:12:3'] (got {_shown(grid)})")
    if "overrides" in kwargs:
        kwargs["overrides"] = check_overrides(kwargs["overrides"])

    return run_sweep(scenario, grid, **kwargs)


def tune(scenario: str | Path, params: Sequence[str], **kwargs: Any):
    """Tune gains on a scenario's metric with the batch engine (the ``iicontrol tune`` command; docs/tuning.md).

    Args:
        scenario: Scenario name or TOML path.
        params: ``key=low:high[:log]`` or ``key=decade`` strings (``inner.mu=2:40:log``); keys
            ``controller.<attribute>`` tune a user's Python controller given as ``controller``.
        **kwargs: ``variant``, ``objectives`` (one metric, or two for a Pareto front), ``budget``,
            ``seed``, ``robust`` (``"mean:4"``, ``"worst:4"``, ``"cvar:0.25:8"``), ``horizon`` (s),
            ``overrides``, ``holdout`` (overrides of the held-out trajectory), ``holdout_seeds``,
            ``limits`` (``{"observer_settling_time": 0.6}``), ``controller`` (a factory
            ``f(**attributes) -> AttitudeController``), ``out`` (tuning directory: resumable, with
            ``tuned.toml``), ``executor`` (``local``/``dask``), ``chunk_size``, ``run`` — as
            :func:`~iicontrol.experiments.tune_output.tune`.

    Returns:
        A :class:`~iicontrol.analysis.tune.TuneOutcome` (``best``, ``history``, ``checks``, ...).

    Raises:
        ConfigError: On bad input, before anything runs.
        TuningError: When no candidate was feasible.

    """
    from .experiments.tune_output import tune as _tune

    return _tune(scenario, params, **kwargs)


def _shown(value: Any) -> str:
    """``type value`` of an argument, shortened, for messages."""
    return f"{type(value).__name__} {value!r:.80}"


def _is_real(value: Any) -> bool:
    """Tell whether ``value`` is a real number (not a boolean, not NaN)."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and not math.isnan(value)


def _check_name(value: Any, argument: str, *, optional: bool = True) -> None:
    """Raise ConfigError unless a name argument is a string (or None when optional)."""
    if value is None and optional:
        return
    if not isinstance(value, str):
        raise ConfigError(f"{argument}: must be a string{' or None' if optional else ''} (got {_shown(value)})")


def _check_path(value: Any, argument: str, *, optional: bool = True) -> None:
    """Raise ConfigError unless a path argument is a string or a path (or None when optional)."""
    if value is None and optional:
        return
    if not isinstance(value, (str, os.PathLike)):
        raise ConfigError(f"{argument}: must be a name or a path{' or None' if optional else ''} (got {_shown(value)})")


def _check_configs(configs: Any, function: str) -> tuple[bool, list[QuadrotorConfig]]:
    """``(single, batch)``: one configuration or a non-empty sequence of them, else ConfigError."""
    from .quadrotor.config import QuadrotorConfig

    if isinstance(configs, QuadrotorConfig):
        return True, [configs]
    hint = ""
    if isinstance(configs, Mapping):
        hint = "; a dict of settings must be validated first: make_config(**{'inner__mu': 10}) or make_config(scenario)"
    elif type(configs).__name__ == "DrillingConfig":
        hint = "; a drilling configuration runs with run_scenario or iicontrol.drilling.simulate.simulate_drilling"
    elif isinstance(configs, Sequence) and not isinstance(configs, (str, bytes)) and configs:
        bad = [i for i, c in enumerate(configs) if not isinstance(c, QuadrotorConfig)]
        if not bad:
            return False, list(configs)
        hint = f"; element {bad[0]} is {_shown(configs[bad[0]])}"
    raise ConfigError(
        f"{function}: configs must be a QuadrotorConfig (make_config) or a non-empty list of them "
        f"(got {_shown(configs)}){hint}"
    )
