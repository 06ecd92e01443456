"""What every command shares: parsing ``--set``, formatting values and tables, errors and exit codes.

Exit codes (docs/errors.md): 0 success; 1 a run that could not finish (failed sweep chunks,
scenarios that could not run; finished work is kept), an operating-system error (disk full) or
an internal error (one line naming the file that holds the full traceback); 2 bad input
(unknown scenario, variant, controller or key, out-of-range value, unreadable input file,
unwritable directory: one ``error:`` line naming the problem and the allowed values, nothing
half-written); 130 interrupted (Ctrl-C: one line saying what was kept).
"""

from __future__ import annotations

import functools
import os
import sys
from pathlib import Path
from typing import Any

import click
import typer
import typer.main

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


def print_summary(summary: dict[str, Any], title: str, plant: str | None = None) -> None:
    """Print a ``summary.json``: metrics as rows with their units, variants as columns, then its other scalar entries.

    Args:
        summary: The ``summary.json`` content.
        title: Table title.
        plant: ``quadrotor`` or ``drilling`` (units of docs/quantities.md); None: the first plant that
            declares a metric.

    """
    from rich.table import Table

    from ..report.quantities import unit_of

    variants = summary.get("variants", {})
    keys: list[str] = []
    for metrics in variants.values():
        for k in metrics:
            if k not in keys:
                keys.append(k)
    table = Table(title=title)
    table.add_column("metric")
    table.add_column("unit")
    for name in variants:
        table.add_column(name)
    for k in keys:
        table.add_row(k, unit_of(k, plant), *[format_value(m.get(k)) for m in variants.values()])
    out = console()
    out.print(table)
    for key, value in summary.items():
        if key not in ("variants", "scenario") and not isinstance(value, (dict, list)):
            unit = unit_of(key, plant) if value is not None and not isinstance(value, (bool, str)) else ""
            out.print(f"{key}: {format_value(value)}" + (f" {unit}" if unit else ""))


INTERRUPTED_MESSAGE = (
    "interrupted: the output folder keeps its previous complete state; nothing partial was published"
)
"""What Ctrl-C prints (every writer publishes a folder or file by one rename, so this holds for each command)."""


def one_line(text: object) -> str:
    """Return the message of an error on one line (line breaks become ``; ``)."""
    return "; ".join(part.strip() for part in str(text).splitlines() if part.strip())


def run_app(app: typer.Typer, argv: list[str] | None) -> int:
    """Run the typer application; turn every error into one line on stderr and an exit code.

    Bad input (:class:`~iicontrol.errors.ConfigError`, a usage error) gives exit code 2,
    Ctrl-C 130 (:data:`INTERRUPTED_MESSAGE`), an operating-system error 1, and any other
    exception 1 with the path of a file holding its full traceback (:func:`write_traceback`).
    """
    command = _click_command(app)
    args = list(sys.argv[1:] if argv is None else argv)
    try:
        with command.make_context("iicontrol", args) as ctx:
            result = command.invoke(ctx)
    except (typer.Exit, click.exceptions.Exit) as exc:
        return exc.exit_code
    except (KeyboardInterrupt, typer.Abort, click.exceptions.Abort):
        print(INTERRUPTED_MESSAGE, file=sys.stderr)
        return EXIT_INTERRUPTED
    except ConfigError as exc:
        print(f"error: {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except click.ClickException as exc:
        exc.show()
        return EXIT_BAD_INPUT if isinstance(exc, click.UsageError) else exc.exit_code
    except typer.TyperException as exc:  # typer >= 0.2x raises its own (vendored) click exceptions
        if hasattr(exc, "show"):
            exc.show()
        else:
            print(f"error: {one_line(exc)}", file=sys.stderr)
        return int(getattr(exc, "exit_code", EXIT_BAD_INPUT))
    except BrokenPipeError:  # the reader of stdout went away (``iicontrol list | head``)
        return EXIT_FAILED
    except OSError as exc:
        where = f": {exc.filename}" if exc.filename else ""
        print(f"error: {exc.strerror or one_line(exc)}{where}; {_traceback_note(exc)}", file=sys.stderr)
        return EXIT_FAILED
    except Exception as exc:
        print(f"internal error: {type(exc).__name__}: {one_line(exc)}; {_traceback_note(exc)}", file=sys.stderr)
        return EXIT_FAILED
    return result if isinstance(result, int) else EXIT_OK


@functools.cache
def _click_command(app: typer.Typer) -> Any:
    """Return the click command typer builds from ``app``, built once per process (it inspects every signature)."""
    return typer.main.get_command(app)


def write_traceback(exc: BaseException) -> Path | None:
    """Write the full traceback of ``exc`` to a new file in the log folder; return its path (None if impossible).

    The log folder is ``$XDG_CACHE_HOME/iicontrol/logs`` (default ``~/.cache/iicontrol/logs``),
    or a private folder in the temporary directory when that cannot be written
    (:func:`iicontrol.compile_cache.writable_folder`).
    """
    import tempfile
    import time
    import traceback

    from ..compile_cache import CACHE_ROOT, writable_folder
    from ..version import __version__

    try:
        folder = writable_folder(CACHE_ROOT / "logs", "logs")
        fd, name = tempfile.mkstemp(prefix=time.strftime("traceback-%Y%m%d-%H%M%S-"), suffix=".txt", dir=folder)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(f"iicontrol {__version__}, python {sys.version.split()[0]}\n")
            fh.write(f"command: iicontrol {' '.join(sys.argv[1:])}\n\n")
            fh.write("".join(traceback.format_exception(exc)))
        return Path(name)
    except OSError:
        return None


def _traceback_note(exc: BaseException) -> str:
    path = write_traceback(exc)
    return f"full traceback in {path}" if path is not None else "the traceback could not be written"
