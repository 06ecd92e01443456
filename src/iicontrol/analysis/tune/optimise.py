"""The optimisers: whole populations per call of the batch interface.

Both drivers see the problem only through ``evaluate(points) -> Scored``: ``points`` are
candidates in the unit cube, shape (S, N), evaluated as one batch.

- One objective: :func:`scipy.optimize.differential_evolution` with ``vectorized=True`` and
  ``updating="deferred"``, so that every generation is one call; no polishing (it would
  evaluate one point at a time), no early stop (``tol = 0``): the budget is spent. The
  population is ``popsize · N`` members (:func:`de_settings`); the scenario's own gains, when
  inside the bounds, are one member of the first generation (``x0``).
- Two objectives: Optuna's NSGA-II sampler (:class:`optuna.samplers.NSGAIISampler`) through
  its ask-and-tell interface: a generation of ``population`` trials is asked, evaluated as one
  batch and told; infeasible candidates are told their infeasibility as the constraint value,
  so that NSGA-II's constrained domination ranks them after feasible ones. The scenario's
  gains are enqueued as the first trial.

Either is deterministic for a given seed, so a resumed tuning asks for the same candidates.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...errors import ConfigError
from .objective import PENALTY, Scored

Evaluate = Callable[[np.ndarray], Scored]
MIN_BUDGET = 8


@dataclass(frozen=True)
class Settings:
    """Population size and generations for a budget.

    Attributes:
        population: Candidates per generation.
        generations: Generations (including the first).
        popsize: scipy's ``popsize`` multiplier (population = popsize · N).

    """

    population: int
    generations: int
    popsize: int

    @property
    def evaluations(self) -> int:
        """Candidates evaluated in all."""
        return self.population * self.generations


def de_settings(budget: int, dim: int) -> Settings:
    """Return the population and generations of differential evolution within ``budget`` candidates.

    The population grows with the budget (about a fifth of it, at least 4 per dimension and 5 in all,
    at most 15 per dimension, scipy's default), so a small budget still runs several generations.

    Raises:
        ConfigError: For a budget below :data:`MIN_BUDGET` or below two populations of 4 per dimension.

    """
    if budget < max(MIN_BUDGET, 8 * dim):
        least = max(MIN_BUDGET, 8 * dim)
        raise ConfigError(f"--budget: {budget} is too small for {dim} tuned values (at least {least})")
    popsize = int(min(15, max(4, budget // (5 * dim))))
    population = max(5, popsize * dim)  # scipy's smallest population is 5 members
    return Settings(population, budget // population, popsize)


def nsga_settings(budget: int, dim: int) -> Settings:
    """Return the population and generations of NSGA-II within ``budget`` candidates (population ~ budget/5)."""
    if budget < max(MIN_BUDGET, 8 * dim):
        least = max(MIN_BUDGET, 8 * dim)
        raise ConfigError(f"--budget: {budget} is too small for {dim} tuned values (at least {least})")
    population = int(min(50, max(4 * dim, budget // 5)))
    return Settings(population, budget // population, 0)


def differential_evolution(evaluate: Evaluate, dim: int, budget: int, seed: int, x0: np.ndarray | None) -> Settings:
    """Minimise the first objective with scipy's differential evolution, one batch per generation.

    Args:
        evaluate: The batch interface (points (S, N) in the unit cube -> :class:`Scored`).
        dim: Tuned values N.
        budget: Candidates to evaluate at most.
        seed: Seed of the optimiser.
        x0: The scenario's gains in the unit cube (one member of the first generation), or None.

    Returns:
        The settings used (the history is what ``evaluate`` saw).

    """
    from scipy.optimize import differential_evolution as scipy_de

    settings = de_settings(budget, dim)

    def batch(x: np.ndarray) -> np.ndarray:  # scipy passes shape (N, S)
        return evaluate(np.asarray(x, dtype=float).T).score()

    scipy_de(
        batch, [(0.0, 1.0)] * dim, maxiter=settings.generations - 1, popsize=settings.popsize, tol=0.0, atol=0.0,
        polish=False, updating="deferred", vectorized=True, rng=np.random.default_rng(seed), x0=x0,
        init="latinhypercube",
    )  # fmt: skip
    return settings


def nsga2(evaluate: Evaluate, dim: int, budget: int, seed: int, x0: np.ndarray | None) -> Settings:
    """Two objectives: Optuna's NSGA-II, one batch per generation (arguments as :func:`differential_evolution`).

    Raises:
        ConfigError: When Optuna is not installed.

    """
    try:
        import optuna
    except ImportError:
        raise ConfigError(
            "--objective given twice: the Pareto tuning needs Optuna (pip install 'iicontrol[tune]')"
        ) from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    settings = nsga_settings(budget, dim)
    names = [f"u{j}" for j in range(dim)]

    modern = hasattr(optuna.trial.Trial, "set_constraint")  # Optuna >= 5; before: a constraints function

    def constraints(trial) -> list[float]:
        return [float(trial.user_attrs["infeasibility"])]

    sampler = optuna.samplers.NSGAIISampler(
        population_size=settings.population, seed=seed, **({} if modern else {"constraints_func": constraints})
    )
    study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
    if x0 is not None:
        study.enqueue_trial({n: float(np.clip(v, 0.0, 1.0)) for n, v in zip(names, x0, strict=True)})
    space = {n: optuna.distributions.FloatDistribution(0.0, 1.0) for n in names}
    for _ in range(settings.generations):
        trials = [study.ask(space) for _ in range(settings.population)]
        points = np.array([[t.params[n] for n in names] for t in trials])
        scored = evaluate(points)
        for i, trial in enumerate(trials):
            if modern:
                trial.set_constraint("infeasibility", float(scored.infeasibility[i]))
            else:
                trial.set_user_attr("infeasibility", float(scored.infeasibility[i]))
            vals = scored.values[i]
            if not scored.feasible[i] or not np.all(np.isfinite(vals)):
                vals = np.full(2, PENALTY * (1.0 + scored.infeasibility[i]))
            study.tell(trial, [float(v) for v in vals])
    return settings


def pareto_mask(values: np.ndarray, feasible: np.ndarray) -> np.ndarray:
    """Non-dominated feasible rows of ``values`` (both objectives minimised), shape (S,) bool."""
    v = np.asarray(values, dtype=float)
    ok = np.asarray(feasible, dtype=bool) & np.all(np.isfinite(v), axis=1)
    mask = np.zeros(len(v), dtype=bool)
    idx = np.nonzero(ok)[0]
    for i in idx:
        dominated = np.any(np.all(v[idx] <= v[i], axis=1) & np.any(v[idx] < v[i], axis=1))
        mask[i] = not dominated
    return mask


def knee_point(values: np.ndarray, mask: np.ndarray) -> int:
    """Index of the Pareto point closest to the ideal point, objectives scaled to [0, 1] over the front."""
    idx = np.nonzero(mask)[0]
    front = values[idx]
    lo, hi = front.min(axis=0), front.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    dist = np.sqrt((((front - lo) / span) ** 2).sum(axis=1))
    return int(idx[int(np.argmin(dist))]) if math.isfinite(float(dist.min())) else int(idx[0])
