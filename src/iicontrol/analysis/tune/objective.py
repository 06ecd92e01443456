"""Objectives of a tuning: metrics, the divergence penalty, constraints and robust aggregation.

An objective is a metric of the engine (docs/model.md, Metrics), minimised; a per-axis metric
(``vel_est_err_std``) counts as the mean of its three axes, as the report reads it.

**Infeasible candidates.** A candidate is infeasible when any of its runs diverged
(docs/model.md, Exit status) or when it violates a constraint. Its infeasibility
``d + c`` adds the *divergence* ``d = 1 − mean(t_end)/horizon`` over its runs (earlier
divergence: larger ``d``) and the relative *constraint violation* ``c = max(0, value/limit − 1)``.
The single-objective score of an infeasible candidate is ``PENALTY · (1 + d + c)``, above
every feasible score, so infeasible candidates rank after every feasible one and among
themselves by when they diverged; the multi-objective optimiser receives ``d + c`` as its
constraint value (feasible: 0).

**Robust tuning.** ``--robust mean:N``, ``worst:N`` or ``cvar:ALPHA:N`` evaluates every
candidate on ``N`` seeds (the scenario's seed and the ``N − 1`` following ones: each seed is a
new realisation of every random signal, i.e. of the scenario's random uncertainty, disturbance
and sensor noise; docs/model.md, Random streams) and aggregates each objective over them by
the mean, the largest value, or the conditional value at risk (the mean of the worst
``ceil(ALPHA · N)`` values).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ConfigError

PENALTY = 1e9
"""Score of an infeasible candidate before its infeasibility is added (far above any metric)."""
LIMIT_RTOL = 1e-9
"""A constrained quantity within this relative distance above its limit counts as on it (rounding)."""
AGGREGATES = ("mean", "worst", "cvar")
#: Metrics that are not objectives (status, times, flags and counts).
_NOT_OBJECTIVES = ("status", "diverged_at", "diverged_reason", "t_end", "stable")


def objective_names() -> list[str]:
    """Metrics that can be tuned on (docs/model.md, Metrics)."""
    from ...quadrotor.simulate import METRICS

    return [q.name for q in METRICS if q.name not in _NOT_OBJECTIVES]


def check_objectives(objectives: Sequence[str]) -> list[str]:
    """Validate one or two objective names.

    Raises:
        ConfigError: For none, more than two, a repeated or an unknown metric.

    """
    names = list(objectives)
    if not 1 <= len(names) <= 2:
        raise ConfigError(f"--objective: give one or two metrics (got {len(names)})")
    if len(set(names)) != len(names):
        raise ConfigError(f"--objective: {names[0]} given twice")
    allowed = objective_names()
    for n in names:
        if n not in allowed:
            raise ConfigError(f"--objective: unknown metric {n!r}; allowed: {', '.join(allowed)}")
    return names


def metric_value(row: Mapping[str, Any], name: str) -> float:
    """One objective value from a flat metrics row (per-axis metrics: the mean of ``name_x/y/z``); NaN if absent."""
    if name in row and row[name] is not None:
        value = float(row[name])
        return value if math.isfinite(value) else math.nan
    axes = [row.get(f"{name}_{a}") for a in "xyz"]
    if all(v is not None and math.isfinite(float(v)) for v in axes):
        return float(np.mean([float(v) for v in axes]))  # type: ignore[arg-type]
    return math.nan


@dataclass(frozen=True)
class RobustSpec:
    """How a candidate's runs over seeds are aggregated.

    Attributes:
        aggregate: ``mean``, ``worst`` or ``cvar``.
        samples: Seeds per candidate.
        alpha: CVaR level (share of the worst samples averaged), ``cvar`` only.

    """

    aggregate: str = "mean"
    samples: int = 1
    alpha: float = 1.0

    def describe(self) -> str:
        """``mean over 4 seeds``, ``CVaR 0.25 over 8 seeds``."""
        if self.samples == 1:
            return "one seed"
        if self.aggregate == "cvar":
            return f"CVaR {self.alpha:g} over {self.samples} seeds"
        return f"{self.aggregate} over {self.samples} seeds"

    def to_dict(self) -> dict[str, Any]:
        """Plain data (for ``tune.json``)."""
        return {"aggregate": self.aggregate, "samples": self.samples, "alpha": self.alpha}

    def reduce(self, values: np.ndarray) -> float:
        """Aggregate one objective's values over the samples, shape (samples,)."""
        v = np.asarray(values, dtype=float)
        if self.aggregate == "worst":
            return float(v.max())
        if self.aggregate == "cvar":
            k = max(1, math.ceil(self.alpha * v.size))
            return float(np.sort(v)[-k:].mean())
        return float(v.mean())


