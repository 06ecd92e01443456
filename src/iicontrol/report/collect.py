"""Read a reproduction's output tree (docs/model.md, Run directories) into plain data for the report.

A scenario directory is any child of ``out/`` holding ``summary.json`` or
``table.parquet``. From it the report takes:

- ``summary.json``: ``variants`` (name -> status and key metrics) and any other
  entries a runner writes (``claims``, ``A_star``, ...);
- ``<variant>/metrics.json`` and ``<variant>/config.toml`` (the full metrics and
  the resolved configuration: seed, step size, scenario metadata);
- ``<variant>/timeseries.{parquet,csv,mat}`` (for the 3D view only);
- ``figures/*.png`` (the scenario's comparison figure set) and ``table.parquet``.

Nothing read here is evaluated or unpickled: JSON, TOML, Parquet, CSV and
MAT files only (docs/design.md, Scenarios and runners).
"""

from __future__ import annotations

import json
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

TIMESERIES_NAMES = ("timeseries.parquet", "timeseries.csv", "timeseries.mat")


@dataclass
class ScenarioOutput:
    """The files of one scenario directory.

    Attributes:
        name: Scenario name (the directory's name).
        path: The directory.
        meta: The ``[scenario]`` table (description, thesis section, plant, figures, chapter).
        chapter: Thesis chapter (5 to 8), or None when unknown.
        summary: Content of ``summary.json`` (empty if absent).
        metrics: Variant name -> metrics (``metrics.json`` merged over the summary's entry).
        configs: Variant name -> resolved configuration (``config.toml``).
        figures: Comparison figures (PNG paths), in figure-set order.
        table: Path of ``table.parquet`` if present.

    """

    name: str
    path: Path
    meta: dict[str, Any] = field(default_factory=dict)
    chapter: int | None = None
    summary: dict[str, Any] = field(default_factory=dict)
    metrics: dict[str, dict[str, Any]] = field(default_factory=dict)
    configs: dict[str, dict[str, Any]] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    table: Path | None = None

    @property
    def plant(self) -> str:
        """``quadrotor`` or ``drilling``."""
        return str(self.meta.get("plant", "quadrotor"))

    @property
    def variants(self) -> list[str]:
        """Variant names in summary order."""
        return list(self.metrics)

    def timeseries_path(self, variant: str) -> Path | None:
        """Return the variant's time-series file, if one was written."""
        for name in TIMESERIES_NAMES:
            path = self.path / variant / name
            if path.is_file():
                return path
        return None


def chapter_of(name: str, meta: dict[str, Any]) -> int | None:
    """Return a scenario's thesis chapter: ``[scenario] chapter``, else its ``chN-`` prefix or section."""
    value = meta.get("chapter")
    if isinstance(value, int) and not isinstance(value, bool):
        return value
    if isinstance(value, str) and value.strip().isdigit():
        return int(value)
    match = re.match(r"ch(\d+)\b", name)
    if match:
        return int(match.group(1))
    match = re.match(r"\s*§?(\d+)\.", str(meta.get("thesis", "")))
    return int(match.group(1)) if match else None


