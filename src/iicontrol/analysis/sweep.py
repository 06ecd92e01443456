"""Parameter sweeps (SPEC 6.15): grids, chunked batches, local and Dask executors, resume.

Grid syntax (``--grid``, several form their Cartesian product)::

    key=start:stop:num        inclusive linear grid (numpy.linspace)
    key=start:stop:num:log    geometric grid, start > 0 and stop > 0 (numpy.geomspace)
    key=v1,v2,...             explicit values, each a TOML literal (bare words are strings)

``key`` is any dotted configuration path (``uncertainty.k_r.amplitude``, ``inner.mu``).
``seeds = N`` runs every grid point with ``sim.seed = base_seed + 0 … N−1`` (SPEC 6.15;
``base_seed`` is the configured seed). Every combination of variant × grid point × seed
is one run; runs are numbered in that order (variant outermost, seed innermost) and cut
into chunks of ``chunk_size`` runs, each chunk one batch of the compiled kernel without
time series.

Output directory::

    DIR/sweep.json          the sweep's definition, fingerprint and status
    DIR/chunks/chunk-NNNNN.parquet   one file per finished chunk (written atomically)
    DIR/results.parquet     one row per run, written when every chunk has finished

Resume: rerunning the same sweep into the same directory skips the chunks whose files
exist; a directory holding a different sweep is refused. An interrupt (Ctrl-C) keeps
every finished chunk. A chunk that raises is reported after the others have run
(:class:`SweepError`) and is retried by the next run.

Determinism (SPEC 6.10): an element's numbers depend only on its own configuration and
seed, so the table is identical, bit for bit, for any chunk size and either executor.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, SimulationError
from ..quadrotor.config import QuadrotorConfig, parse_value, validate_quadrotor

#: Environment variable naming chunk indices that fail on purpose (comma-separated), for tests.
FAIL_ENV = "IICONTROL_SWEEP_FAIL_CHUNKS"
EXECUTORS = ("local", "dask")
MANIFEST = "sweep.json"
RESULTS = "results.parquet"
CHUNKS = "chunks"
_VERSION = 1
#: Leading columns of a results table (then the grid keys, then the metrics).
META_COLUMNS = ("run", "variant", "controller", "seed")
#: Metric columns in SPEC 6.9 order (others follow, sorted).
METRIC_ORDER = (
    "status", "stable", "diverged_at", "diverged_reason", "t_end", "pos_err_rms", "att_err_rms",
    "pos_err_rms_after_10", "pos_err_max_20_30", "pos_err_max", "att_err_max", "pos_err_max_last_10",
    "att_err_max_last_10", "effort_tau", "effort_thrust", "tv_tau", "rotor_force_min", "rotor_force_max",
    "clipped_steps",
)  # fmt: skip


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


class InjectedChunkFailure(RuntimeError):
    """Raised on purpose by a chunk listed in ``fail_chunks`` (tests of resume)."""


# --------------------------------------------------------------------------- grids
@dataclass(frozen=True)
class GridAxis:
    """One ``--grid`` axis: a dotted key and its values."""

    key: str
    values: tuple[Any, ...]


def _split_top_level(text: str) -> list[str]:
    """Split on commas outside brackets (so ``[0.5, 0, 0]`` stays one value)."""
    parts, depth, cur = [], 0, []
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    parts.append("".join(cur))
    return [p.strip() for p in parts]


def _number(text: str, what: str, spec: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise ConfigError(f"--grid {spec}: {what} must be a number (got {text!r})") from None
    if not math.isfinite(value):
        raise ConfigError(f"--grid {spec}: {what} must be finite (got {text!r})")
    return value


def parse_grid(text: str) -> GridAxis:
    """Parse one ``--grid`` option (syntax in the module docstring).

    Raises:
        ConfigError: Naming the option and the expected syntax.

    """
    if "=" not in text:
        raise ConfigError(f"--grid: expected key=start:stop:num[:log] or key=v1,v2,... (got {text!r})")
    key, _, spec = text.partition("=")
    key, spec = key.strip(), spec.strip()
    if not key or any(not p for p in key.split(".")):
        raise ConfigError(f"--grid {text}: malformed key {key!r}")
    if not spec:
        raise ConfigError(f"--grid {text}: no values")
    if ":" in spec and not spec.startswith(("[", '"', "'")):
        parts = spec.split(":")
        if len(parts) not in (3, 4) or (len(parts) == 4 and parts[3].strip() != "log"):
            raise ConfigError(f"--grid {text}: expected start:stop:num or start:stop:num:log")
        start = _number(parts[0], "start", text)
        stop = _number(parts[1], "stop", text)
        try:
            num = int(parts[2])
        except ValueError:
            raise ConfigError(f"--grid {text}: num must be an integer >= 1 (got {parts[2]!r})") from None
        if num < 1:
            raise ConfigError(f"--grid {text}: num must be an integer >= 1 (got {num})")
        if len(parts) == 4:
            if start <= 0 or stop <= 0:
                raise ConfigError(f"--grid {text}: a log grid needs start > 0 and stop > 0")
            values = np.geomspace(start, stop, num)
        else:
            values = np.linspace(start, stop, num)
        return GridAxis(key, tuple(float(v) for v in values))
    return GridAxis(key, tuple(parse_value(v) for v in _split_top_level(spec)))


def grid_points(axes: Sequence[GridAxis]) -> list[dict[str, Any]]:
    """Cartesian product of the axes (first axis outermost), as dotted-key dicts."""
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        dup = next(k for k in keys if keys.count(k) > 1)
        raise ConfigError(f"--grid: key {dup!r} is given twice")
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(a.values for a in axes))]


# --------------------------------------------------------------------------- plan
def _needs_text(values: Sequence[Any]) -> bool:
    """Whether an axis's values go into the table as JSON text (lists, tables or mixed types)."""
    if all(isinstance(v, bool) for v in values) or all(isinstance(v, str) for v in values):
        return False
    return not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values)


