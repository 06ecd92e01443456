"""Command line: ``iicontrol list | run | show | ...``. Parses arguments and dispatches to the API.

Bad input (unknown scenario, variant, controller or key; out-of-range value;
unwritable directory) prints one line naming the problem and the allowed
values and exits with code 2; nothing is left half-written.
"""

from __future__ import annotations

import importlib
import importlib.util
import json
import sys
from pathlib import Path
from typing import Annotated

import click
import typer

from .errors import ConfigError

app = typer.Typer(
    name="iicontrol",
    help="I&I control, observers and adaptive control for quadrotors and directional drilling.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

#: Modules that add further commands with ``register(app)`` (each optional).
COMMAND_MODULES = ("cli_robustness", "cli_adaptive", "cli_observers", "cli_reproduce", "cli_drilling")


def _console(stderr: bool = False):
    from rich.console import Console

    return Console(stderr=stderr)


def parse_overrides(items: list[str] | None) -> dict:
    """``["a.b=1", ...]`` -> ``{"a.b": 1}`` with TOML-literal values."""
    from .quadrotor.config import parse_assignment

    return dict(parse_assignment(item) for item in items or [])


@app.command("list")
def list_command() -> None:
    """List the shipped scenarios with their thesis sections and variants."""
    from rich.table import Table

    from .api import list_scenarios

    table = Table(title="iicontrol scenarios")
    for col in ("name", "thesis", "variants", "description"):
        table.add_column(col)
    for row in list_scenarios():
        table.add_row(row["name"], row["thesis"], row["variants"], row["description"])
    _console().print(table)


@app.command("run")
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
    """Run a scenario and write its run directory (SPEC 6.14)."""
    from .api import run_scenario

    overrides = parse_overrides(set_)
    target = out if out is not None else Path("out") / Path(scenario).stem
    outcome = run_scenario(
        scenario, variant=variant, controller=controller, overrides=overrides, out=target, fmt=fmt,
        progress=sys.stderr.isatty(),
    )  # fmt: skip
    _print_summary(outcome.summary, title=f"{outcome.name} -> {target}")


def _fmt(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return "" if value is None else str(value)


def _print_summary(summary: dict, title: str) -> None:
    """Metrics as rows, variants as columns."""
    from rich.table import Table

    variants = summary.get("variants", {})
    keys: list[str] = []
    for metrics in variants.values():
        for k in metrics:
            if k not in keys:
                keys.append(k)
    table = Table(title=title)
    table.add_column("metric")
    for name in variants:
        table.add_column(name)
    for k in keys:
        table.add_row(k, *[_fmt(m.get(k)) for m in variants.values()])
    console = _console()
    console.print(table)
    for key, value in summary.items():
        if key not in ("variants", "scenario") and not isinstance(value, (dict, list)):
            console.print(f"{key}: {_fmt(value)}")


@app.command("show")
def show_command(
    directory: Annotated[Path, typer.Argument(help="a scenario or variant run directory")],
) -> None:
    """Print the metrics table of a scenario directory (summary.json) or variant directory (metrics.json)."""
    summary_path = directory / "summary.json"
    metrics_path = directory / "metrics.json"
    if summary_path.is_file():
        _print_summary(json.loads(summary_path.read_text()), title=str(directory))
    elif metrics_path.is_file():
        metrics = json.loads(metrics_path.read_text())
        _print_summary({"variants": {directory.name: metrics}}, title=str(directory))
    else:
        raise ConfigError(f"show: {directory} holds neither summary.json nor metrics.json")


def _register_extensions() -> None:
    for name in COMMAND_MODULES:
        full = f"{__package__}.{name}"
        if importlib.util.find_spec(full) is not None:
            importlib.import_module(full).register(app)


_register_extensions()


def main(argv: list[str] | None = None) -> int:
    """Entry point: run the CLI, turning configuration errors into one line and exit code 2."""
    try:
        result = app(args=argv, standalone_mode=False)
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.exceptions.Abort:
        print("aborted", file=sys.stderr)
        return 130
    except click.ClickException as exc:
        exc.show()
        return 2 if isinstance(exc, click.UsageError) else exc.exit_code
    except typer.TyperException as exc:  # typer >= 0.2x raises its own (vendored) click exceptions
        if hasattr(exc, "show"):
            exc.show()
        else:
            print(f"error: {exc}", file=sys.stderr)
        return int(getattr(exc, "exit_code", 2))
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return result if isinstance(result, int) else 0


if __name__ == "__main__":
    sys.exit(main())


def entry() -> None:
    """Console-script entry point."""
    sys.exit(main())
