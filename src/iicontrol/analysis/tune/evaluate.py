"""Evaluating populations: candidates × seeds as chunked batches of the compiled engine, resumable, local or Dask.

A population of ``S`` candidates evaluated on ``N`` seeds is ``S · N`` runs, candidate-major.
They are cut into chunks of ``chunk_size`` runs and handed to the sweep's executors
(:mod:`iicontrol.analysis.sweep.executors`): each chunk is one batch of the compiled kernel
without time series (:func:`~iicontrol.analysis.sweep.chunk.run_chunk`), or, for a user's
Python controller, one :func:`~iicontrol.quadrotor.python_loop.simulate_python` call per run.
With a tuning directory, every finished chunk is stored as
``chunks/gen-GGGGG-CCCCC.parquet``; a rerun of the same tuning reads it back instead of
simulating (the optimisers are deterministic, so they ask for the same candidates again,
which is checked). An element's numbers depend only on its own configuration and seed, so
the tables, and hence the tuning, are identical for any chunk size and either executor.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import ConfigError, SimulationError
from ...io import atomic_write_path
from ...quadrotor.config import QuadrotorConfig
from ..sweep.chunk import normalise, run_chunk
from ..sweep.executors import SweepProgress, run_dask, run_local

CHUNKS = "chunks"
ControllerFactory = Callable[..., Any]
"""``factory(**attributes) -> AttitudeController``: a user's Python controller with the tuned attributes."""


