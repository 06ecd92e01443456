"""Running a sweep: the sweep directory, resume, executors, and the final table.

Output directory::

    DIR/sweep.json          the sweep's definition, fingerprint and status
    DIR/chunks/chunk-NNNNN.parquet   one file per finished chunk (written atomically)
    DIR/results.parquet     one row per run, written when every chunk has finished

Resume: rerunning the same sweep (same definition and package version: the plan's
fingerprint) into the same directory skips the chunks whose files check out: readable
Parquet written for this fingerprint, with exactly the chunk's run ids in order and its
columns; any other chunk file is recomputed. A directory holding a different sweep, or a
folder iicontrol did not write, is refused; one sweep at a time writes a directory (a
second is refused, docs/run-directories.md). An interrupt (Ctrl-C) keeps every finished
chunk. A chunk that raises is reported after the others have run (:class:`SweepError`)
and is retried by the next run. Temporaries of killed sweeps are removed by the next one.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ... import rundir
from ...errors import ConfigError, OutputError, SimulationError
from ...io import atomic_write_path, os_reason, write_json
from .chunk import normalise, run_chunk
from .executors import ChunkFunction, SweepProgress, run_dask, run_local
from .grid import GridAxis
from .plan import SweepPlan, plan_sweep

EXECUTORS = ("local", "dask")
MANIFEST = "sweep.json"
RESULTS = "results.parquet"
CHUNKS = "chunks"
FINGERPRINT_KEY = b"iicontrol.sweep"
"""Parquet schema-metadata key of a chunk file: the fingerprint of the sweep that wrote it."""


class SweepError(SimulationError):
    """One or more chunks of a sweep failed; the finished ones are kept."""


class SweepInterrupted(KeyboardInterrupt):
    """The sweep was interrupted (Ctrl-C); finished chunks are kept.

    Attributes:
        done: Chunks finished (this run and earlier ones).
        total: Chunks in the sweep.
        out: Sweep directory, or None.

    """

    def __init__(self, done: int, total: int, out: Path | None) -> None:
        super().__init__(f"{done} of {total} chunks finished")
        self.done, self.total, self.out = done, total, out


@dataclass
class SweepOutcome:
    """What a sweep produced.

    Attributes:
        table: One row per run (pandas DataFrame).
        out: Sweep directory, or None.
        chunks_run: Chunk indices simulated by this call.
        chunks_skipped: Chunk indices found finished and skipped.
        wall_seconds: Wall time of this call.
        vehicle_steps: Integration steps simulated by this call (sum over runs).
        plan: The sweep plan.

    """

    table: Any
    out: Path | None
    chunks_run: list[int]
    chunks_skipped: list[int]
    wall_seconds: float
    vehicle_steps: int
    plan: SweepPlan

    def summary(self) -> dict[str, Any]:
        """Return counts and rates of this call (for ``sweep.json`` and the CLI)."""
        t = self.table
        runs_now = sum(len(self.plan.chunk(k)[0]) for k in self.chunks_run)
        wall = self.wall_seconds
        return {
            "runs": len(t),
            "stable": int(t["stable"].sum()),
            "diverged": int((t["status"] == "diverged").sum()),
            "chunks_run": len(self.chunks_run),
            "chunks_skipped": len(self.chunks_skipped),
            "runs_simulated": runs_now,
            "wall_seconds": wall,
            "vehicle_steps": self.vehicle_steps,
            "runs_per_second": runs_now / wall if wall > 0 else None,
            "vehicle_steps_per_second": self.vehicle_steps / wall if wall > 0 else None,
        }


def _prepare_directory(out: Path, plan: SweepPlan, force: bool = False) -> set[int]:
    """Check ``out`` (held by :func:`~iicontrol.rundir.claim_directory`); return the chunks finished there.

    With ``force`` a different sweep's files there (manifest, chunks, table) are deleted first; files the
    program did not write are never touched.
    """
    out = Path(out)
    manifest = out / MANIFEST
    if force and manifest.exists() and (rundir.read_json(manifest) or {}).get("fingerprint") != plan.fingerprint:
        for rel in sorted(rundir.pattern_files(out, "sweep")):
            (out / rel).unlink()
    if manifest.exists():
        try:
            old = json.loads(manifest.read_text(encoding="utf-8"))
            if not isinstance(old, dict):
                raise ValueError("not a JSON object")
        except (OSError, ValueError) as exc:
            raise ConfigError(f"--out: {manifest} is unreadable ({exc}); choose another directory") from None
        if old.get("fingerprint") != plan.fingerprint:
            raise ConfigError(
                f"--out: {out} holds a different sweep (scenario {old.get('scenario')!r}, "
                f"{old.get('runs')} runs, chunk size {old.get('chunk_size')}, iicontrol {old.get('iicontrol', 'older')}"
                "); --force replaces it, or use another --out"
            )
    (out / CHUNKS).mkdir(parents=True, exist_ok=True)
    rundir.remove_stale_inside(out)
    rundir.remove_stale_inside(out / CHUNKS)
    if not manifest.exists():
        write_json(manifest, _manifest(plan, "running"))
    return {k for k in range(plan.n_chunks) if chunk_problem(out, plan, k) is None}


def _manifest(plan: SweepPlan, status: str, **extra: Any) -> dict[str, Any]:
    return {"fingerprint": plan.fingerprint, "status": status, "iicontrol": plan.version, **plan.definition(), **extra}


def chunk_path(out: Path, k: int) -> Path:
    """File of chunk ``k`` in sweep directory ``out``."""
    return Path(out) / CHUNKS / f"chunk-{k:05d}.parquet"


def chunk_problem(out: Path, plan: SweepPlan, k: int) -> str | None:
    """Why chunk ``k``'s file cannot be reused (None: it can): missing, unreadable, of another sweep, wrong runs."""
    import pyarrow.parquet as pq

    path = chunk_path(out, k)
    if not path.is_file():
        return "missing"
    try:
        table = pq.read_table(path)
    except (OSError, ValueError) as exc:
        return f"unreadable ({exc})"
    written_for = (table.schema.metadata or {}).get(FINGERPRINT_KEY, b"").decode(errors="replace")
    if written_for != plan.fingerprint:
        return "written for another sweep"
    expected = [m["run"] for m in plan.chunk(k)[1]]
    if "run" not in table.column_names or table.column("run").to_pylist() != expected:
        return f"holds other runs than {expected[0]}..{expected[-1]}"
    return None


