"""Commands ``iicontrol list`` and ``iicontrol run``: the shipped scenarios, and running one into a run directory.

``list`` never shortens a name: the name and variant columns (one variant a line) are as wide
as their longest entry and the thesis and description columns wrap (``--plain`` prints one
tab-separated line per scenario).
``show`` is in :mod:`.show`.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from .common import console, parse_overrides, print_summary


def list_command(
    plain: Annotated[
        bool, typer.Option("--plain", help="one tab-separated line per scenario: name, thesis, variants, description")
    ] = False,
) -> None:
    """List the shipped scenarios with their thesis sections and variants (names are never shortened)."""
    from rich.table import Table

    from ..scenarios.registry import list_scenarios

    rows = list_scenarios()
    if plain:
        for row in rows:
            print("\t".join(row[col] for col in ("name", "thesis", "variants", "description")))
        return
    variants = [row["variants"].split(", ") for row in rows]
    table = Table(title="iicontrol scenarios", padding=(0, 1))
    table.add_column("name", no_wrap=True, min_width=max((len(row["name"]) for row in rows), default=4))
    table.add_column("variants", no_wrap=True, min_width=max((len(v) for names in variants for v in names), default=8))
    table.add_column("thesis", ratio=1)
    table.add_column("description", ratio=3)
    for row, names in zip(rows, variants, strict=True):
        table.add_row(row["name"], "\n".join(names), row["thesis"], row["description"])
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
    force: Annotated[
        bool, typer.Option("--force", help="replace the whole output directory (docs/run-directories.md)")
    ] = False,
) -> None:
    """Run a scenario and write its run directory (docs/model.md, Run directories)."""
    from ..experiments.common import rich_progress
    from ..experiments.registry import run_scenario

    overrides = parse_overrides(set_)
    target = out if out is not None else Path("out") / Path(scenario).stem
    outcome = run_scenario(
        scenario, variant=variant, controller=controller, overrides=overrides, out=target, fmt=fmt,
        progress=rich_progress if sys.stderr.isatty() else None, force=force,
    )  # fmt: skip
    from ..report.quantities import plant_of_config

    plant = next((plant_of_config(r.config) for r in outcome.results.values()), None)
    print_summary(outcome.summary, title=f"{outcome.name} -> {target}", plant=plant)