def _column_value(value: Any, text: bool) -> Any:
    return json.dumps(value) if text else value


@dataclass
class SweepPlan:
    """Every run of a sweep, validated, with its metadata.

    Attributes:
        scenario: Scenario name.
        variants: Variant names.
        axes: Grid axes.
        seeds: Seeds per grid point.
        overrides: ``--set`` overrides applied to every run.
        chunk_size: Runs per chunk.
        configs: Validated configuration of every run.
        meta: Metadata row of every run (run, variant, controller, seed, grid values).
        fingerprint: Hash of the definition (scenario content, variants, grid, seeds, chunking).

    """

    scenario: str
    variants: list[str]
    axes: list[GridAxis]
    seeds: int
    overrides: dict[str, Any]
    chunk_size: int
    configs: list[QuadrotorConfig] = field(repr=False)
    meta: list[dict[str, Any]] = field(repr=False)
    fingerprint: str = ""

    @property
    def n_chunks(self) -> int:
        """Number of chunks."""
        return math.ceil(len(self.configs) / self.chunk_size)

    def chunk(self, k: int) -> tuple[list[QuadrotorConfig], list[dict[str, Any]]]:
        """Return the configurations and metadata of chunk ``k``."""
        s = slice(k * self.chunk_size, (k + 1) * self.chunk_size)
        return self.configs[s], self.meta[s]

    def definition(self) -> dict[str, Any]:
        """JSON-serialisable definition (stored in ``sweep.json``)."""
        return {
            "scenario": self.scenario, "variants": self.variants,
            "grid": [{"key": a.key, "values": list(a.values)} for a in self.axes], "seeds": self.seeds,
            "overrides": self.overrides, "chunk_size": self.chunk_size, "runs": len(self.configs),
            "chunks": self.n_chunks,
        }  # fmt: skip


