"""What every runner shares: the request, the outcome, simulation of variants, run directories, progress.

Output layout of a scenario directory::

    DIR/<variant>/config.toml, timeseries.<fmt>, metrics.json, figures/
    DIR/figures/            comparison figure set of the scenario
    DIR/summary.json        variants: name -> status and key metrics

Nothing is written until every variant has been validated and simulated; the directory is
built whole in a temporary sibling and published by one rename (docs/run-directories.md).
Rerunning some variants into a directory that holds others keeps those only when the rest of
their resolved configuration is identical (:func:`write_variant_outputs`); ``summary.json`` and
the comparison figures are rebuilt from every variant the directory then holds.

**Progress.** A runner reports its steps through ``request.progress``: a factory
``(description, total) -> bar`` whose bar has the methods of a rich ``Progress`` that the
runners use (``add_task``, ``update``, ``advance``, context manager). :func:`rich_progress`
is the command line's bar; ``iicontrol reproduce`` passes an adapter that moves its own bar.
"""

from __future__ import annotations

import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import rundir
from ..errors import ConfigError, InputFileError
from ..io import staged_output, write_json
from ..report.summary import KEY_METRICS
from ..scenarios.registry import Scenario
from ..scenarios.runner_options import RunnerSection
from ..sim.result import Result, load_result, toml_clean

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
        force: Replace the whole of ``out`` (no variants kept from an earlier run, another scenario allowed).

    """

    scenario: Scenario
    variants: list[str]
    overrides: dict[str, Any] = field(default_factory=dict)
    out: Path | None = None
    fmt: str = "parquet"
    progress: ProgressFactory | None = None
    force: bool = False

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
    check_output(request)
    return configs


def check_output(request: RunRequest) -> None:
    """Before simulating: ``request.out`` can be written and is absent, empty, or a run of this scenario.

    Raises:
        ConfigError: For an unusable path, a folder iicontrol did not write, or (without ``force``) a folder
            holding other output or another scenario's run.

    """
    if request.out is None:
        return
    target = rundir.check_output_path(request.out)
    existing = rundir.inspect(target)
    if existing is None or request.force:
        return
    if existing.kind != "run":
        raise ConfigError(
            f"--out: {target} holds iicontrol {existing.kind} output, not a run; "
            "--force replaces the whole folder, or choose another --out"
        )
    if existing.scenario not in (None, request.scenario.name):
        raise ConfigError(
            f"--out: {target} holds a run of scenario {existing.scenario!r}, not {request.scenario.name!r}; "
            "--force replaces the whole folder, or choose another --out"
        )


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


def write_variant_outputs(
    request: RunRequest, results: dict[str, Result], summary: dict[str, Any], title: str | None = None
) -> None:
    """Write the variant directories, then (holding the lock) merge, rebuild the figures and ``summary.json``.

    Variants of an earlier run in ``request.out`` that are not rerun are kept only when the rest of their
    resolved configuration (``config.toml`` without the keys in which the scenario's own variants differ)
    equals this run's; otherwise the write is refused naming the first differing key. With
    ``request.force`` nothing is kept. The comparison figures and ``summary.json``'s ``variants`` are
    then rebuilt from every variant the new directory holds.

    Raises:
        ConfigError: When kept variants would differ from this run, or a kept variant folder is damaged.

    """
    if request.out is None:
        return

    def complete(tmp: Path, existing: rundir.Existing | None) -> None:
        kept = [] if existing is None or request.force else _kept_variants(existing, results)
        for name in kept:
            _check_kept_variant(request, tmp, existing, name, results)
        for name in kept:
            for rel in sorted(existing.program):
                if rel.startswith(f"{name}/"):
                    rundir.carry_entry(existing.path / rel, tmp / rel)
        everything = {name: load_result(tmp / name) for name in kept} | dict(results)
        everything = dict(sorted(everything.items(), key=lambda item: _variant_rank(request.scenario, item[0])))
        draw_comparison(request.scenario, everything, tmp / "figures", title or request.scenario.name)
        write_json(tmp / "summary.json", summarise(request.scenario.name, everything, _extras(summary)))

    with staged_output(request.out, force=request.force, complete=complete) as tmp:
        for name, res in results.items():
            write_run(res, tmp / name, request.fmt)
        write_json(tmp / "summary.json", summary)


def _extras(summary: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in summary.items() if k not in ("scenario", "variants")}


def _variant_rank(scenario: Scenario, name: str) -> tuple[int, str]:
    names = _full_scenario(scenario).variant_names()
    return (names.index(name) if name in names else len(names), name)


def _full_scenario(scenario: Scenario) -> Scenario:
    """Return the scenario with all its variants (``--controller`` narrows a scenario to one)."""
    from ..scenarios.registry import load_scenario

    try:
        return load_scenario(scenario.path)
    except ConfigError:
        return scenario


def _kept_variants(existing: rundir.Existing, results: Mapping[str, Result]) -> list[str]:
    """Variant folders of ``existing`` (holding the program's ``metrics.json``) that this run does not rewrite."""
    names = {rel.split("/")[0] for rel in existing.program if rel.count("/") == 1 and rel.endswith("/metrics.json")}
    return sorted(n for n in names if n not in results)


def _check_kept_variant(
    request: RunRequest, tmp: Path, existing: rundir.Existing, name: str, results: Mapping[str, Result]
) -> None:
    """Refuse keeping variant ``name`` of ``existing`` when it is damaged or its configuration differs."""
    out = existing.path
    ways = "rerun every variant (no --variant), --force replaces the whole folder, or choose another --out"
    if existing.marker is not None:
        files = {k: v for k, v in existing.marker.get("files", {}).items() if k.startswith(f"{name}/")}
        problem = rundir.verify_files(out, {"files": files})
        if problem:
            raise ConfigError(f"--out: variant {name!r} in {out} is damaged ({problem}); {ways}")
    try:
        load_result(out / name)
        old = _flat(tomllib.loads((out / name / "config.toml").read_text(encoding="utf-8")))
    except (InputFileError, OSError, ValueError) as exc:
        raise ConfigError(f"--out: variant {name!r} in {out} is damaged ({exc}); {ways}") from None
    full = _full_scenario(request.scenario)
    try:
        base_old = _flat(toml_clean(full.validate(name, request.overrides).model_dump(mode="json")))
    except ConfigError:
        raise ConfigError(f"--out: {out} holds variant {name!r}, which {full.name} no longer defines; {ways}") from None
    missing = object()
    for variant in results:
        new = _flat(tomllib.loads((tmp / variant / "config.toml").read_text(encoding="utf-8")))
        base_new = _flat(toml_clean(request.scenario.validate(variant, request.overrides).model_dump(mode="json")))
        own = {k for k in base_old.keys() | base_new.keys() if base_old.get(k, missing) != base_new.get(k, missing)}
        for key in [*new, *(k for k in old if k not in new)]:
            if key in own or new.get(key, missing) == old.get(key, missing):
                continue
            was, now = old.get(key, "(not set)"), new.get(key, "(not set)")
            raise ConfigError(
                f"--out: {out} holds variant {name!r} run with {key} = {was!r}, this run has {key} = {now!r}; "
                f"adding variants needs the same configuration: {ways}"
            )


def _flat(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, Mapping):
            out.update(_flat(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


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
