"""Gain tuning on the batch engine: search spaces, objectives, optimisers, robust aggregation, checks.

Every generation of the optimiser is one population evaluated as chunked batches of the
compiled engine (through the sweep's executors: local or Dask, resumable); a user's Python
controller runs through the Python-controller path instead. docs/tuning.md explains the
method and how the report's "each tuned" column is produced.

Modules:
    space: ``--param`` syntax and the unit-cube map of the gains.
    objective: metrics, divergence penalty, constraints, ``--robust`` aggregation.
    constraints: the observers' 2 % settling time.
    evaluate: populations as chunked batches, the chunk store for resume.
    optimise: differential evolution (one objective) and NSGA-II (two).
    study: :func:`plan_tuning`, :func:`run_tuning` and the checks of the tuned gains.
"""

from __future__ import annotations

from .objective import RobustSpec, parse_robust
from .space import SearchSpace, TunedParam, parse_param
from .study import HISTORY, MANIFEST, TuneOutcome, TunePlan, TuningError, plan_tuning, run_tuning

__all__ = [
    "HISTORY", "MANIFEST", "RobustSpec", "SearchSpace", "TuneOutcome", "TunePlan", "TunedParam", "TuningError",
    "parse_param", "parse_robust", "plan_tuning", "run_tuning",
]  # fmt: skip