@dataclass
class GenerationPlan:
    """The runs of one population, in the interface of the sweep's executors (``chunk``, ``configs``).

    Attributes:
        scenario: Scenario name (progress display).
        configs: Validated configuration of every run.
        meta: Metadata row of every run (run, candidate, sample, seed, tuned values).
        chunk_size: Runs per chunk.
        fingerprint: The tuning's fingerprint (Dask task keys).

    """

    scenario: str
    configs: list[QuadrotorConfig] = field(repr=False)
    meta: list[dict[str, Any]] = field(repr=False)
    chunk_size: int
    fingerprint: str

    @property
    def n_chunks(self) -> int:
        """Number of chunks."""
        return -(-len(self.configs) // self.chunk_size)

    def chunk(self, k: int) -> tuple[list[QuadrotorConfig], list[dict[str, Any]]]:
        """Return the configurations and metadata of chunk ``k``."""
        s = slice(k * self.chunk_size, (k + 1) * self.chunk_size)
        return self.configs[s], self.meta[s]


class PythonChunk:
    """Chunk function running a user's Python controller (one plain-Python loop per run).

    Args:
        factory: Builds the controller from the tuned attributes of a run (``controller.<name>`` keys).

    """

    def __init__(self, factory: ControllerFactory) -> None:
        self.factory = factory

    def __call__(self, index: int, configs, meta, *, numba_threads: int | None = None):
        """Simulate the chunk's runs -> table (:func:`~iicontrol.analysis.sweep.chunk.normalise`)."""
        import pandas as pd

        from ...quadrotor.python_loop import simulate_python

        del index, numba_threads
        rows = []
        for cfg, m in zip(configs, meta, strict=True):
            attrs = {k[len("controller.") :]: v for k, v in m.items() if k.startswith("controller.")}
            res = simulate_python(cfg, self.factory(**attrs))
            flat: dict[str, Any] = {}
            for k, v in res.metrics.items():
                if isinstance(v, list):
                    flat.update({f"{k}_{a}": x for a, x in zip("xyz", v, strict=True)})
                else:
                    flat[k] = v
            rows.append({**m, **flat})
        return normalise(pd.DataFrame(rows))


class Evaluator:
    """Runs populations through the sweep's executors, with a chunk store for resume.

    Args:
        scenario: Scenario name.
        fingerprint: The tuning's fingerprint.
        out: Tuning directory (None: nothing stored).
        executor: ``local`` or ``dask``.
        chunk_size: Runs per chunk.
        scheduler: Dask scheduler address (None: a ``LocalCluster`` kept for the whole tuning).
        workers: Workers of that ``LocalCluster``.
        chunk_function: Simulates one chunk (default: the compiled engine).
        on_runs: Called with the number of runs finished (progress).

    """

    def __init__(
        self, scenario: str, fingerprint: str, out: Path | None, *, executor: str = "local", chunk_size: int = 64,
        scheduler: str | None = None, workers: int | None = None, chunk_function=None,
        on_runs: Callable[[int], None] | None = None,
    ) -> None:  # fmt: skip
        self.scenario, self.fingerprint, self.out = scenario, fingerprint, out
        self.executor, self.chunk_size, self.scheduler, self.workers = executor, chunk_size, scheduler, workers
        self.chunk_function = chunk_function or run_chunk
        self.on_runs = on_runs or (lambda _n: None)
        self.generation = 0
        self.runs_simulated = 0
        self.runs_reused = 0
        self.steps = 0

    @contextlib.contextmanager
    def cluster(self) -> Iterator[Evaluator]:
        """Keep one Dask ``LocalCluster`` for every population of the tuning (``dask`` without a scheduler)."""
        if self.executor != "dask" or self.scheduler is not None:
            yield self
            return
        try:
            from dask.distributed import LocalCluster
        except ImportError:  # pragma: no cover - dask is an optional dependency
            raise ConfigError(
                "--executor dask: dask.distributed is not installed (pip install 'iicontrol[dask]')"
            ) from None
        import os

        n = self.workers or os.cpu_count() or 1
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as cl:
            self.scheduler = cl.scheduler_address
            try:
                yield self
            finally:
                self.scheduler = None

    def _path(self, k: int) -> Path:
        assert self.out is not None
        return self.out / CHUNKS / f"gen-{self.generation:05d}-{k:05d}.parquet"

    def evaluate(self, configs: Sequence[QuadrotorConfig], meta: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
        """Simulate one population's runs (or read them back) -> one flat metrics row per run, in order.

        Raises:
            ConfigError: When a stored chunk holds other candidates (the directory holds another tuning).
            SimulationError: When a chunk could not be simulated.

        """
        import pandas as pd

        plan = GenerationPlan(self.scenario, list(configs), [dict(m) for m in meta], self.chunk_size, self.fingerprint)
        tables: dict[int, Any] = {}
        pending = []
        for k in range(plan.n_chunks):
            path = self._path(k) if self.out is not None else None
            if path is not None and path.is_file():
                table = pd.read_parquet(path)
                _check_stored(table, plan.chunk(k)[1], path)
                tables[k] = table
                self.runs_reused += len(table)
                self.on_runs(len(table))
            else:
                pending.append(k)
        failures: dict[int, str] = {}

        def store(k: int, table) -> None:
            if self.out is not None:
                with atomic_write_path(self._path(k)) as tmp:
                    table.to_parquet(tmp, index=False)
            tables[k] = table
            self.runs_simulated += len(table)
            dts = [c.sim.dt for c in plan.chunk(k)[0]]
            self.steps += int(np.rint(table["t_end"].to_numpy(float) / np.asarray(dts)).sum())
            self.on_runs(len(table))

        tracker = SweepProgress(False, plan, set())
        if self.executor == "local":
            run_local(plan, pending, self.chunk_function, store, failures, tracker)
        else:
            run_dask(plan, pending, self.chunk_function, self.scheduler, self.workers, store, failures, tracker)
        if failures:
            first = min(failures)
            raise SimulationError(
                f"tune: {len(failures)} of {plan.n_chunks} chunks of population {self.generation} failed "
                f"(first: chunk {first}: {failures[first]}); rerun the same command to resume"
            )
        self.generation += 1
        table = pd.concat([tables[k] for k in range(plan.n_chunks)], ignore_index=True)
        return table.sort_values("run", kind="stable").to_dict("records")


def _check_stored(table, meta: Sequence[Mapping[str, Any]], path: Path) -> None:
    keys = [k for k in meta[0] if k not in ("run",)] if meta else []
    if len(table) != len(meta):
        raise ConfigError(f"--out: {path} holds {len(table)} runs, expected {len(meta)}; use another --out")
    for key in keys:
        stored = table[key].to_numpy()
        wanted = np.array([m[key] for m in meta])
        same = np.allclose(stored.astype(float), wanted.astype(float), rtol=1e-12, atol=0.0)
        if not same:
            raise ConfigError(f"--out: {path} holds other candidates ({key} differs); use another --out")
