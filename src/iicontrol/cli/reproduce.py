"""Commands ``iicontrol reproduce`` and ``iicontrol report``: the whole thesis and its report.

``reproduce`` runs every shipped scenario (or the chapters and scenarios asked for)
into ``--out`` and writes ``summary.csv``, ``summary.md`` and ``report.html``; it exits
0 when every scenario ran (diverged runs are results), 1 when some scenario could not
run (its row says why), 2 on bad arguments. ``report OUT`` rebuilds ``OUT/report.html``
from existing outputs.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ..errors import ConfigError
from .common import EXIT_FAILED, EXIT_OK, console, parse_overrides

if TYPE_CHECKING:
    from ..experiments.reproduce import ReproduceOutcome


def reproduce_command(
    chapters: Annotated[
        str | None,
        typer.Option("--chapters", help="comma-separated thesis chapters, e.g. 5,6 (default: 5,6,7,8)"),
    ] = None,
    out: Annotated[Path, typer.Option("--out", help="output directory")] = Path("out"),
    jobs: Annotated[int, typer.Option("--jobs", help="scenarios run at once (process pool)")] = 1,
    force: Annotated[
        bool, typer.Option("--force", help="rerun scenarios whose inputs are unchanged")
    ] = False,
    scenario: Annotated[
        list[str] | None, typer.Option("--scenario", help="run only this scenario (repeatable)")
    ] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="dotted.key=value override for every scenario")
    ] = None,
    fmt: Annotated[
        str, typer.Option("--format", help="time-series format: parquet, csv or mat")
    ] = "parquet",
    no_report: Annotated[bool, typer.Option("--no-report", help="skip report.html")] = False,
    tune_budget: Annotated[
        int | None,
        typer.Option("--tune-budget", help="candidates per controller of the each-tuned step (default 48; 0: none)"),
    ] = None,
) -> int:
    """Run every thesis scenario (docs/model.md, Thesis experiments); write summary.csv, summary.md and report.html."""
    from ..experiments.reproduce import reproduce

    interactive = sys.stderr.isatty()

    def log(line: str) -> None:
        if not interactive:
            print(f"reproduce: {line}", file=sys.stderr, flush=True)

    outcome = reproduce(
        out, chapters=chapters, scenarios=scenario, jobs=jobs, force=force,
        overrides=parse_overrides(set_),
        fmt=fmt, progress=interactive, report=not no_report, on_event=log,
        tune_budget=_tune_budget(tune_budget),
    )  # fmt: skip
    _print_outcome(outcome)
    return EXIT_FAILED if outcome.failed else EXIT_OK


def _tune_budget(value: int | None) -> int:
    from ..experiments.tuning import DEFAULT_BUDGET, MIN_BUDGET

    if value is None:
        return DEFAULT_BUDGET
    if value != 0 and value < MIN_BUDGET:
        raise ConfigError(f"--tune-budget: must be 0 (no tuning) or at least {MIN_BUDGET} candidates (got {value})")
    return value


def report_command(
    out: Annotated[Path, typer.Argument(help="output directory of `iicontrol reproduce`")],
    output: Annotated[
        Path | None, typer.Option("--output", help="report file (default OUT/report.html)")
    ] = None,
    static: Annotated[
        bool, typer.Option("--static", help="static figures only (no plotly 3D view)")
    ] = False,
) -> None:
    """Rebuild OUT/report.html from the scenario outputs under OUT."""
    from ..report.builder import build_report
    from ..report.collect import collect_outputs

    if not out.is_dir():
        raise ConfigError(f"report: {out} is not a directory")
    if not collect_outputs(out):
        raise ConfigError(
            f"report: {out} holds no scenario outputs (no */summary.json or */table.parquet)"
        )
    path = build_report(out, output, interactive=False if static else None)
    print(f"report: {path}")


def _print_outcome(outcome: ReproduceOutcome) -> None:
    """Print one row per scenario (state, wall time, run statuses) and the files written."""
    from rich.table import Table

    table = Table(title=f"iicontrol reproduce -> {outcome.out} ({outcome.wall_s:.0f} s)")
    for col in ("scenario", "chapter", "state", "wall_s", "runs"):
        table.add_column(col)
    statuses: dict[str, list[str]] = {}
    for row in outcome.rows:
        statuses.setdefault(str(row["scenario"]), []).append(str(row.get("status")))
    for run in outcome.runs:
        wall = "" if run.wall_s is None else f"{run.wall_s:.1f}"
        state = run.state if run.error is None else f"error: {run.error}"
        got = statuses.get(run.name, [])
        summary = ", ".join(f"{got.count(s)} {s}" for s in sorted(set(got)))
        table.add_row(run.name, str(run.chapter or ""), state, wall, summary)
    screen = console()
    screen.print(table)
    for name in ("summary.csv", "summary.md", "report.html"):
        path = outcome.out / name
        if path.exists():
            screen.print(f"wrote {path}")
    if outcome.failed:
        screen.print(
            f"[red]{len(outcome.failed)} scenario(s) could not run; see {outcome.out / 'errors.txt'}[/red]"
        )
