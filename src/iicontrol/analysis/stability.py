"""Stability under time-varying uncertainty: the stability criterion, ``A*`` by bisection, stability maps.

docs/model.md (Stability criterion and A*): a run is *stable* when it ends ``ok`` and its position error over the last
10 s stays below 0.5 m (``metrics["stable"]``, computed inside the compiled loop).
The chapter 5 uncertainty (docs/model.md, Uncertainty and disturbances) is ``k_r(t) = k_r (1 + A sin(2 m t))`` and
``I_R(t) = I_R (1 + A sin(3 m t))`` with relative amplitude ``A`` and frequency
multiplier ``m`` (1 by default), plus the bounded disturbance ``d(t)``.

``A*`` is the smallest ``A`` at which ``backstepping`` is not stable (seed 0, default
frequencies). :func:`find_a_star` evaluates a coarse logarithmic grid of amplitudes in
one batch, then narrows the first stable → unstable bracket with several interior
points per batch until its relative width is at most ``rel_tol`` (1 %). Stability need
not be monotone in ``A``: the search reports any stable amplitude above ``A*`` it saw
(``non_monotone``). When every amplitude up to ``a_max`` is stable, ``A*`` is None and
the report says so; nothing forces the thesis's result.

:func:`stability_map` runs a grid amplitude × frequency multiplier for several
controllers, every grid point one batch element (time series not kept).
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..overrides import apply_overrides
from ..quadrotor.config import QuadrotorConfig, validate_quadrotor

#: Parameters whose relative amplitude A is varied, with their default frequencies, rad/s (thesis 5.4.2).
DEFAULT_FREQUENCIES: dict[str, float] = {"k_r": 2.0, "I_R": 3.0}
#: Metric columns kept in stability tables.
MAP_METRICS = (
    "stable",
    "status",
    "diverged_at",
    "diverged_reason",
    "pos_err_max_last_10",
    "att_err_max_last_10",
)


def vary(cfg: QuadrotorConfig, overrides: Mapping[str, Any]) -> QuadrotorConfig:
    """Return a validated copy of ``cfg`` with dotted-key overrides applied."""
    return validate_quadrotor(apply_overrides(cfg.to_dict(), dict(overrides)))


def uncertainty_overrides(
    cfg: QuadrotorConfig,
    amplitude: float,
    multiplier: float = 1.0,
    parameters: Sequence[str] = ("k_r", "I_R"),
) -> dict[str, Any]:
    """Dotted overrides setting relative amplitude ``A`` and frequency multiplier on ``parameters``.

    The base frequency of each parameter is its configured one (``[uncertainty.<p>]``),
    or the default (2 rad/s for ``k_r``, 3 rad/s for ``I_R``) when the
    configuration has no entry (a ``sine``, relative entry is then created).
    """
    out: dict[str, Any] = {}
    for name in parameters:
        entry = cfg.uncertainty.get(name)
        if entry is None:
            if name not in DEFAULT_FREQUENCIES:
                raise ConfigError(
                    f"uncertainty.{name}: no entry to vary; add [uncertainty.{name}] to the scenario"
                )
            out[f"uncertainty.{name}.kind"] = "sine"
            out[f"uncertainty.{name}.relative"] = True
            base = DEFAULT_FREQUENCIES[name]
        else:
            base = entry.frequency
        out[f"uncertainty.{name}.amplitude"] = float(amplitude)
        out[f"uncertainty.{name}.frequency"] = float(base * multiplier)
    return out


def run_metrics(
    configs: Sequence[QuadrotorConfig],
    *,
    chunk_size: int = 256,
    on_chunk: Callable[[int], None] | None = None,
) -> list[dict[str, Any]]:
    """Metrics of every configuration, run as batches without time series.

    Args:
        configs: Validated configurations (sharing their ``[sim]`` settings per chunk).
        chunk_size: Batch elements per kernel call (only progress granularity depends on it).
        on_chunk: Called with the number of runs finished after each chunk.

    """
    from ..quadrotor.simulate import metrics_from_row, run_kernel

    out: list[dict[str, Any]] = []
    for start in range(0, len(configs), chunk_size):
        part = list(configs[start : start + chunk_size])
        batch = run_kernel(part, keep_timeseries=False)
        out += [metrics_from_row(row, cfg) for cfg, row in zip(part, batch.metrics, strict=True)]
        if on_chunk is not None:
            on_chunk(len(part))
    return out


@dataclass
class AStarSearch:
    """Outcome of the ``A*`` search (docs/model.md, Stability criterion and A*).

    Attributes:
        controller: Controller searched (``backstepping`` for ``A*``).
        a_star: Smallest unstable amplitude found (upper end of the final bracket), or None
            when every amplitude up to ``a_max`` was stable.
        a_stable: Largest stable amplitude below ``a_star`` (lower end of the bracket).
        a_max: Largest amplitude tried.
        rel_tol: Target relative width of the bracket.
        stable_up_to_a_max: True when no tested amplitude was unstable.
        non_monotone: True when some amplitude above ``a_star`` was stable.
        evaluations: Every run: amplitude, stable, status, diverged_at, diverged_reason, round.

    """

    controller: str
    a_star: float | None
    a_stable: float | None
    a_max: float
    rel_tol: float
    stable_up_to_a_max: bool
    non_monotone: bool
    evaluations: list[dict[str, Any]] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON-serialisable content."""
        return asdict(self)


