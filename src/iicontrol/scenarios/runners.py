"""Built-in scenario runners. ``variants``: simulate each variant, save it, draw the comparison.

Output layout (SPEC 6.14)::

    DIR/<variant>/config.toml, timeseries.<fmt>, metrics.json, figures/
    DIR/figures/            comparison figure set of the scenario
    DIR/summary.json        variants: name -> status and key metrics

Nothing is written until every variant has been validated and simulated, and
everything is staged under a temporary name and renamed when complete.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..io import ensure_writable_parent, staged_output, write_json
from ..sim.result import Result
from .registry import RunRequest, register_runner

#: Metrics copied into summaries (when present).
KEY_METRICS = (
    "status", "diverged_at", "diverged_reason", "pos_err_max_20_30", "pos_err_rms", "pos_err_rms_after_10",
    "att_err_rms", "effort_tau", "effort_thrust", "tv_tau", "rotor_force_min", "rotor_force_max", "clipped_steps",
    "vel_est_err_mean", "vel_est_err_std", "vel_est_err_rms", "A_star", "amplitude", "l1_condition",
    "H_err_max_150_200", "effort_F_pad", "F_pad_max",
)  # fmt: skip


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
    """``summary.json`` content: scenario name and key metrics per variant."""
    summary: dict[str, Any] = {
        "scenario": name,
        "variants": {v: {k: r.metrics[k] for k in KEY_METRICS if k in r.metrics} for v, r in results.items()},
    }
    if extra:
        summary.update(extra)
    return summary


def simulate_configs(request: RunRequest, configs: dict[str, Any]) -> dict[str, Result]:
    """Simulate validated configurations, batching quadrotor variants that share their ``[sim]``."""
    results: dict[str, Result] = {}
    if request.scenario.plant == "drilling":
        from ..drilling.simulate import simulate_drilling

        for name, cfg in configs.items():
            results[name] = simulate_drilling(cfg, name)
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
            results[name] = res
    return results


def draw_comparison(request: RunRequest, results: dict[str, Result], figures_dir: Path, title: str) -> None:
    """Draw the scenario's comparison figure set into ``figures_dir``."""
    if request.scenario.plant == "drilling":
        from ..drilling.figures import plot_drilling_comparison

        plot_drilling_comparison(results, figures_dir, title)
        return
    from ..plots import sets

    set_name = str(request.scenario.meta.get("figures", "chapter5_comparison"))
    getattr(sets, set_name)(results, figures_dir, title)


def write_variant_outputs(
    request: RunRequest, results: dict[str, Result], summary: dict[str, Any], title: str | None = None
) -> None:
    """Write every variant directory, the comparison figures and ``summary.json`` (staged, atomic)."""
    if request.out is None:
        return
    previous = Path(request.out) / "summary.json"
    if previous.is_file():  # a subset of variants rerun: keep the others' entries
        import json

        try:
            old = json.loads(previous.read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("scenario") == summary.get("scenario") and isinstance(old.get("variants"), dict):
            merged = {k: v for k, v in old["variants"].items() if (Path(request.out) / k).is_dir()}
            merged.update(summary["variants"])
            summary = {**summary, "variants": merged}
    with staged_output(request.out) as tmp:
        for name, res in results.items():
            res.write_into(tmp / name, fmt=request.fmt, figures=True)
        draw_comparison(request, results, tmp / "figures", title or request.scenario.name)
        write_json(tmp / "summary.json", summary)


#: Set by ``iicontrol reproduce`` while it draws its own bar: a factory ``(description, total) -> progress``
#: whose object (same methods as a rich Progress) reports into that bar instead of drawing a second one.
PROGRESS_HOOK: Any = None


def progress_bar(enabled: bool, description: str, total: int):
    """Return a rich progress bar (transient), the reproduce bar's adapter (:data:`PROGRESS_HOOK`), or a no-op."""
    if PROGRESS_HOOK is not None:
        return PROGRESS_HOOK(description, total)
    if not enabled:
        return _NoProgress()
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    prog = Progress(
        TextColumn("[bold]{task.description}"), BarColumn(), TextColumn("{task.completed}/{task.total}"),
        TimeElapsedColumn(), TimeRemainingColumn(), transient=True,
    )  # fmt: skip
    prog.task_total = total
    prog.task_description = description
    return prog


class _NoProgress:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def add_task(self, *args, **kwargs):
        return 0

    def update(self, *args, **kwargs):
        pass

    def advance(self, *args, **kwargs):
        pass


@register_runner("variants")
def run_variants(request: RunRequest) -> ScenarioOutcome:
    """Run each requested variant, save it and draw the comparison figures."""
    scn = request.scenario
    configs = {v: scn.validate(v, request.overrides) for v in request.variants}
    if request.out is not None:
        ensure_writable_parent(Path(request.out))
    results: dict[str, Result] = {}
    with progress_bar(request.progress, scn.name, len(configs)) as prog:
        task = prog.add_task(scn.name, total=len(configs))
        for name, cfg in configs.items():
            prog.update(task, description=f"{scn.name} / {name}")
            results.update(simulate_configs(request, {name: cfg}))
            prog.advance(task)
    summary = summarise(scn.name, results)
    write_variant_outputs(request, results, summary)
    return ScenarioOutcome(scn.name, results=results, summary=summary, out=request.out)
