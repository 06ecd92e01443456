"""The plan of a sweep: every run (variant × grid point × seed) validated, numbered and cut into chunks.

Runs are numbered variant outermost, seed innermost; ``seeds = N`` runs every grid point
with ``sim.seed = base_seed + 0 … N−1`` (``base_seed`` is the configured seed). The plan's
fingerprint hashes its definition and the package version, so a sweep directory can be resumed
only by the same sweep of the same iicontrol. A sweep of more than :data:`MAX_RUNS` runs is
refused before anything is allocated.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ...errors import ConfigError
from ...quadrotor.config import QuadrotorConfig
from ...scenarios.registry import load_scenario
from ...version import __version__
from .grid import GridAxis, column_value, grid_points, needs_text, parse_grid

_VERSION = 1
MAX_RUNS = 200_000
"""Largest number of runs (variants × grid points × seeds) one sweep may plan: every run's validated
configuration is held in memory (a few kB each); split a larger study into several sweeps."""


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
        fingerprint: Hash of the definition (scenario content, variants, grid, seeds, chunking, version).
        version: The iicontrol version that planned it (part of the fingerprint).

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
    version: str = __version__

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


def check_size(variants: int, axis_lengths: Sequence[int], seeds: int) -> int:
    """Return the number of runs of a sweep; refused above :data:`MAX_RUNS` (before anything is allocated).

    Raises:
        ConfigError: Naming the size, its factors and the limit.

    """
    runs = variants * math.prod(axis_lengths) * seeds
    if runs > MAX_RUNS:
        factors = " × ".join(str(n) for n in [variants, *axis_lengths, seeds])
        raise ConfigError(
            f"--grid: the sweep has {runs} runs (variants × grid axes × seeds = {factors}); at most {MAX_RUNS} "
            "allowed: split it into several sweeps or use fewer grid points or seeds"
        )
    return runs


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
    check_size(len(names), [len(a.values) for a in axes], seeds)
    points = grid_points(axes) if axes else [{}]
    user = dict(overrides or {})
    configs: list[QuadrotorConfig] = []
    meta: list[dict[str, Any]] = []
    text_axes = {a.key: needs_text(a.values) for a in axes}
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
                    cfg = scn.config_from(data)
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
                    | {k: column_value(v, text_axes[k]) for k, v in point.items()}
                )
    plan = SweepPlan(scn.name, names, axes, seeds, user, chunk_size, configs, meta, version=__version__)
    ident = {"v": _VERSION, "iicontrol": plan.version, **plan.definition(), "base": scn.base,
             "variant_tables": {v: scn.variants.get(v, {}) for v in names}}  # fmt: skip
    plan.fingerprint = hashlib.sha256(json.dumps(ident, sort_keys=True, default=str).encode()).hexdigest()
    return plan
