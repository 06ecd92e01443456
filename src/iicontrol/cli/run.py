"""Commands ``iicontrol list``, ``iicontrol run`` and ``iicontrol show``: scenarios and run directories."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import typer

from ..errors import ConfigError
from .common import console, parse_overrides, print_summary


def list_command() -> None:
    """List the shipped scenarios with their thesis sections and variants."""
    from rich.table import Table

    from ..scenarios.registry import list_scenarios

    table = Table(title="iicontrol scenarios")
    for col in ("name", "thesis", "variants", "description"):
        table.add_column(col)
    for row in list_scenarios():
        table.add_row(row["name"], row["thesis"], row["variants"], row["description"])
    console().print(table)


def run_command(
    scenario: Annotated[
        str, typer.Argument(help="scenario name (see `iicontrol list`) or path to a .toml file")
    ],
    variant: Annotated[str | None, typer.Option("--variant", help="run one variant only")] = None,
    controller: Annotated[
        str | None, typer.Option("--controller", help="alias of --variant for controllers")
    ] = None,
    set_: Annotated[
        list[str] | None, typer.Option("--set", help="dotted.key=value override (TOML literal)")
    ] = None,
    out: Annotated[Path | None, typer.Option("--out", help="output directory (default out/SCENARIO)")] = None,
    fmt: Annotated[str, typer.Option("--format", help="time-series format: parquet, csv or mat")] = "parquet",
) -> None:
    """Run a scenario and write its run directory (docs/model.md, Run directories)."""
    from ..experiments.common import rich_progress
    from ..experiments.registry import run_scenario

    overrides = parse_overrides(set_)
    target = out if out is not None else Path("out") / Path(scenario).stem
    outcome = run_scenario(
        scenario, variant=variant, controller=controller, overrides=overrides, out=target, fmt=fmt,
        progress=rich_progress if sys.stderr.isatty() else None,
    )  # fmt: skip
    print_summary(outcome.summary, title=f"{outcome.name} -> {target}")


def show_command(
    directory: Annotated[Path, typer.Argument(help="a scenario or variant run directory")],
) -> None:
    """Print the metrics table of a scenario directory (summary.json) or variant directory (metrics.json)."""
    summary_path = directory / "summary.json"
    metrics_path = directory / "metrics.json"
    if summary_path.is_file():
        print_summary(json.loads(summary_path.read_text()), title=str(directory))
    elif metrics_path.is_file():
        metrics = json.loads(metrics_path.read_text())
        print_summary({"variants": {directory.name: metrics}}, title=str(directory))
    else:
        raise ConfigError(f"show: {directory} holds neither summary.json nor metrics.json")
