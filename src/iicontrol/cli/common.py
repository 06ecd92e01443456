"""What every command shares: parsing ``--set``, formatting values and tables, errors and exit codes.

Exit codes: 0 success; 1 a run that could not finish (failed sweep chunks, scenarios that
could not run; finished work is kept); 2 bad input (unknown scenario, variant, controller or
key, out-of-range value, unwritable directory: one ``error:`` line naming the problem and the
allowed values, nothing half-written); 130 interrupted.
"""

from __future__ import annotations

import sys
from typing import Any

import click
import typer

from ..errors import ConfigError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def console(stderr: bool = False) -> Any:
    """Return a rich console on stdout (or stderr)."""
    from rich.console import Console

    return Console(stderr=stderr)


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    """``["a.b=1", ...]`` -> ``{"a.b": 1}`` with TOML-literal values."""
    from ..overrides import parse_assignment

    return dict(parse_assignment(item) for item in items or [])


def format_value(value: Any, *, digits: int = 4, missing: str = "", yes_no: bool = False) -> str:
    """Format a value for a table cell.

    Args:
        value: A number, bool, None, string or (nested) list.
        digits: Significant digits of floats.
        missing: Text for None.
        yes_no: Write bools as ``yes``/``no`` (else ``True``/``False``).

    """
    if value is None:
        return missing
    if isinstance(value, bool):
        return ("yes" if value else "no") if yes_no else str(value)
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v, digits=digits, missing=missing, yes_no=yes_no) for v in value) + "]"
    return str(value)


def print_summary(summary: dict[str, Any], title: str) -> None:
    """Print a ``summary.json``: metrics as rows, variants as columns, then its other scalar entries."""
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
        table.add_row(k, *[format_value(m.get(k)) for m in variants.values()])
    out = console()
    out.print(table)
    for key, value in summary.items():
        if key not in ("variants", "scenario") and not isinstance(value, (dict, list)):
            out.print(f"{key}: {format_value(value)}")


def run_app(app: typer.Typer, argv: list[str] | None) -> int:
    """Run the typer application; turn errors into one line on stderr and an exit code."""
    try:
        result = app(args=argv, standalone_mode=False)
    except click.exceptions.Exit as exc:
        return exc.exit_code
    except click.exceptions.Abort:
        print("aborted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except click.ClickException as exc:
        exc.show()
        return EXIT_BAD_INPUT if isinstance(exc, click.UsageError) else exc.exit_code
    except typer.TyperException as exc:  # typer >= 0.2x raises its own (vendored) click exceptions
        if hasattr(exc, "show"):
            exc.show()
        else:
            print(f"error: {exc}", file=sys.stderr)
        return int(getattr(exc, "exit_code", EXIT_BAD_INPUT))
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return result if isinstance(result, int) else EXIT_OK
