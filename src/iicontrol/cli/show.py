"""Command ``iicontrol show``: the metrics of a run directory, or the summary of a sweep folder.

``show DIR`` reads, in this order, a sweep folder's ``sweep.json`` (and its ``results.parquet``
once the sweep is complete), a scenario directory's ``summary.json`` or a variant directory's
``metrics.json``. Every file is checked before it is printed: one that cannot be read, is not
UTF-8, is not valid JSON (truncated by a killed writer) or Parquet, or has the wrong shape is a
one-line error naming the file (:class:`~iicontrol.errors.InputFileError`, exit code 2).
"""

from __future__ import annotations

import json
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import ConfigError, InputFileError
from .common import console, format_value, print_summary

SWEEP_MANIFEST = "sweep.json"
SWEEP_RESULTS = "results.parquet"
SWEEP_COLUMNS = ("variant", "stable", "status")
"""Columns of a sweep's ``results.parquet`` that ``show`` summarises."""
RERUN = "the file is truncated or corrupt: rerun the command that wrote it"


def show_command(
    directory: Annotated[Path, typer.Argument(help="a scenario or variant run directory, or a sweep folder")],
) -> None:
    """Print the metrics of a run directory (summary.json, metrics.json) or the summary of a sweep folder."""
    if not directory.exists():
        raise ConfigError(f"show: {directory} does not exist")
    if not directory.is_dir():
        raise ConfigError(f"show: {directory} is not a directory (give a run directory or a sweep folder)")
    if (directory / SWEEP_MANIFEST).is_file():
        show_sweep(directory)
        return
    from ..report.quantities import plant_of_config

    summary_path = directory / "summary.json"
    metrics_path = directory / "metrics.json"
    configs = [directory / "config.toml", *sorted(directory.glob("*/config.toml"))]
    plant = next((plant_of_config(read_toml(c)) for c in configs if c.is_file()), None)
    if summary_path.is_file():
        summary = read_json(summary_path)
        check_summary(summary, summary_path)
        print_summary(summary, title=str(directory), plant=plant)
    elif metrics_path.is_file():
        metrics = read_json(metrics_path)
        check_metrics(metrics, metrics_path)
        print_summary({"variants": {directory.name: metrics}}, title=str(directory), plant=plant)
    else:
        raise ConfigError(f"show: {directory} holds neither summary.json nor metrics.json")


def _read_text(path: Path) -> str:
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise InputFileError(f"show: cannot read {path}: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"show: {path} is not UTF-8 text (byte {exc.start}); {RERUN}") from None


def read_json(path: Path) -> Any:
    """Parse a JSON file written by iicontrol.

    Raises:
        InputFileError: Naming the file, when it cannot be read, is not UTF-8 or not valid JSON.

    """
    try:
        return json.loads(_read_text(path))
    except json.JSONDecodeError as exc:
        raise InputFileError(
            f"show: {path} is not valid JSON ({exc.msg} at line {exc.lineno}, column {exc.colno}); {RERUN}"
        ) from None


def read_toml(path: Path) -> dict[str, Any]:
    """Parse a TOML file written by iicontrol (``config.toml``).

    Raises:
        InputFileError: Naming the file, when it cannot be read, is not UTF-8 or not valid TOML.

    """
    try:
        return tomllib.loads(_read_text(path))
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError(f"show: {path} is not valid TOML ({exc}); {RERUN}") from None


def _is_value(value: Any) -> bool:
    """Tell whether ``value`` is a metric value: a number, string, boolean, null or a (nested) list of them."""
    if isinstance(value, list):
        return all(_is_value(v) for v in value)
    return value is None or isinstance(value, (bool, int, float, str))


def check_metrics(metrics: Any, path: Path, where: str = "") -> None:
    """Check the shape of a ``metrics.json``: an object of metric name -> value (number, string, list, null).

    Raises:
        InputFileError: Naming the file and the first entry of the wrong shape.

    """
    if not isinstance(metrics, dict):
        raise InputFileError(
            f"show: {path}{where}: expected an object of metric name -> value (got {type(metrics).__name__}); {RERUN}"
        )
    for name, value in metrics.items():
        if not _is_value(value):
            raise InputFileError(
                f"show: {path}{where}: metric {name!r} is a {type(value).__name__}, not a number, string or list; "
                + RERUN
            )


def check_summary(summary: Any, path: Path) -> None:
    """Check the shape of a ``summary.json``: an object whose ``variants`` maps variant names to metrics.

    Raises:
        InputFileError: Naming the file and what is missing or of the wrong shape.

    """
    if not isinstance(summary, dict):
        raise InputFileError(f"show: {path}: expected a JSON object (got {type(summary).__name__}); {RERUN}")
    variants = summary.get("variants")
    if not isinstance(variants, dict):
        raise InputFileError(f"show: {path}: expected 'variants', an object of variant -> metrics; {RERUN}")
    for name, metrics in variants.items():
        check_metrics(metrics, path, where=f" variant {name!r}")


def show_sweep(directory: Path) -> None:
    """Print a sweep folder: its definition and status, and per variant the runs, stable and diverged ones.

    Raises:
        InputFileError: When ``sweep.json`` or ``results.parquet`` is unreadable or of the wrong shape.

    """
    manifest_path = directory / SWEEP_MANIFEST
    manifest = read_json(manifest_path)
    if not isinstance(manifest, dict) or not isinstance(manifest.get("grid", []), list):
        raise InputFileError(f"show: {manifest_path}: expected a JSON object with the sweep's definition; {RERUN}")
    screen = console()
    status = str(manifest.get("status", "unknown"))
    screen.print(
        f"sweep of {manifest.get('scenario', '?')} in {directory}: {status}, {format_value(manifest.get('runs'))} runs"
        f" in {format_value(manifest.get('chunks'))} chunks, seeds per point {format_value(manifest.get('seeds'))}"
    )
    for axis in manifest.get("grid", []):
        if isinstance(axis, Mapping) and isinstance(axis.get("values"), list):
            values = axis["values"]
            screen.print(f"  grid {axis.get('key')}: {len(values)} values, {format_value(values)}")
    for key, value in (manifest.get("overrides") or {}).items():
        screen.print(f"  set {key} = {format_value(value)}")
    results = directory / SWEEP_RESULTS
    if status != "complete" or not results.is_file():
        chunks = len(list((directory / "chunks").glob("chunk-*.parquet")))
        screen.print(
            f"incomplete: {chunks} chunk files so far, no {SWEEP_RESULTS} yet; rerun the same "
            "`iicontrol sweep` command to resume"
        )
        return
    table = _read_results(results)
    from rich.table import Table

    summary = Table(title=f"sweep results: {results}")
    for col in ("variant", "runs", "stable", "diverged"):
        summary.add_column(col)
    for name, rows in table.groupby("variant", sort=False):
        diverged = int((rows["status"] == "diverged").sum())
        summary.add_row(str(name), str(len(rows)), str(int(rows["stable"].sum())), str(diverged))
    screen.print(summary)


def _read_results(path: Path):
    """Read a sweep's ``results.parquet`` (pandas DataFrame), checking its columns."""
    import pandas as pd

    try:
        table = pd.read_parquet(path)
    except (OSError, ValueError) as exc:
        raise InputFileError(f"show: {path} is not a readable Parquet table ({exc}); {RERUN}") from None
    missing = [c for c in SWEEP_COLUMNS if c not in table.columns]
    if missing:
        raise InputFileError(f"show: {path} lacks the columns {', '.join(missing)}; {RERUN}")
    return table
