"""Command line: ``iicontrol list | run | show | bound | sweep | l1-check | reproduce | report``.

Each command group is one module (:mod:`.run`, :mod:`.show`, :mod:`.robustness`,
:mod:`.adaptive`, :mod:`.reproduce`) of plain functions; this module registers them on the typer
application, in the order ``iicontrol --help`` lists them. Shared formatting, error
handling and exit codes are in :mod:`.common`: bad input prints one line naming the
problem and the allowed values and exits with code 2; nothing is left half-written; an
internal error prints one line and the file holding its traceback (exit code 1); Ctrl-C
exits with code 130 (docs/errors.md).
"""

from __future__ import annotations

import sys
from typing import Annotated

import typer

from ..version import __version__
from . import adaptive, plot, reproduce, robustness, run, show, tune
from .common import run_app
from .compile_notice import compile_notice

app = typer.Typer(
    name="iicontrol",
    help="I&I control, observers and adaptive control for quadrotors and directional drilling.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _print_version(value: bool) -> None:
    if value:
        typer.echo(f"iicontrol {__version__}")
        raise typer.Exit()


@app.callback()
def _options(
    version: Annotated[
        bool, typer.Option("--version", callback=_print_version, is_eager=True, help="print the version and exit")
    ] = False,
) -> None:
    """Options before the command (``iicontrol --version``)."""


app.command("list")(run.list_command)
app.command("run")(run.run_command)
app.command("show")(show.show_command)
app.command("bound")(robustness.bound_command)
app.command("sweep")(robustness.sweep_command)
app.command("l1-check")(adaptive.l1_check_command)
app.command("reproduce")(reproduce.reproduce_command)
app.command("report")(reproduce.report_command)
app.command("tune")(tune.tune_command)
app.command("plot")(plot.plot_command)
app.command("animate")(plot.animate_command)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI, turning configuration errors into one line and exit code 2; return the exit code."""
    with compile_notice():
        return run_app(app, argv)


def entry() -> None:
    """Console-script entry point."""
    sys.exit(main())
