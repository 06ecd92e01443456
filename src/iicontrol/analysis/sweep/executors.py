"""Executors and progress display of a sweep: chunks run in this process or on a Dask cluster.

Both executors call the sweep's chunk function (:func:`~iicontrol.analysis.sweep.chunk.run_chunk`
unless the caller passes another) as ``chunk_function(k, configs, meta)`` for every pending
chunk ``k``, hand each finished table to ``store(k, table)`` and record a chunk that raises in
``failures`` (``k -> error text``), so the others still run. ``run_dask`` submits the chunks to
a ``dask.distributed`` cluster (a ``LocalCluster`` of single-threaded worker processes when no
scheduler address is given), each task with the numba kernel on one thread, so the cluster's
parallelism is the number of worker threads. ``SweepProgress`` is the rich progress bar (runs
done, diverged runs, failed chunks, rate).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Sequence
from typing import Any

from ...errors import ConfigError

ChunkFunction = Callable[..., Any]
"""``chunk_function(k, configs, meta, *, numba_threads=None) -> table`` simulates chunk ``k``."""
Store = Callable[[int, Any], None]
"""``store(k, table)`` keeps a finished chunk."""


def run_local(
    plan: Any,
    pending: Sequence[int],
    chunk_function: ChunkFunction,
    store: Store,
    failures: dict[int, str],
    tracker: SweepProgress,
) -> None:
    """Run the pending chunks one after the other in this process (each batch parallel over the cores).

    Args:
        plan: The :class:`~iicontrol.analysis.sweep.plan.SweepPlan`.
        pending: Chunk indices to run.
        chunk_function: Simulates one chunk.
        store: Called as ``store(k, table)`` for every finished chunk.
        failures: Filled with ``k -> error text`` for every failed chunk.
        tracker: The :class:`SweepProgress`.

    """
    for k in pending:
        cfgs, meta = plan.chunk(k)
        try:
            table = chunk_function(k, cfgs, meta)
        except Exception as exc:  # noqa: BLE001 - any chunk error is reported, the others go on
            failures[k] = f"{type(exc).__name__}: {exc}"
            tracker.chunk_failed()
            continue
        store(k, table)


def run_dask(
    plan: Any,
    pending: Sequence[int],
    chunk_function: ChunkFunction,
    scheduler: str | None,
    workers: int | None,
    store: Store,
    failures: dict[int, str],
    tracker: SweepProgress,
) -> None:
    """Submit the pending chunks to a Dask cluster and store them as they complete.

    Args:
        plan: The :class:`~iicontrol.analysis.sweep.plan.SweepPlan`.
        pending: Chunk indices to run.
        chunk_function: Simulates one chunk (sent to the workers: it must be picklable).
        scheduler: Scheduler address, or None for a ``LocalCluster``.
        workers: ``LocalCluster`` workers (default: CPU count).
        store: Called as ``store(k, table)`` for every finished chunk.
        failures: Filled with ``k -> error text`` for every failed chunk.
        tracker: The :class:`SweepProgress`.

    """
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:  # pragma: no cover - dask is an optional dependency
        raise ConfigError(
            "--executor dask: dask.distributed is not installed (pip install 'iicontrol[dask]')"
        ) from None
    cluster = None
    if scheduler is None:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as exc:
            raise ConfigError(f"--scheduler: cannot connect to {scheduler!r}: {exc}") from None
    futures = {}
    try:
        for k in pending:
            cfgs, meta = plan.chunk(k)
            key = f"iicontrol-sweep-{plan.fingerprint[:12]}-{k}"
            fut = client.submit(chunk_function, k, cfgs, meta, numba_threads=1, key=key, pure=False)
            futures[fut] = k
        for fut in as_completed(list(futures)):
            k = futures[fut]
            try:
                table = fut.result()
            except Exception as exc:  # noqa: BLE001
                failures[k] = f"{type(exc).__name__}: {exc}"
                tracker.chunk_failed()
                continue
            store(k, table)
    finally:
        for fut in futures:
            fut.cancel()
        client.close()
        if cluster is not None:
            cluster.close()


class SweepProgress:
    """Rich progress bar of a sweep: runs done, diverged, failed chunks, rate (or nothing)."""

    def __init__(self, enabled: bool, plan, done: set[int]) -> None:
        self.enabled = enabled
        self.total = len(plan.configs)
        self.initial = sum(len(plan.chunk(k)[0]) for k in done)
        self.diverged = 0
        self.failed = 0
        self.runs_now = 0
        self.start = time.perf_counter()
        self.progress = None
        self.task = None
        self.title = f"sweep {plan.scenario}"

    def __enter__(self):
        if self.enabled:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

            self.progress = Progress(
                TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                TextColumn("runs · {task.fields[diverged]} diverged · {task.fields[failed]} chunks failed · "
                           "{task.fields[rate]}"), TimeElapsedColumn(), console=Console(stderr=True),
            )  # fmt: skip
            self.progress.__enter__()
            self.task = self.progress.add_task(self.title, total=self.total, completed=self.initial,
                                               diverged=0, failed=0, rate="")  # fmt: skip
        return self

    def __exit__(self, *exc):
        if self.progress is not None:
            self.progress.__exit__(*exc)
        return False

    def _refresh(self, advance: int = 0) -> None:
        if self.progress is None:
            return
        elapsed = time.perf_counter() - self.start
        rate = f"{self.runs_now / elapsed:.1f} runs/s" if elapsed > 0 and self.runs_now else ""
        self.progress.update(
            self.task, advance=advance, diverged=self.diverged, failed=self.failed, rate=rate
        )

    def chunk_done(self, table) -> None:
        """Count a stored chunk (its runs and diverged runs)."""
        n = len(table)
        self.runs_now += n
        self.diverged += int((table["status"] == "diverged").sum())
        self._refresh(n)

    def chunk_failed(self) -> None:
        """Count a failed chunk."""
        self.failed += 1
        self._refresh()