def _write_chunk(out: Path, k: int, table, fingerprint: str) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    data = pa.Table.from_pandas(table, preserve_index=False)
    data = data.replace_schema_metadata({**(data.schema.metadata or {}), FINGERPRINT_KEY: fingerprint.encode()})
    with atomic_write_path(chunk_path(out, k)) as tmp:
        pq.write_table(data, tmp)


def run_sweep(
    scenario: str | Path,
    grid: Sequence[str | GridAxis],
    *,
    seeds: int = 1,
    variants: Sequence[str] | None = None,
    overrides: Mapping[str, Any] | None = None,
    out: str | Path | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    workers: int | None = None,
    chunk_size: int = 100,
    progress: bool = False,
    on_chunk: Callable[[int, Any], None] | None = None,
    chunk_function: ChunkFunction | None = None,
    force: bool = False,
) -> SweepOutcome:
    """Run a sweep and return its table; resumable when ``out`` is given.

    Args:
        scenario: Scenario name or TOML path.
        grid: ``--grid`` strings or :class:`GridAxis` objects (may be empty: one point).
        seeds: Seeds per grid point.
        variants: Variants to run (default: all of the scenario's).
        overrides: ``--set`` overrides applied to every run.
        out: Sweep directory (None: in memory, no resume).
        executor: ``local`` (chunks in this process, compiled batch parallel over cores) or ``dask``.
        scheduler: Address of a running Dask scheduler (``dask`` only; default: a ``LocalCluster``).
        workers: Workers of the ``LocalCluster`` (default: CPU count).
        chunk_size: Runs per chunk.
        progress: Show a progress bar (runs done, diverged, failed chunks, rate).
        on_chunk: Called as ``on_chunk(k, table)`` after chunk ``k`` is stored.
        chunk_function: Simulates one chunk, ``chunk_function(k, configs, meta, *, numba_threads=None)``
            -> table (default :func:`~iicontrol.analysis.sweep.chunk.run_chunk`; with ``dask`` it must
            be picklable).
        force: Start over in a directory that holds a different sweep (its chunks are deleted).

    Raises:
        ConfigError: On bad input (before anything runs).
        SweepError: When chunks failed (the others are kept; rerun to resume).
        SweepInterrupted: On Ctrl-C (finished chunks are kept).

    """
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor: unknown executor {executor!r}; allowed: {', '.join(EXECUTORS)}")
    if scheduler is not None and executor != "dask":
        raise ConfigError("--scheduler: needs --executor dask")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise ConfigError(f"--workers: must be an integer >= 1 (got {workers!r})")
    simulate_chunk = chunk_function if chunk_function is not None else run_chunk
    plan = plan_sweep(
        scenario, grid, seeds=seeds, variants=variants, overrides=overrides, chunk_size=chunk_size
    )
    if out is None:
        return _run(plan, None, set(), executor, scheduler, workers, progress, on_chunk, simulate_chunk)
    with rundir.claim_directory(out, "sweep"):
        out_path = Path(out)
        try:
            done = _prepare_directory(out_path, plan, force)
            return _run(plan, out_path, done, executor, scheduler, workers, progress, on_chunk, simulate_chunk)
        except OSError as exc:
            raise OutputError(f"--out: cannot write {out_path}: {os_reason(exc)}") from exc


