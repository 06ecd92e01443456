"""Command line: ``iicontrol list | run | show | bound | sweep | l1-check | reproduce | report``.

Each command group is one module (:mod:`.run`, :mod:`.robustness`, :mod:`.adaptive`,
:mod:`.reproduce`) of plain functions; this module registers them on the typer
application, in the order ``iicontrol --help`` lists them. Shared formatting, error
handling and exit codes are in :mod:`.common`: bad input prints one line naming the
problem and the allowed values and exits with code 2; nothing is left half-written.
"""

from __future__ import annotations

import sys

import typer

from . import adaptive, reproduce, robustness, run
from .common import run_app
from .compile_notice import compile_notice

app = typer.Typer(
    name="iicontrol",
    help="I&I control, observers and adaptive control for quadrotors and directional drilling.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

app.command("list")(run.list_command)
app.command("run")(run.run_command)
app.command("show")(run.show_command)
app.command("bound")(robustness.bound_command)
app.command("sweep")(robustness.sweep_command)
app.command("l1-check")(adaptive.l1_check_command)
app.command("reproduce")(reproduce.reproduce_command)
app.command("report")(reproduce.report_command)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI, turning configuration errors into one line and exit code 2; return the exit code."""
    with compile_notice():
        return run_app(app, argv)


def entry() -> None:
    """Console-script entry point."""
    sys.exit(main())