def read_json(path: Path) -> dict[str, Any]:
    """Read a JSON object from ``path``; ``{}`` if the file is absent or not a JSON object."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML table from ``path``; ``{}`` if absent or invalid."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}


def _figure_order(figures_set: str | None) -> tuple[str, ...]:
    if not figures_set:
        return ()
    try:
        from ..plots.sets import SETS
    except ImportError:  # pragma: no cover - plots always ship with the package
        return ()
    return SETS.get(figures_set, ())


def _scenario_meta(name: str, configs: dict[str, dict[str, Any]]) -> dict[str, Any]:
    for cfg in configs.values():
        meta = cfg.get("scenario")
        if isinstance(meta, dict) and meta:
            return dict(meta)
    try:
        from ..scenarios.registry import load_scenario

        return dict(load_scenario(name).meta)
    except Exception:  # noqa: BLE001 - a renamed or user scenario: no metadata
        return {}


def variants_by_run(variants: Any) -> dict[str, dict[str, Any]]:
    """``summary["variants"]`` as run name -> metrics.

    A scenario writes one entry per variant (``{"ii": {"status": "ok", ...}}``); a table
    runner may write it column-wise (``{"status": {"run 1": "ok", ...}, "b": {...}}``,
    pandas' ``to_dict()``), recognised by a ``status`` entry that is itself a mapping,
    and transposed here.
    """
    if not isinstance(variants, dict):
        return {}
    if isinstance(variants.get("status"), dict):
        rows: dict[str, dict[str, Any]] = {}
        for metric, column in variants.items():
            if isinstance(column, dict):
                for run, value in column.items():
                    rows.setdefault(str(run), {})[str(metric)] = value
        return rows
    return {str(k): (dict(v) if isinstance(v, dict) else {"value": v}) for k, v in variants.items()}


def read_scenario(path: Path) -> ScenarioOutput:
    """Read one scenario directory."""
    path = Path(path)
    summary = read_json(path / "summary.json")
    names: list[str] = []
    variants = variants_by_run(summary.get("variants"))
    if variants:
        names = [str(v) for v in variants]
    # Variant directories not listed in the summary are stale (a previous run); ignore them unless
    # the summary lists no variants at all (a runner that writes only run directories).
    if not names:
        names = sorted(p.name for p in path.iterdir() if p.is_dir() and (p / "metrics.json").is_file())
    metrics: dict[str, dict[str, Any]] = {}
    configs: dict[str, dict[str, Any]] = {}
    for name in names:
        merged = dict(variants.get(name) or {})
        merged.update(read_json(path / name / "metrics.json"))
        metrics[name] = merged
        cfg = read_toml(path / name / "config.toml")
        if cfg:
            configs[name] = cfg
    meta = _scenario_meta(path.name, configs)
    order = _figure_order(meta.get("figures"))
    pngs = sorted((path / "figures").glob("*.png")) if (path / "figures").is_dir() else []
    rank = {stem: i for i, stem in enumerate(order)}
    pngs.sort(key=lambda p: (rank.get(p.stem, len(rank)), p.stem))
    table = path / "table.parquet"
    return ScenarioOutput(
        name=path.name,
        path=path,
        meta=meta,
        chapter=chapter_of(path.name, meta),
        summary=summary,
        metrics=metrics,
        configs=configs,
        figures=pngs,
        table=table if table.is_file() else None,
    )


def collect_outputs(out: Path) -> list[ScenarioOutput]:
    """Every scenario directory under ``out`` (sorted by chapter, then name).

    Hidden entries (staging directories of writes in progress) are skipped.
    """
    out = Path(out)
    found: list[ScenarioOutput] = []
    if not out.is_dir():
        return found
    for child in sorted(out.iterdir()):
        if child.name.startswith(".") or not child.is_dir():
            continue
        if (child / "summary.json").is_file() or (child / "table.parquet").is_file():
            found.append(read_scenario(child))
    found.sort(key=lambda s: (s.chapter if s.chapter is not None else 99, s.name))
    return found


def read_table(path: Path, max_rows: int | None = None):
    """Read a ``table.parquet`` as a pandas DataFrame (first ``max_rows`` rows), or None if unreadable."""
    try:
        import pandas as pd

        frame = pd.read_parquet(path)
    except Exception:  # noqa: BLE001 - a damaged or foreign file: the report says so
        return None
    return frame if max_rows is None else frame.head(max_rows)


def read_timeseries(path: Path, columns: tuple[str, ...]) -> dict[str, Any] | None:
    """Read selected columns of a time-series file (Parquet, CSV or MAT) as numpy arrays, or None."""
    import numpy as np

    try:
        if path.suffix == ".mat":
            import scipy.io

            data = scipy.io.loadmat(path, variable_names=list(columns))
            return {c: np.asarray(data[c]).ravel() for c in columns if c in data}
        import pandas as pd

        if path.suffix == ".parquet":
            import pyarrow.parquet as pq

            available = set(pq.read_schema(path).names)
            frame = pd.read_parquet(path, columns=[c for c in columns if c in available])
        else:
            frame = pd.read_csv(path, usecols=lambda c: c in columns)
    except Exception:  # noqa: BLE001 - unreadable series: the 3D view is left out
        return None
    return {c: frame[c].to_numpy() for c in columns if c in frame.columns}