def parse_robust(text: str | None) -> RobustSpec:
    """Parse ``--robust`` (``mean:N``, ``worst:N``, ``cvar:ALPHA:N``; None: one seed).

    Raises:
        ConfigError: Naming the option and the allowed forms.

    """
    if text is None:
        return RobustSpec()
    usage = "expected mean:N, worst:N or cvar:ALPHA:N (N seeds >= 1, 0 < ALPHA <= 1)"
    parts = [p.strip() for p in str(text).split(":")]
    kind = parts[0]
    if kind not in AGGREGATES or len(parts) != (3 if kind == "cvar" else 2):
        raise ConfigError(f"--robust {text}: {usage}")
    try:
        samples = int(parts[-1])
        alpha = float(parts[1]) if kind == "cvar" else 1.0
    except ValueError:
        raise ConfigError(f"--robust {text}: {usage}") from None
    if samples < 1 or not 0 < alpha <= 1:
        raise ConfigError(f"--robust {text}: {usage}")
    return RobustSpec(kind, samples, alpha)


@dataclass
class Scored:
    """The objectives of a population, one row per candidate.

    Attributes:
        values: Aggregated objective values, shape (S, n_objectives) (NaN where a run diverged).
        infeasibility: ``d + c`` of each candidate, shape (S,) (0: feasible).
        divergence: ``d`` of each candidate, shape (S,).
        violation: ``c`` of each candidate, shape (S,).
        constraint: The constrained quantity of each candidate, shape (S,) (NaN without a constraint).

    """

    values: np.ndarray
    infeasibility: np.ndarray
    divergence: np.ndarray
    violation: np.ndarray
    constraint: np.ndarray

    @property
    def feasible(self) -> np.ndarray:
        """Feasible candidates, shape (S,) bool."""
        return self.infeasibility <= 0.0

    def score(self) -> np.ndarray:
        """Single-objective score (first objective; infeasible: ``PENALTY (1 + d + c)``), shape (S,)."""
        out = self.values[:, 0].copy()
        bad = ~self.feasible | ~np.isfinite(out)
        out[bad] = PENALTY * (1.0 + self.infeasibility[bad])
        return out


def score_population(
    rows: Sequence[Mapping[str, Any]],
    n_candidates: int,
    objectives: Sequence[str],
    robust: RobustSpec,
    horizon: float,
    constraint: np.ndarray | None = None,
    limit: float | None = None,
) -> Scored:
    """Aggregate the runs of a population (candidate-major, ``robust.samples`` runs each).

    Args:
        rows: Flat metrics rows, ``n_candidates * robust.samples`` of them, candidate ``i``'s
            runs at ``i * samples ... (i + 1) * samples - 1``.
        n_candidates: Candidates S.
        objectives: Metric names.
        robust: Aggregation over the samples.
        horizon: Simulated duration of each run, s.
        constraint: Constrained quantity of each candidate, shape (S,), or None.
        limit: Its upper limit (with ``constraint``).

    """
    n = robust.samples
    values = np.full((n_candidates, len(objectives)), np.nan)
    divergence = np.zeros(n_candidates)
    for i in range(n_candidates):
        own = rows[i * n : (i + 1) * n]
        t_end = np.array([float(r["t_end"]) for r in own])
        diverged = any(r["status"] != "ok" for r in own)
        if diverged:
            divergence[i] = max(1e-12, 1.0 - float(np.mean(t_end)) / horizon)
            continue
        for j, name in enumerate(objectives):
            per_run = np.array([metric_value(r, name) for r in own])
            values[i, j] = robust.reduce(per_run) if np.all(np.isfinite(per_run)) else np.nan
    violation = np.zeros(n_candidates)
    cons = np.full(n_candidates, np.nan) if constraint is None else np.asarray(constraint, dtype=float)
    if constraint is not None and limit is not None:
        violation = np.maximum(0.0, cons / limit - 1.0 - LIMIT_RTOL)
    return Scored(values, divergence + violation, divergence, violation, cons)