def plan_sweep(
    scenario: str | Path,
    grid: Sequence[str | GridAxis],
    *,
    seeds: int = 1,
    variants: Sequence[str] | None = None,
    overrides: Mapping[str, Any] | None = None,
    chunk_size: int = 100,
) -> SweepPlan:
    """Resolve and validate every run of a sweep (nothing is simulated).

    Raises:
        ConfigError: On a bad grid, seed count, chunk size, variant or configuration value.

    """
    from ..scenarios.registry import load_scenario

    if not isinstance(seeds, int) or seeds < 1:
        raise ConfigError(f"--seeds: must be an integer >= 1 (got {seeds!r})")
    if not isinstance(chunk_size, int) or chunk_size < 1:
        raise ConfigError(f"--chunk-size: must be an integer >= 1 (got {chunk_size!r})")
    scn = load_scenario(scenario)
    if scn.plant != "quadrotor":
        raise ConfigError(
            f"sweep: scenario {scn.name} is a {scn.plant} scenario; sweeps run quadrotor scenarios"
        )
    names = list(variants) if variants else scn.variant_names()
    for v in names:
        if scn.variants and v not in scn.variants:
            raise ConfigError(
                f"--variant: unknown variant {v!r} of {scn.name}; allowed: {', '.join(scn.variants)}"
            )
    axes = [g if isinstance(g, GridAxis) else parse_grid(g) for g in grid]
    points = grid_points(axes) if axes else [{}]
    user = dict(overrides or {})
    configs: list[QuadrotorConfig] = []
    meta: list[dict[str, Any]] = []
    text_axes = {a.key: _needs_text(a.values) for a in axes}
    for variant in names:
        for point in points:
            data = scn.resolve(variant, {**user, **point, "sim.keep_timeseries": False})
            base_seed = data["sim"].get("seed", 0)
            if isinstance(base_seed, float) and base_seed.is_integer():
                base_seed = int(base_seed)
            for s in range(seeds):
                if isinstance(base_seed, int) and not isinstance(base_seed, bool):
                    data["sim"]["seed"] = base_seed + s
                try:
                    cfg = validate_quadrotor(data)
                except ConfigError as exc:
                    where = ", ".join(f"{k}={v!r}" for k, v in point.items())
                    raise ConfigError(f"{scn.name}/{variant} at {where or 'the base point'}: {exc}") from None
                configs.append(cfg)
                meta.append(
                    {
                        "run": len(meta),
                        "variant": variant,
                        "controller": cfg.inner.controller,
                        "seed": cfg.sim.seed,
                    }
                    | {k: _column_value(v, text_axes[k]) for k, v in point.items()}
                )
    plan = SweepPlan(scn.name, names, axes, seeds, user, chunk_size, configs, meta)
    ident = {"v": _VERSION, **plan.definition(), "base": scn.base,
             "variant_tables": {v: scn.variants.get(v, {}) for v in names}}  # fmt: skip
    plan.fingerprint = hashlib.sha256(json.dumps(ident, sort_keys=True, default=str).encode()).hexdigest()
    return plan


# --------------------------------------------------------------------------- one chunk
def run_chunk(
    index: int,
    configs: Sequence[QuadrotorConfig],
    meta: Sequence[Mapping[str, Any]],
    *,
    fail: bool = False,
    numba_threads: int | None = None,
):
    """Simulate one chunk (one kernel batch per group of shared ``[sim]`` settings) -> DataFrame.

    Runs on the calling process or on a Dask worker; it only reads its arguments.

    Raises:
        InjectedChunkFailure: When ``fail`` is set (tests of resume).

    """
    import pandas as pd

    from ..quadrotor.simulate import _SHARED, metrics_from_row, run_kernel

    if fail:
        raise InjectedChunkFailure(f"chunk {index}: failure injected on purpose ({FAIL_ENV})")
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


# --------------------------------------------------------------------------- the sweep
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


def _fail_set(fail_chunks: Iterable[int] | None) -> set[int]:
    out = set(int(k) for k in (fail_chunks or ()))
    env = os.environ.get(FAIL_ENV, "").strip()
    if env:
        try:
            out |= {int(k) for k in env.split(",") if k.strip()}
        except ValueError:
            raise ConfigError(f"{FAIL_ENV}: expected comma-separated chunk indices (got {env!r})") from None
    return out


