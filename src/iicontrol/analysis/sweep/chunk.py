"""One chunk of a sweep: its runs as compiled batches without time series, and the canonical table.

A chunk holds runs in order; runs sharing their ``[sim]`` settings form one batch of the
compiled kernel. :func:`normalise` puts every table (one chunk or the whole sweep) into the
same column order and dtypes, so the result is identical for any chunking.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ...quadrotor.config import QuadrotorConfig

#: Leading columns of a results table (then the grid keys, then the metrics).
META_COLUMNS = ("run", "variant", "controller", "seed")
#: Metric columns in the engine's order (others follow, sorted).
METRIC_ORDER = (
    "status", "stable", "diverged_at", "diverged_reason", "t_end", "pos_err_rms", "att_err_rms",
    "pos_err_rms_after_10", "pos_err_max_20_30", "pos_err_max", "att_err_max", "pos_err_max_last_10",
    "att_err_max_last_10", "effort_tau", "effort_thrust", "tv_tau", "rotor_force_min", "rotor_force_max",
    "clipped_steps",
)  # fmt: skip


def run_chunk(
    index: int,
    configs: Sequence[QuadrotorConfig],
    meta: Sequence[Mapping[str, Any]],
    *,
    numba_threads: int | None = None,
):
    """Simulate one chunk (one kernel batch per group of shared ``[sim]`` settings) -> DataFrame.

    Runs on the calling process or on a Dask worker; it only reads its arguments.

    Args:
        index: Chunk index (part of the chunk-function interface of :func:`~.runner.run_sweep`; unused here).
        configs: Validated configurations of the chunk's runs.
        meta: Metadata row of each run (run number, variant, controller, seed, grid values).
        numba_threads: Numba threads for the batch (None: numba's default).

    Returns:
        The chunk's table (:func:`normalise`), one row per run.

    """
    import pandas as pd

    from ...quadrotor.simulate import _SHARED, metrics_from_row, run_kernel

    del index
    if numba_threads:
        import numba

        numba.set_num_threads(max(1, min(int(numba_threads), numba.config.NUMBA_NUM_THREADS)))
    groups: dict[tuple, list[int]] = {}
    for i, cfg in enumerate(configs):
        groups.setdefault(tuple(getattr(cfg.sim, n) for n in _SHARED), []).append(i)
    rows: list[dict[str, Any]] = [{} for _ in configs]
    for idx in groups.values():
        part = [configs[i] for i in idx]
        out = run_kernel(part, keep_timeseries=False)
        for i, cfg, row in zip(idx, part, out.metrics, strict=True):
            flat: dict[str, Any] = {}
            for k, v in metrics_from_row(row, cfg).items():
                if isinstance(v, list):
                    flat.update({f"{k}_{axis}": val for axis, val in zip("xyz", v, strict=True)})
                else:
                    flat[k] = v
            rows[i] = {**meta[i], **flat}
    return normalise(pd.DataFrame(rows))


def normalise(table):
    """Canonical column order and dtypes of a results table (identical for any chunking)."""
    cols = list(table.columns)
    lead = [c for c in META_COLUMNS if c in cols]
    metric_set = set(METRIC_ORDER) | {c for c in cols if c.startswith("vel_est_err_")}
    grid = [c for c in cols if c not in lead and c not in metric_set]
    metrics = [c for c in METRIC_ORDER if c in cols] + sorted(c for c in cols if c.startswith("vel_est_err_"))
    table = table[lead + grid + metrics].copy()
    for c in ("run", "seed", "clipped_steps"):
        if c in table:
            table[c] = table[c].astype("int64")
    if "stable" in table:
        table["stable"] = table["stable"].astype(bool)
    for c in metrics:
        if c not in ("status", "stable", "diverged_reason", "clipped_steps"):
            table[c] = table[c].astype("float64")
    for c in table.columns:  # text columns as pandas strings, as Parquet reads them back (missing stays NaN)
        col = table[c]
        if col.dtype == object and all(isinstance(v, str) for v in col.dropna()):
            table[c] = col.astype("str")
    return table.reset_index(drop=True)
