"""Command ``iicontrol tune``: gain tuning on the batch engine (docs/tuning.md)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .common import EXIT_FAILED, console, format_value, parse_overrides


def _limits(items: list[str] | None) -> dict[str, float]:
    out: dict[str, float] = {}
    for item in items or []:
        key, _, value = item.partition("=")
        try:
            out[key.strip()] = float(value)
        except ValueError:
            raise ConfigError(f"--max {item}: expected NAME=LIMIT, e.g. observer_settling_time=0.6") from None
    return out


def tune_command(
    scenario: Annotated[str, typer.Argument(help="scenario name or path to a .toml file")],
    param: Annotated[
        list[str] | None,
        typer.Option("--param", help="key=low:high[:log] or key=decade (one decade either side, log); repeat"),
    ] = None,
    variant: Annotated[str | None, typer.Option("--variant", help="variant to tune (default the first)")] = None,
    objective: Annotated[
        list[str] | None,
        typer.Option("--objective", help="metric to minimise (default pos_err_rms); twice for a Pareto front"),
    ] = None,
    budget: Annotated[int, typer.Option("--budget", help="candidates to evaluate")] = 200,
    seed: Annotated[int, typer.Option("--seed", help="optimiser seed")] = 0,
    robust: Annotated[
        str | None, typer.Option("--robust", help="mean:N, worst:N or cvar:ALPHA:N over N seeds (default one seed)")
    ] = None,
    horizon: Annotated[
        float | None, typer.Option("--horizon", help="tuning runs' duration, s (checks at full length)")
    ] = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="dotted.key=value applied to every run")] = None,
    holdout_set: Annotated[
        list[str] | None, typer.Option("--holdout-set", help="dotted.key=value of the held-out trajectory")
    ] = None,
    holdout_seeds: Annotated[int, typer.Option("--holdout-seeds", help="held-out seeds of the checks")] = 3,
    max_: Annotated[
        list[str] | None, typer.Option("--max", help="constraint NAME=LIMIT (observer_settling_time=0.6)")
    ] = None,
    executor: Annotated[str, typer.Option("--executor", help="local or dask")] = "local",
    scheduler: Annotated[
        str | None, typer.Option("--scheduler", help="Dask scheduler address (default: a LocalCluster)")
    ] = None,
    workers: Annotated[int | None, typer.Option("--workers", help="LocalCluster workers (default: CPUs)")] = None,
    chunk_size: Annotated[int, typer.Option("--chunk-size", help="runs per chunk")] = 64,
    out: Annotated[Path | None, typer.Option("--out", help="tuning directory (default out/SCENARIO-tune)")] = None,
    no_run: Annotated[bool, typer.Option("--no-run", help="do not simulate the tuned scenario at full length")] = False,
) -> None:
    """Tune gains on a scenario's metric (docs/tuning.md); writes DIR/tuned.toml for `iicontrol run`; resumable."""
    from ..errors import SimulationError
    from ..experiments.tune_output import TUNED_SCENARIO, tune

    target = out if out is not None else Path("out") / f"{Path(scenario).stem}-tune"
    holdout = parse_overrides(holdout_set) if holdout_set else None
    bar = _RunBar() if sys.stderr.isatty() else None
    try:
        with bar or _Quiet():
            outcome = tune(
                scenario, param or [], variant=variant, objectives=objective or ["pos_err_rms"], budget=budget,
                seed=seed, robust=robust, horizon=horizon, overrides=parse_overrides(set_), holdout=holdout,
                holdout_seeds=holdout_seeds, limits=_limits(max_), out=target, executor=executor,
                scheduler=scheduler, workers=workers, chunk_size=chunk_size, run=not no_run,
                on_runs=bar.advance if bar is not None else None,
            )  # fmt: skip
    except SimulationError as exc:  # no feasible candidate, or chunks that could not run (kept for resume)
        print(f"error: {exc}", file=sys.stderr)
        raise typer.Exit(EXIT_FAILED) from None
    _print(outcome, target / TUNED_SCENARIO)


class _Quiet:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


class _RunBar:
    """A rich bar counting runs (the total grows with the checks)."""

    def __init__(self) -> None:
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self.bar = Progress(TextColumn("[bold]tune"), BarColumn(), MofNCompleteColumn(), TextColumn("runs"),
                            TimeElapsedColumn(), console=Console(stderr=True), transient=True)  # fmt: skip
        self.task = self.bar.add_task("tune", total=None)

    def __enter__(self):
        self.bar.__enter__()
        return self

    def __exit__(self, *exc):
        return self.bar.__exit__(*exc)

    def advance(self, n: int) -> None:
        self.bar.advance(self.task, n)


def _print(outcome, tuned: Path) -> None:
    from rich.table import Table

    plan = outcome.plan
    screen = console()
    table = Table(title=f"tune {plan.scenario.name}/{plan.variant} ({plan.optimiser}) -> {tuned}")
    table.add_column("value")
    table.add_column("scenario")
    table.add_column("tuned")
    for name, default in zip(plan.space.names, plan.space.defaults, strict=True):
        table.add_row(name, format_value(default), format_value(outcome.best[name]))
    for check, entry in outcome.checks.items():
        for obj in plan.objectives:
            default = entry.get("default", {})
            table.add_row(f"{obj} ({check})", _cell(default, obj), _cell(entry["tuned"], obj))
    screen.print(table)
    s = outcome.summary()
    rate = s["evaluations_per_second"]
    screen.print(
        f"{s['evaluations']} candidates ({s['feasible']} feasible), {s['runs_simulated']} runs simulated, "
        f"{s['runs_reused']} reused; {s['wall_seconds']:.1f} s" + (f", {rate:.1f} runs/s" if rate else "")
    )
    screen.print(f"run it: iicontrol run {tuned}")


def _cell(entry, obj: str) -> str:
    if not entry:
        return ""
    if not entry.get("feasible", True):
        return "infeasible"
    return format_value(entry.get("objectives", {}).get(obj))
