"""What every runner shares: the request, the outcome, simulation of variants, run directories, progress.

Output layout of a scenario directory::

    DIR/<variant>/config.toml, timeseries.<fmt>, metrics.json, figures/
    DIR/figures/            comparison figure set of the scenario
    DIR/summary.json        variants: name -> status and key metrics

Nothing is written until every variant has been validated and simulated, and
everything is staged under a temporary name and renamed when complete.

**Progress.** A runner reports its steps through ``request.progress``: a factory
``(description, total) -> bar`` whose bar has the methods of a rich ``Progress`` that the
runners use (``add_task``, ``update``, ``advance``, context manager). :func:`rich_progress`
is the command line's bar; ``iicontrol reproduce`` passes an adapter that moves its own bar.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..io import ensure_writable_parent, staged_output, write_json
from ..report.summary import KEY_METRICS
from ..scenarios.registry import Scenario
from ..scenarios.runner_options import RunnerSection
from ..sim.result import Result

ProgressFactory = Callable[[str, int], Any]
"""``(description, total) -> bar``: a progress bar with the rich ``Progress`` methods runners use."""


@dataclass
class RunRequest:
    """Everything a runner needs.

    Attributes:
        scenario: The loaded scenario (possibly narrowed to one variant).
        variants: Variant names to run.
        overrides: User ``--set`` overrides (dotted key -> value).
        out: Directory to write (None: do not write).
        fmt: Time-series format.
        progress: Progress-bar factory (None: no progress shown).

    """

    scenario: Scenario
    variants: list[str]
    overrides: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None
    fmt: str = "parquet"
    progress: ProgressFactory | None = None

    def options(self) -> Any:
        """Return the runner's typed settings (``[uncertain]``, ``[observers]``, ...) with the overrides applied."""
        return self.scenario.options(self.overrides)


@dataclass
class ScenarioOutcome:
    """What a runner produced.

    Attributes:
        name: Scenario name.
        results: Variant name -> Result.
        tables: Named pandas DataFrames (stability maps, bounds, sweeps).
        summary: The content of ``summary.json``.
        out: Directory written, if any.

    """

    name: str
    results: dict[str, Result] = field(default_factory=dict)
    tables: dict[str, Any] = field(default_factory=dict)
    summary: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None


def summarise(name: str, results: dict[str, Result], extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """``summary.json`` content: scenario name and key metrics per variant, then ``extra``."""
    summary: dict[str, Any] = {
        "scenario": name,
        "variants": {v: {k: r.metrics[k] for k in KEY_METRICS if k in r.metrics} for v, r in results.items()},
    }
    if extra:
        summary.update(extra)
    return summary


def validate_variants(request: RunRequest) -> dict[str, Any]:
    """Validate every requested variant and check that ``request.out`` can be written (before anything runs)."""
    configs = {v: request.scenario.validate(v, request.overrides) for v in request.variants}
    if request.out is not None:
        ensure_writable_parent(Path(request.out))
    return configs


def _with_settings(result: Result, options: RunnerSection | None, section: str | None) -> Result:
    """Record the runner's settings, as the scenario and ``--set`` give them, in the result's ``config.toml``."""
    if options is not None and section is not None:
        result.config[section] = options.model_dump(mode="json", exclude_unset=True)
    return result


def simulate_configs(request: RunRequest, configs: dict[str, Any]) -> dict[str, Result]:
    """Simulate validated configurations, batching quadrotor variants that share their ``[sim]``."""
    results: dict[str, Result] = {}
    options = request.options()
    section = request.scenario.section
    if request.scenario.plant == "drilling":
        from ..drilling.simulate import simulate_drilling

        for name, cfg in configs.items():
            results[name] = _with_settings(simulate_drilling(cfg, name), options, section)
        return results
    from ..quadrotor.simulate import simulate

    groups: dict[tuple, list[str]] = {}
    for name, cfg in configs.items():
        s = cfg.sim
        groups.setdefault(
            (s.duration, s.dt, s.integrator, s.control, s.save_every, s.keep_timeseries), []
        ).append(name)
    for names in groups.values():
        for name, res in zip(names, simulate([configs[n] for n in names], names), strict=True):
            results[name] = _with_settings(res, options, section)
    return results


def draw_comparison(scenario: Scenario, results: dict[str, Result], figures_dir: Path, title: str) -> list[Path]:
    """Draw the scenario's comparison figure set (``[scenario] figures``) into ``figures_dir``."""
    from ..plots.sets import COMPARISON_SETS

    return COMPARISON_SETS[scenario.figures](results, figures_dir, title)


def write_run(result: Result, directory: Path, fmt: str) -> None:
    """Write one variant's run directory (data, then its own figures) into ``directory``."""
    from ..plots.runs import draw_run_figures

    result.write_into(directory, fmt=fmt)
    draw_run_figures(result, directory / "figures")


def merged_summary(out: Path, summary: dict[str, Any]) -> dict[str, Any]:
    """``summary`` with the entries of variants kept from an earlier run of the same scenario into ``out``."""
    previous = Path(out) / "summary.json"
    if not previous.is_file():
        return summary
    try:
        old = json.loads(previous.read_text())
    except (OSError, ValueError):
        old = {}
    if old.get("scenario") == summary.get("scenario") and isinstance(old.get("variants"), dict):
        merged = {k: v for k, v in old["variants"].items() if (Path(out) / k).is_dir()}
        merged.update(summary["variants"])
        return {**summary, "variants": merged}
    return summary


def write_variant_outputs(
    request: RunRequest, results: dict[str, Result], summary: dict[str, Any], title: str | None = None
) -> None:
    """Write every variant directory, the comparison figures and ``summary.json`` (staged, atomic)."""
    if request.out is None:
        return
    summary = merged_summary(request.out, summary)  # a subset of variants rerun: keep the others' entries
    with staged_output(request.out) as tmp:
        for name, res in results.items():
            write_run(res, tmp / name, request.fmt)
        draw_comparison(request.scenario, results, tmp / "figures", title or request.scenario.name)
        write_json(tmp / "summary.json", summary)


def progress_bar(factory: ProgressFactory | None, description: str, total: int) -> Any:
    """Return the bar of ``factory`` for a runner's steps, or a no-op bar when there is none."""
    if factory is None:
        return _NoProgress()
    return factory(description, total)


def rich_progress(description: str, total: int) -> Any:
    """Return a transient rich progress bar (the command line's :data:`ProgressFactory`)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    del description, total  # the runner names its task and total in add_task
    return Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(), TimeRemainingColumn(), transient=True,
    )  # fmt: skip


class _NoProgress:
    """A progress bar that shows nothing."""

    def __enter__(self) -> _NoProgress:
        return self

    def __exit__(self, *exc: object) -> bool:
        return False

    def add_task(self, *args: Any, **kwargs: Any) -> int:
        return 0

    def update(self, *args: Any, **kwargs: Any) -> None:
        pass

    def advance(self, *args: Any, **kwargs: Any) -> None:
        pass