def _run(
    plan: SweepPlan, out_path: Path | None, done: set[int], executor: str, scheduler: str | None,
    workers: int | None, progress: bool, on_chunk: Callable[[int, Any], None] | None, simulate_chunk: ChunkFunction,
) -> SweepOutcome:  # fmt: skip
    """Run the pending chunks of ``plan`` and assemble the table (``out_path`` held by the caller)."""
    import pandas as pd

    tables: dict[int, Any] = {}
    pending = [k for k in range(plan.n_chunks) if k not in done]
    failures: dict[int, str] = {}
    ran: list[int] = []
    dts = {k: plan.configs[k * plan.chunk_size].sim.dt for k in range(plan.n_chunks)}
    steps = 0
    start = time.perf_counter()
    tracker = SweepProgress(progress, plan, done)

    def store(k: int, table) -> None:
        nonlocal steps
        if out_path is not None:
            _write_chunk(out_path, k, table, plan.fingerprint)
        tables[k] = table
        ran.append(k)
        steps += int(np.rint(table["t_end"].to_numpy(float) / dts[k]).sum())
        tracker.chunk_done(table)
        if on_chunk is not None:
            on_chunk(k, table)

    with tracker:
        try:
            if executor == "local":
                run_local(plan, pending, simulate_chunk, store, failures, tracker)
            else:
                run_dask(plan, pending, simulate_chunk, scheduler, workers, store, failures, tracker)
        except KeyboardInterrupt:
            raise SweepInterrupted(len(done) + len(ran), plan.n_chunks, out_path) from None
    wall = time.perf_counter() - start
    if failures:
        first = min(failures)
        raise SweepError(
            f"{len(failures)} of {plan.n_chunks} chunks failed (first: chunk {first}: {failures[first]}); "
            + (f"finished chunks are kept in {out_path / CHUNKS}; rerun the same command to resume"
               if out_path is not None else "rerun to retry")
        )  # fmt: skip
    for k in sorted(done):
        tables[k] = pd.read_parquet(chunk_path(out_path, k))
    # Round-trip through Parquet so that in-memory and on-disk tables are the same data.
    table = normalise(pd.concat([tables[k] for k in range(plan.n_chunks)], ignore_index=True))
    table = table.sort_values("run", kind="stable").reset_index(drop=True)
    outcome = SweepOutcome(table, out_path, sorted(ran), sorted(done), wall, steps, plan)
    if out_path is not None:
        with atomic_write_path(out_path / RESULTS) as tmp:
            table.to_parquet(tmp, index=False)
        write_json(out_path / MANIFEST, _manifest(plan, "complete", last_run=outcome.summary()))
    return outcome