def _prepare_directory(out: Path, plan: SweepPlan) -> set[int]:
    """Create or check ``out``; return the indices of chunks already finished there."""
    from ..io import ensure_writable_parent, write_json

    out = Path(out)
    ensure_writable_parent(out / MANIFEST)
    manifest = out / MANIFEST
    if manifest.exists():
        try:
            old = json.loads(manifest.read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(f"--out: {manifest} is unreadable ({exc}); choose another directory") from None
        if old.get("fingerprint") != plan.fingerprint:
            raise ConfigError(
                f"--out: {out} holds a different sweep (scenario {old.get('scenario')!r}, "
                f"{old.get('runs')} runs, chunk size {old.get('chunk_size')}); use another --out or delete it"
            )
    elif out.exists() and any(out.iterdir()):
        raise ConfigError(f"--out: {out} exists and is not a sweep directory; use another --out")
    (out / CHUNKS).mkdir(parents=True, exist_ok=True)
    if not manifest.exists():
        write_json(manifest, {"fingerprint": plan.fingerprint, "status": "running", **plan.definition()})
    done = set()
    for k in range(plan.n_chunks):
        if (out / CHUNKS / f"chunk-{k:05d}.parquet").is_file():
            done.add(k)
    return done


def _write_chunk(out: Path, k: int, table) -> None:
    from ..io import atomic_write_path

    with atomic_write_path(Path(out) / CHUNKS / f"chunk-{k:05d}.parquet") as tmp:
        table.to_parquet(tmp, index=False)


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
    fail_chunks: Iterable[int] | None = None,
    on_chunk: Callable[[int, Any], None] | None = None,
) -> SweepOutcome:
    """Run a sweep (SPEC 6.15) and return its table; resumable when ``out`` is given.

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
        fail_chunks: Chunk indices that raise on purpose (also from ``IICONTROL_SWEEP_FAIL_CHUNKS``).
        on_chunk: Called as ``on_chunk(k, table)`` after chunk ``k`` is stored.

    Raises:
        ConfigError: On bad input (before anything runs).
        SweepError: When chunks failed (the others are kept; rerun to resume).
        SweepInterrupted: On Ctrl-C (finished chunks are kept).

    """
    import pandas as pd

    from .executors import SweepProgress, run_dask

    if executor not in EXECUTORS:
        raise ConfigError(f"--executor: unknown executor {executor!r}; allowed: {', '.join(EXECUTORS)}")
    if scheduler is not None and executor != "dask":
        raise ConfigError("--scheduler: needs --executor dask")
    if workers is not None and (not isinstance(workers, int) or workers < 1):
        raise ConfigError(f"--workers: must be an integer >= 1 (got {workers!r})")
    fails = _fail_set(fail_chunks)
    plan = plan_sweep(
        scenario, grid, seeds=seeds, variants=variants, overrides=overrides, chunk_size=chunk_size
    )
    out_path = Path(out) if out is not None else None
    done = _prepare_directory(out_path, plan) if out_path is not None else set()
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
            _write_chunk(out_path, k, table)
        tables[k] = table
        ran.append(k)
        steps += int(np.rint(table["t_end"].to_numpy(float) / dts[k]).sum())
        tracker.chunk_done(table)
        if on_chunk is not None:
            on_chunk(k, table)

    with tracker:
        try:
            if executor == "local":
                for k in pending:
                    cfgs, meta = plan.chunk(k)
                    try:
                        table = run_chunk(k, cfgs, meta, fail=k in fails)
                    except Exception as exc:  # noqa: BLE001 - any chunk error is reported, others go on
                        failures[k] = f"{type(exc).__name__}: {exc}"
                        tracker.chunk_failed()
                        continue
                    store(k, table)
            else:
                run_dask(plan, pending, fails, scheduler, workers, store, failures, tracker)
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
        tables[k] = pd.read_parquet(out_path / CHUNKS / f"chunk-{k:05d}.parquet")
    # Round-trip through Parquet so that in-memory and on-disk tables are the same data.
    table = normalise(pd.concat([tables[k] for k in range(plan.n_chunks)], ignore_index=True))
    table = table.sort_values("run", kind="stable").reset_index(drop=True)
    outcome = SweepOutcome(table, out_path, sorted(ran), sorted(done), wall, steps, plan)
    if out_path is not None:
        from ..io import atomic_write_path, write_json

        with atomic_write_path(out_path / RESULTS) as tmp:
            table.to_parquet(tmp, index=False)
        write_json(out_path / MANIFEST, {"fingerprint": plan.fingerprint, "status": "complete",
                                         **plan.definition(), "last_run": outcome.summary()})  # fmt: skip
    return outcome
