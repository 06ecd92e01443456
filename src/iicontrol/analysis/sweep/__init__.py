"""Parameter sweeps: grids, chunked batches, local and Dask executors, resume.

Every combination of variant × grid point × seed is one run; runs are cut into chunks of
``chunk_size`` runs, each chunk one batch of the compiled kernel without time series.

Modules:
    grid: ``--grid`` syntax and the Cartesian product of the axes.
    plan: every run validated and numbered (:func:`plan_sweep`).
    chunk: one chunk simulated (:func:`run_chunk`) and the canonical table (:func:`normalise`).
    executors: chunks run locally or on Dask, and the progress bar.
    runner: the sweep directory, resume and :func:`run_sweep`.

Determinism: an element's numbers depend only on its own configuration and seed (every
random signal is keyed by it), so the table is identical, bit for bit, for any chunk size
and either executor.
"""

from __future__ import annotations

from .chunk import META_COLUMNS, METRIC_ORDER, normalise, run_chunk
from .grid import GridAxis, grid_points, parse_grid
from .plan import SweepPlan, plan_sweep
from .runner import CHUNKS, EXECUTORS, MANIFEST, RESULTS, SweepError, SweepInterrupted, SweepOutcome, run_sweep

__all__ = [
    "CHUNKS", "EXECUTORS", "MANIFEST", "META_COLUMNS", "METRIC_ORDER", "RESULTS", "GridAxis", "SweepError",
    "SweepInterrupted", "SweepOutcome", "SweepPlan", "grid_points", "normalise", "parse_grid", "plan_sweep",
    "run_chunk", "run_sweep",
]  # fmt: skip