_A_STAR_CACHE: dict[str, AStarSearch] = {}


def _cache_key(cfg: QuadrotorConfig, **settings: Any) -> str:
    text = json.dumps({"cfg": cfg.to_dict(), **settings}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def find_a_star(
    cfg: QuadrotorConfig,
    *,
    controller: str = "backstepping",
    a_min: float = 1e-2,
    a_max: float = 50.0,
    rel_tol: float = 0.01,
    coarse: int = 16,
    per_round: int = 3,
    parameters: Sequence[str] = ("k_r", "I_R"),
    multiplier: float = 1.0,
    use_cache: bool = True,
) -> AStarSearch:
    """Smallest relative amplitude at which ``controller`` is not stable, to ``rel_tol``.

    Args:
        cfg: Base configuration (its seed, disturbance and frequencies are used as given).
        controller: Inner-loop controller to test.
        a_min: Smallest amplitude of the coarse grid (> 0); ``A = 0`` is always tested too.
        a_max: Largest amplitude tried (default 50).
        rel_tol: Stop when ``(hi − lo) ≤ rel_tol · hi`` for the bracket ``[lo, hi]``.
        coarse: Number of log-spaced amplitudes in ``[a_min, a_max]`` of the first batch.
        per_round: Interior points per refinement batch (the bracket shrinks ``per_round + 1`` times).
        parameters: Parameters that get amplitude ``A``.
        multiplier: Frequency multiplier.
        use_cache: Reuse an earlier search with identical inputs in this process.

    Raises:
        ConfigError: On a bad search setting.

    """
    if not (0 < a_min < a_max) or not math.isfinite(a_max):
        raise ConfigError(f"a_max: need 0 < a_min < a_max (got a_min={a_min}, a_max={a_max})")
    if not (0 < rel_tol < 1):
        raise ConfigError(f"rel_tol: must be in (0, 1) (got {rel_tol})")
    if coarse < 2 or per_round < 1:
        raise ConfigError(
            f"coarse, per_round: need coarse >= 2, per_round >= 1 (got {coarse}, {per_round})"
        )
    base = vary(cfg, {"inner.controller": controller, "sim.keep_timeseries": False})
    settings = dict(controller=controller, a_min=a_min, a_max=a_max, rel_tol=rel_tol, coarse=coarse,
                    per_round=per_round, parameters=list(parameters), multiplier=multiplier)  # fmt: skip
    key = _cache_key(base, **settings)
    if use_cache and key in _A_STAR_CACHE:
        return _A_STAR_CACHE[key]
    seen: dict[float, bool] = {}
    evaluations: list[dict[str, Any]] = []

    def evaluate(amplitudes: Iterable[float], round_no: int) -> None:
        amps = [float(a) for a in amplitudes if float(a) not in seen]
        configs = [vary(base, uncertainty_overrides(base, a, multiplier, parameters)) for a in amps]
        for a, m in zip(amps, run_metrics(configs), strict=True):
            seen[a] = bool(m["stable"])
            evaluations.append({"amplitude": a, "round": round_no, **{k: m.get(k) for k in MAP_METRICS}})

    grid = [0.0, *np.geomspace(a_min, a_max, coarse).tolist()]
    evaluate(grid, 0)
    first_bad = next((a for a in grid if not seen[a]), None)
    if first_bad is None:
        result = AStarSearch(controller, None, max(grid), a_max, rel_tol, True, False, evaluations)
    else:
        lo = max((a for a in grid if a < first_bad), default=None)
        hi = first_bad
        round_no = 0
        while lo is not None and hi - lo > rel_tol * hi:
            round_no += 1
            interior = [lo + (hi - lo) * (k + 1) / (per_round + 1) for k in range(per_round)]
            evaluate(interior, round_no)
            points = sorted(a for a in seen if lo <= a <= hi)
            bad = next(a for a in points if not seen[a])
            lo = max(a for a in points if a < bad)
            hi = bad
        non_monotone = any(stable and a > hi for a, stable in seen.items())
        result = AStarSearch(controller, hi, lo, a_max, rel_tol, False, non_monotone, evaluations)
    _A_STAR_CACHE[key] = result
    return result


def stability_map(
    configs: Mapping[str, QuadrotorConfig],
    *,
    amplitudes: Sequence[float],
    multipliers: Sequence[float],
    parameters: Sequence[str] = ("k_r", "I_R"),
    chunk_size: int = 240,
    on_chunk: Callable[[int], None] | None = None,
):
    """Stability over amplitude × frequency multiplier for each configuration (one run per point).

    Args:
        configs: Label (the table's ``controller`` column) -> base configuration with its
            inner-loop controller set.
        amplitudes: Relative amplitudes A.
        multipliers: Frequency multipliers m (on every varied parameter's base frequency).
        parameters: Parameters that get amplitude A.
        chunk_size: Batch elements per kernel call.
        on_chunk: Progress callback (runs finished per chunk).

    Returns:
        A pandas DataFrame with columns ``controller``, ``amplitude``, ``frequency_multiplier``
        and :data:`MAP_METRICS` (``diverged_at`` NaN for stable runs).

    """
    import pandas as pd

    rows: list[dict[str, Any]] = []
    runs: list[QuadrotorConfig] = []
    for label, cfg in configs.items():
        base = vary(cfg, {"sim.keep_timeseries": False})
        for m in multipliers:
            for a in amplitudes:
                runs.append(vary(base, uncertainty_overrides(base, a, m, parameters)))
                rows.append({"controller": label, "amplitude": float(a), "frequency_multiplier": float(m)})
    for row, met in zip(rows, run_metrics(runs, chunk_size=chunk_size, on_chunk=on_chunk), strict=True):
        row.update({k: met.get(k) for k in MAP_METRICS})
    table = pd.DataFrame(rows)
    table["diverged_at"] = table["diverged_at"].astype(float)
    table["stable"] = table["stable"].astype(bool)
    return table


def boundaries(table) -> dict[str, dict[str, float | None]]:
    """Smallest unstable amplitude per controller and frequency multiplier (None: none unstable)."""
    out: dict[str, dict[str, float | None]] = {}
    for controller, own in table.groupby("controller", sort=False):
        per: dict[str, float | None] = {}
        for m, rows in own.groupby("frequency_multiplier"):
            bad = rows.loc[~rows["stable"].astype(bool), "amplitude"]
            per[f"{float(m):g}"] = float(bad.min()) if len(bad) else None
        out[str(controller)] = per
    return out


def map_counts(table) -> dict[str, dict[str, Any]]:
    """Per controller of a :func:`stability_map` table: the counts the report and summaries read.

    Returns:
        Controller -> ``runs``, ``stable`` (number of stable grid points), ``smallest_unstable_A_at_m1``
        (the boundary at the default frequencies) and ``smallest_unstable_A_any_m`` (None: every tested
        amplitude was stable).

    """
    bounds = boundaries(table)
    out: dict[str, dict[str, Any]] = {}
    for controller, own in table.groupby("controller", sort=False):
        per = bounds[str(controller)]
        out[str(controller)] = {
            "runs": len(own),
            "stable": int(own["stable"].sum()),
            "smallest_unstable_A_at_m1": per.get("1"),
            "smallest_unstable_A_any_m": min((a for a in per.values() if a is not None), default=None),
        }
    return out
