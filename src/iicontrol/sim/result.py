"""Simulation results with named columns, and their run-directory files.

A :class:`Result` is one batch element (one variant run): its fully resolved
configuration, its time series as named columns (``t``, ``x y z``, ``*_ref``, ``*_hat``, ...),
and its metrics (always ``status``, ``diverged_at`` and ``diverged_reason``).
``Result.save(dir)`` writes ``config.toml``, ``timeseries.<ext>`` and ``metrics.json``
atomically. A result writes data only: figures are drawn by the caller
(:func:`iicontrol.plots.runs.draw_run_figures`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..io import atomic_directory, atomic_write_path, write_json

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

    """

    name: str
    config: dict[str, Any]
    columns: dict[str, np.ndarray]
    metrics: dict[str, Any]
    extras: dict[str, Any] = field(default_factory=dict)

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

    def save(self, directory: str | Path, *, fmt: str = "parquet") -> Path:
        """Write the run directory ``directory`` atomically (``config.toml``, time series, ``metrics.json``).

        Args:
            directory: Destination; replaced if it exists.
            fmt: Time-series format, one of ``parquet``, ``csv``, ``mat``.

        Returns:
            The directory written.

        """
        directory = Path(directory)
        with atomic_directory(directory) as tmp:
            self.write_into(tmp, fmt=fmt)
        return directory

    def write_into(self, directory: Path, *, fmt: str = "parquet") -> None:
        """Write the run files into an existing (temporary) directory."""
        if fmt not in TIMESERIES_FORMATS:
            raise ConfigError(f"--format: unknown format {fmt!r}; allowed: {', '.join(TIMESERIES_FORMATS)}")
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        write_config_toml(directory / "config.toml", self.config)
        write_timeseries(directory / f"timeseries.{fmt}", self.columns, fmt)
        write_json(directory / "metrics.json", self.metrics)


def write_timeseries(path: Path, columns: Mapping[str, np.ndarray], fmt: str) -> None:
    """Write named columns as Parquet, CSV or MATLAB ``.mat`` (same variable names)."""
    with atomic_write_path(path) as tmp:
        if fmt == "mat":
            import scipy.io

            scipy.io.savemat(tmp, {k: np.asarray(v) for k, v in columns.items()}, oned_as="column")
            return
        import pandas as pd

        frame = pd.DataFrame({k: np.asarray(v) for k, v in columns.items()})
        if fmt == "parquet":
            frame.to_parquet(tmp, index=False)
        else:
            frame.to_csv(tmp, index=False)


def _toml_clean(obj: Any) -> Any:
    if isinstance(obj, Mapping):
        return {str(k): _toml_clean(v) for k, v in obj.items() if v is not None}
    if isinstance(obj, (list, tuple)):
        return [_toml_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _toml_clean(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def write_config_toml(path: Path, config: Mapping[str, Any]) -> None:
    """Write a resolved configuration as TOML (``None`` values are omitted)."""
    import tomli_w

    with atomic_write_path(path) as tmp:
        tmp.write_bytes(tomli_w.dumps(_toml_clean(config)).encode())
