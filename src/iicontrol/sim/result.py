"""Simulation results with named columns, and their run-directory files.

A :class:`Result` is one batch element (one variant run): its fully resolved
configuration, its time series as named columns (``t``, ``x y z``, ``*_ref``, ``*_hat``, ...),
and its metrics (always ``status``, ``diverged_at`` and ``diverged_reason``).
``Result.save(dir)`` writes ``config.toml``, ``timeseries.<ext>`` and ``metrics.json``
atomically. A result writes data only: figures are drawn by the caller
(:func:`iicontrol.plots.runs.draw_run_figures`). The unit and description of each column
(``Result.quantities``, docs/quantities.md) go with the data: as field and schema metadata of
``timeseries.parquet``, as ``timeseries.units.csv`` beside ``timeseries.csv``, and as the
``units`` and ``description`` structs of ``timeseries.mat``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, InputFileError
from ..io import atomic_file, atomic_write_path, staged_output, write_json
from .blocks import Quantity

TIMESERIES_FORMATS = ("parquet", "csv", "mat")


@dataclass
class Result:
    """One simulated run.

    Attributes:
        name: Variant name (the run directory's name).
        config: Fully resolved configuration as plain TOML-serialisable data.
        columns: Time series, name -> array of shape (n_samples,); may be empty
            when time series were not kept (large batches).
        metrics: Metrics; always holds ``status``, ``diverged_at`` and
            ``diverged_reason``.
        extras: Additional named arrays or tables that a scenario saves beside
            the run (not part of the time series).
        quantities: Name -> :class:`~iicontrol.sim.blocks.Quantity` (unit, description,
            thesis reference) of the columns and metrics, attached by the simulator; written
            with the time series.

    """

    name: str
    config: dict[str, Any]
    columns: dict[str, np.ndarray]
    metrics: dict[str, Any]
    extras: dict[str, Any] = field(default_factory=dict)
    quantities: Mapping[str, Quantity] = field(default_factory=dict)

    @property
    def status(self) -> str:
        """``"ok"`` or ``"diverged"``."""
        return str(self.metrics.get("status", "ok"))

    @property
    def diverged_at(self) -> float | None:
        """Time (or drilled distance) of divergence, or None."""
        return self.metrics.get("diverged_at")

    def __getitem__(self, column: str) -> np.ndarray:
        try:
            return self.columns[column]
        except KeyError:
            allowed = ", ".join(self.columns)
            raise KeyError(f"unknown column {column!r}; columns are: {allowed}") from None

    def to_dataframe(self):
        """Return the time series as a :class:`pandas.DataFrame` (one column per signal)."""
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v) for k, v in self.columns.items()})

    def plot(self, *quantities: str, **options: Any) -> Any:
        """Draw columns of this run, one panel each, with their references and units.

        Args:
            *quantities: Column names (none: ``x y z``; a drilling run: ``H H_err F_pad``).
            **options: ``described``, ``figsize`` of :func:`iicontrol.plots.runs.plot_results`, which
                also overlays several runs.

        Returns:
            A :class:`matplotlib.figure.Figure`.

        """
        from ..plots.runs import plot_results  # plots draws any run and imports nothing of sim/

        return plot_results(self, quantities or None, **options)

    def save(self, directory: str | Path, *, fmt: str = "parquet") -> Path:
        """Write the run directory ``directory`` atomically (``config.toml``, time series, ``metrics.json``).

        The folder is built whole and published by one rename (docs/run-directories.md): an earlier folder
        written by iicontrol is replaced, the files the user put in it are kept, and a folder iicontrol did
        not write is refused.

        Args:
            directory: Destination.
            fmt: Time-series format, one of ``parquet``, ``csv``, ``mat``.

        Returns:
            The directory written.

        Raises:
            ConfigError: For a destination that is not iicontrol's or cannot be written.
            OutputError: When writing fails (disk full); an earlier folder is kept as it was.

        """
        directory = Path(directory)
        if fmt not in TIMESERIES_FORMATS:
            raise ConfigError(f"--format: unknown format {fmt!r}; allowed: {', '.join(TIMESERIES_FORMATS)}")
        with staged_output(directory, option="directory") as tmp:
            self.write_into(tmp, fmt=fmt)
        return directory

    def write_into(self, directory: Path, *, fmt: str = "parquet") -> None:
        """Write the run files into an existing (temporary) directory."""
        if fmt not in TIMESERIES_FORMATS:
            raise ConfigError(f"--format: unknown format {fmt!r}; allowed: {', '.join(TIMESERIES_FORMATS)}")
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        write_config_toml(directory / "config.toml", self.config)
        write_timeseries(directory / f"timeseries.{fmt}", self.columns, fmt, self.quantities)
        write_json(directory / "metrics.json", self.metrics)


def load_result(directory: str | Path) -> Result:
    """Read a variant folder written by :meth:`Result.save` back into a :class:`Result` (name = folder name).

    Raises:
        InputFileError: When ``config.toml``, ``metrics.json`` or the time series is missing or unreadable.

    """
    import json
    import tomllib

    directory = Path(directory)
    try:
        config = tomllib.loads((directory / "config.toml").read_text(encoding="utf-8"))
        metrics = json.loads((directory / "metrics.json").read_text(encoding="utf-8"))
        if not isinstance(metrics, dict):
            raise ValueError("metrics.json is not a JSON object")
        columns = read_timeseries(directory)
    except (OSError, ValueError, KeyError) as exc:
        raise InputFileError(f"{directory}: cannot read the run back ({exc})") from None
    return Result(directory.name, config, columns, metrics)


def read_timeseries(directory: Path) -> dict[str, np.ndarray]:
    """Columns of the folder's ``timeseries.{parquet,csv,mat}`` (the first present), name -> array."""
    for fmt in TIMESERIES_FORMATS:
        path = directory / f"timeseries.{fmt}"
        if not path.is_file():
            continue
        if fmt == "mat":
            import scipy.io

            data = scipy.io.loadmat(path, squeeze_me=True)
            skip = {"units", "description"}
            names = [k for k in data if not k.startswith("__") and k not in skip]
            return {k: np.atleast_1d(np.asarray(data[k])) for k in names}
        import pandas as pd

        frame = pd.read_parquet(path) if fmt == "parquet" else pd.read_csv(path)
        return {str(c): frame[c].to_numpy() for c in frame.columns}
    raise FileNotFoundError(f"no timeseries.parquet, .csv or .mat in {directory}")


def write_timeseries(
    path: Path, columns: Mapping[str, np.ndarray], fmt: str, quantities: Mapping[str, Quantity] | None = None
) -> None:
    """Write named columns as Parquet, CSV or MATLAB ``.mat`` (same variable names), with their units.

    Args:
        path: File to write (atomically).
        columns: Name -> array of shape (n_samples,).
        fmt: ``parquet``, ``csv`` or ``mat``.
        quantities: Unit and description of the columns (the entries for other names are ignored;
            a column without one gets an empty unit). Parquet: field metadata ``unit``,
            ``description``, ``thesis`` and the schema metadata ``iicontrol.quantities`` (JSON);
            CSV: ``<stem>.units.csv`` beside the file (``name, unit, description, thesis``); MAT: the
            structs ``units`` and ``description`` with one field per column.

    """
    described = {name: (quantities or {}).get(name) for name in columns}
    with atomic_write_path(path) as tmp:
        if fmt == "mat":
            import scipy.io

            data: dict[str, Any] = {k: np.asarray(v) for k, v in columns.items()}
            data["units"] = {k: q.unit if q else "" for k, q in described.items()}
            data["description"] = {k: q.description if q else "" for k, q in described.items()}
            scipy.io.savemat(tmp, data, oned_as="column")
            return
        import pandas as pd

        frame = pd.DataFrame({k: np.asarray(v) for k, v in columns.items()})
        if fmt == "parquet":
            _write_parquet(tmp, frame, described)
        else:
            frame.to_csv(tmp, index=False)
    if fmt == "csv":
        _write_units_csv(path.with_name(f"{path.stem}.units.csv"), described)


def _write_parquet(path: Path, frame: Any, described: Mapping[str, Quantity | None]) -> None:
    import json

    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    fields = []
    for f in table.schema:
        q = described.get(f.name)
        meta = {"unit": q.unit, "description": q.description, "thesis": q.thesis_ref} if q else {"unit": ""}
        fields.append(f.with_metadata(meta))
    summary = {k: {"unit": q.unit, "description": q.description} for k, q in described.items() if q}
    metadata = dict(table.schema.metadata or {})
    metadata[b"iicontrol.quantities"] = json.dumps(summary, ensure_ascii=False).encode()
    pq.write_table(pa.Table.from_arrays(table.columns, schema=pa.schema(fields, metadata=metadata)), path)


def _write_units_csv(path: Path, described: Mapping[str, Quantity | None]) -> None:
    import csv

    with atomic_file(path) as fh:
        writer = csv.writer(fh, lineterminator="\n")
        writer.writerow(["name", "unit", "description", "thesis"])
        for name, q in described.items():
            writer.writerow([name, q.unit, q.description, q.thesis_ref] if q else [name, "", "", ""])


def toml_clean(obj: Any) -> Any:
    """Return ``obj`` as TOML writes it: ``None`` values dropped, arrays and numpy scalars as plain values."""
    if isinstance(obj, Mapping):
        return {str(k): toml_clean(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [toml_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return toml_clean(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def write_config_toml(path: Path, config: Mapping[str, Any]) -> None:
    """Write a resolved configuration as TOML (``None`` values are omitted)."""
    import tomli_w

    with atomic_write_path(path) as tmp:
        tmp.write_bytes(tomli_w.dumps(toml_clean(config)).encode())
