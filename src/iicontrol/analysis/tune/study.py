"""A tuning: plan (validated before anything runs), optimisation, and the checks of the tuned gains.

:func:`plan_tuning` resolves the scenario's variant, the search space, the objectives, the
robust aggregation, the horizon and the constraint, and hashes them into a fingerprint.
:func:`run_tuning` runs the optimiser (:mod:`.optimise`) on populations evaluated by
:class:`~.evaluate.Evaluator` and then the checks, each tuned-versus-scenario-gains:

- ``training``: the tuning's own objective (horizon, training seeds);
- ``full``: at the scenario's full duration, training seeds;
- ``holdout_seeds``: full duration, seeds not used in tuning (``seed + 10000 + i``);
- ``holdout_trajectory``: full duration, held-out seeds, another trajectory (for the helix: radius
  1.5 m, ω 0.4 rad/s, climb 0.2 m/s, unless ``holdout`` overrides are given).

Tuning directory (``out``)::

    tune.json            definition, fingerprint, status (then the outcome)
    chunks/              one Parquet file per finished chunk of runs (resume)
    history.parquet      one row per evaluated candidate
"""

from __future__ import annotations

import contextlib
import hashlib
import inspect
import json
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ... import rundir
from ...errors import ConfigError, SimulationError
from ...io import atomic_write_path, ensure_writable_parent, write_json
from ...overrides import apply_overrides
from ...scenarios.registry import Scenario, load_scenario
from .constraints import CONSTRAINTS, observer_settling_time
from .evaluate import CHUNKS, ControllerFactory, Evaluator, PythonChunk
from .objective import RobustSpec, Scored, check_objectives, parse_robust, score_population
from .optimise import differential_evolution, knee_point, nsga2, pareto_mask
from .space import SearchSpace, TunedParam, build_space

MANIFEST = "tune.json"
HISTORY = "history.parquet"
HOLDOUT_SEED_OFFSET = 10_000
EXECUTORS = ("local", "dask")
_VERSION = 1


class TuningError(SimulationError):
    """No candidate of a tuning was feasible (every one diverged or violated the constraint)."""


@dataclass
class TunePlan:
    """A validated tuning.

    Attributes:
        scenario: The loaded scenario.
        variant: Tuned variant.
        space: Tuned values, bounds and defaults.
        objectives: Metric names (one or two).
        robust: Aggregation over seeds.
        budget: Candidates to evaluate at most.
        seed: Optimiser seed.
        horizon: Simulated duration of the tuning runs, s.
        duration: The scenario's duration (the checks' horizon), s.
        overrides: ``--set`` overrides of every run.
        holdout: Overrides of the held-out trajectory.
        limits: Constraint name -> upper limit.
        holdout_seeds: Held-out seeds per check.
        data: Resolved configuration data of the variant (with the overrides).
        fingerprint: Hash of the definition.
        controller: A user's Python controller factory, or None (compiled engine).

    """

    scenario: Scenario
    variant: str
    space: SearchSpace
    objectives: list[str]
    robust: RobustSpec
    budget: int
    seed: int
    horizon: float
    duration: float
    overrides: dict[str, Any]
    holdout: dict[str, Any]
    limits: dict[str, float]
    holdout_seeds: int
    data: dict[str, Any] = field(repr=False)
    fingerprint: str = ""
    controller: ControllerFactory | None = field(default=None, repr=False)

    @property
    def base_seed(self) -> int:
        """The scenario's seed (the first training seed)."""
        return int(self.data["sim"].get("seed", 0))

    @property
    def optimiser(self) -> str:
        """``differential_evolution`` (one objective) or ``nsga2`` (two)."""
        return "differential_evolution" if len(self.objectives) == 1 else "nsga2"

    def definition(self) -> dict[str, Any]:
        """JSON-serialisable definition (``tune.json``)."""
        return {
            "scenario": self.scenario.name, "variant": self.variant,
            "params": [p.to_dict() for p in self.space.params],
            "defaults": dict(zip(self.space.names, self.space.defaults, strict=True)),
            "objectives": self.objectives, "robust": self.robust.to_dict(), "budget": self.budget,
            "seed": self.seed, "horizon": self.horizon, "duration": self.duration, "overrides": self.overrides,
            "holdout": self.holdout, "limits": self.limits, "holdout_seeds": self.holdout_seeds,
            "optimiser": self.optimiser,
            "python_controller": None if self.controller is None else _qualname(self.controller),
        }  # fmt: skip

    def config(self, extra: Mapping[str, Any]):
        """Return the validated configuration of the variant with ``extra`` overrides on top of the plan's."""
        return self.scenario.config_from(apply_overrides(self.data, dict(extra)))


def _qualname(obj: Any) -> str:
    return f"{getattr(obj, '__module__', '?')}.{getattr(obj, '__qualname__', type(obj).__name__)}"


def default_holdout(data: Mapping[str, Any]) -> dict[str, Any]:
    """Held-out trajectory: for the helix, radius 1.5 m, ω 0.4 rad/s, climb rate 0.2 m/s, started on it."""
    ref = data.get("reference", {})
    if ref.get("kind", "helix") != "helix":
        return {}
    center = list(ref.get("center", [0.0, 0.0, 0.0]))
    start = [center[0] + 1.5, center[1], center[2]]
    return {"reference.radius": 1.5, "reference.omega": 0.4, "reference.climb_rate": 0.2, "initial.position": start}


def _factory_defaults(factory: ControllerFactory | None) -> dict[str, float]:
    if factory is None:
        return {}
    try:
        sig = inspect.signature(factory)
    except (TypeError, ValueError):
        return {}
    return {f"controller.{n}": float(p.default) for n, p in sig.parameters.items()
            if isinstance(p.default, (int, float)) and not isinstance(p.default, bool)}  # fmt: skip


def plan_tuning(
    scenario: str | Path,
    params: Sequence[str | TunedParam],
    *,
    variant: str | None = None,
    objectives: Sequence[str] = ("pos_err_rms",),
    budget: int = 200,
    seed: int = 0,
    robust: str | RobustSpec | None = None,
    horizon: float | None = None,
    overrides: Mapping[str, Any] | None = None,
    holdout: Mapping[str, Any] | None = None,
    limits: Mapping[str, float] | None = None,
    holdout_seeds: int = 3,
    controller: ControllerFactory | None = None,
) -> TunePlan:
    """Validate a tuning (nothing is simulated); arguments as :func:`iicontrol.tune`.

    Raises:
        ConfigError: On a bad scenario, variant, parameter, bound, objective, robust spec, budget,
            horizon or constraint.

    """
    scn = load_scenario(scenario)
    if scn.plant != "quadrotor":
        raise ConfigError(f"tune: scenario {scn.name} is a {scn.plant} scenario; tuning runs quadrotor scenarios")
    names = scn.variant_names()
    variant = variant or names[0]
    user = dict(overrides or {})
    cfg = scn.validate(variant, user)
    data = scn.resolve(variant, user)
    dump = cfg.model_dump(mode="json", by_alias=True)
    space = build_space(params, dump, _factory_defaults(controller))
    if controller is None and any(p.python for p in space.params):
        raise ConfigError("--param controller.*: tuning a Python controller's attributes needs controller=factory")
    if controller is not None and not callable(controller):
        raise ConfigError("controller: must be a callable returning an AttitudeController")
    objs = check_objectives(objectives)
    spec = robust if isinstance(robust, RobustSpec) else parse_robust(robust)
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise ConfigError(f"--budget: must be a positive integer (got {budget!r})")
    if isinstance(holdout_seeds, bool) or not isinstance(holdout_seeds, int) or holdout_seeds < 1:
        raise ConfigError(f"--holdout-seeds: must be a positive integer (got {holdout_seeds!r})")
    duration = float(cfg.sim.duration)
    horizon = duration if horizon is None else float(horizon)
    steps = horizon / cfg.sim.dt
    if not 0 < horizon <= duration or abs(steps - round(steps)) > 1e-6 * max(1.0, steps):
        raise ConfigError(
            f"--horizon: must be in (0, {duration:g}] s and a whole number of steps of {cfg.sim.dt:g} s "
            f"(got {horizon:g})"
        )
    lim = {str(k): float(v) for k, v in (limits or {}).items()}
    for k, v in lim.items():
        if k not in CONSTRAINTS:
            raise ConfigError(f"--max {k}: unknown constraint; allowed: {', '.join(CONSTRAINTS)}")
        if not v > 0:
            raise ConfigError(f"--max {k}={v:g}: the limit must be positive")
    hold = default_holdout(data) if holdout is None else dict(holdout)
    plan = TunePlan(scn, variant, space, objs, spec, budget, int(seed), horizon, duration, user, hold, lim,
                    holdout_seeds, data, controller=controller)  # fmt: skip
    # every corner of the box must be a valid configuration (so a bad bound fails now, not mid-tuning)
    for j, p in enumerate(space.params):
        for value in (p.low, p.high):
            probe = [d if d is not None else p.low for d in space.defaults]
            probe[j] = value
            ov, _ = space.overrides(probe, plan.data)
            try:
                plan.config(ov)
            except ConfigError as exc:
                raise ConfigError(f"--param {p.name}={p.low:g}:{p.high:g}: {value:g} is not allowed: {exc}") from None
    if lim:
        observer_settling_time(cfg)  # raises without an observer
    ident = {"v": _VERSION, **plan.definition(), "base": scn.base, "variant_table": scn.variants.get(variant, {})}
    plan.fingerprint = hashlib.sha256(json.dumps(ident, sort_keys=True, default=str).encode()).hexdigest()
    return plan


@dataclass
class TuneOutcome:
    """What a tuning produced.

    Attributes:
        plan: The plan.
        history: One row per evaluated candidate (pandas DataFrame).
        best: Tuned values (key -> value).
        best_objectives: Objective values of the tuned gains on the training runs.
        pareto: Rows of the history on the Pareto front (two objectives), else None.
        checks: Check name -> ``{"tuned": {...}, "default": {...}}`` (objectives, status, per-seed values).
        settings: Population and generations used.
        wall_seconds: Wall time of this call.
        runs_simulated: Runs simulated by this call.
        runs_reused: Runs read back from the tuning directory.
        vehicle_steps: Integration steps simulated by this call.
        out: Tuning directory, or None.

    """

    plan: TunePlan
    history: Any
    best: dict[str, float]
    best_objectives: dict[str, float]
    pareto: Any
    checks: dict[str, Any]
    settings: dict[str, int]
    wall_seconds: float
    runs_simulated: int
    runs_reused: int
    vehicle_steps: int
    out: Path | None = None

    @property
    def evaluations(self) -> int:
        """Candidates evaluated."""
        return len(self.history)

    def tuned_overrides(self) -> dict[str, Any]:
        """Dotted overrides that set the tuned gains (configuration keys only)."""
        return self.plan.space.overrides([self.best[n] for n in self.plan.space.names], self.plan.data)[0]

    def summary(self) -> dict[str, Any]:
        """JSON-serialisable outcome (``tune.json``, the CLI)."""
        return {
            "best": self.best, "best_objectives": self.best_objectives, "evaluations": self.evaluations,
            "feasible": int(self.history["feasible"].sum()), "settings": self.settings, "checks": self.checks,
            "pareto_size": None if self.pareto is None else len(self.pareto),
            "wall_seconds": self.wall_seconds, "runs_simulated": self.runs_simulated,
            "runs_reused": self.runs_reused, "vehicle_steps": self.vehicle_steps,
            "evaluations_per_second": self.runs_simulated / self.wall_seconds if self.wall_seconds > 0 else None,
        }  # fmt: skip


def _prepare_directory(out: Path, plan: TunePlan) -> None:
    ensure_writable_parent(out / MANIFEST)
    manifest = out / MANIFEST
    if manifest.exists():
        try:
            old = json.loads(manifest.read_text())
        except (OSError, ValueError) as exc:
            raise ConfigError(f"--out: {manifest} is unreadable ({exc}); choose another directory") from None
        if old.get("fingerprint") != plan.fingerprint:
            raise ConfigError(
                f"--out: {out} holds a different tuning (scenario {old.get('scenario')!r}, variant "
                f"{old.get('variant')!r}, budget {old.get('budget')}); use another --out or delete it"
            )
    elif out.exists() and any(p.name != rundir.MARKER for p in out.iterdir()):
        raise ConfigError(f"--out: {out} exists and is not a tuning directory; use another --out")
    (out / CHUNKS).mkdir(parents=True, exist_ok=True)
    if not manifest.exists():
        write_json(manifest, {"fingerprint": plan.fingerprint, "status": "running", **plan.definition()})


class _Population:
    """Builds and scores populations of a plan through an evaluator; keeps the history."""

    def __init__(self, plan: TunePlan, evaluator: Evaluator) -> None:
        self.plan, self.evaluator = plan, evaluator
        self.rows: list[dict[str, Any]] = []

    def runs(self, values: np.ndarray, seeds: Sequence[int], extra: Mapping[str, Any]) -> list[dict[str, Any]]:
        """Simulate every candidate (rows of ``values``) on every seed -> flat metrics rows, candidate-major."""
        plan = self.plan
        configs, meta = [], []
        for c, vals in enumerate(values):
            ov, _attrs = plan.space.overrides(vals, plan.data)
            for s, seed in enumerate(seeds):
                configs.append(plan.config({**ov, **extra, "sim.seed": int(seed), "sim.keep_timeseries": False}))
                meta.append({"run": len(meta), "candidate": c, "sample": s, "seed": int(seed),
                             **{n: float(v) for n, v in zip(plan.space.names, vals, strict=True)}})  # fmt: skip
        return self.evaluator.evaluate(configs, meta)

    def score(self, values: np.ndarray, seeds: Sequence[int], extra: Mapping[str, Any], horizon: float) -> Scored:
        """Simulate and score candidates (objectives aggregated over ``seeds``)."""
        plan = self.plan
        rows = self.runs(values, seeds, extra)
        cons = limit = None
        if plan.limits:  # the one constraint kind: the observer's settling time (constraints.CONSTRAINTS)
            limit = plan.limits["observer_settling_time"]
            cons = np.array([observer_settling_time(plan.config(plan.space.overrides(v, plan.data)[0]))
                             for v in values])  # fmt: skip
        robust = RobustSpec(plan.robust.aggregate, len(seeds), plan.robust.alpha)
        return score_population(rows, len(values), plan.objectives, robust, horizon, cons, limit)

    def __call__(self, unit: np.ndarray) -> Scored:
        """Score unit-cube points (S, N) for the optimisers (the batch interface); appends to the history."""
        plan = self.plan
        values = plan.space.values(unit)
        seeds = [plan.base_seed + i for i in range(plan.robust.samples)]
        scored = self.score(values, seeds, {"sim.duration": plan.horizon}, plan.horizon)
        gen = self.evaluator.generation - 1
        score = scored.score()
        for i, vals in enumerate(values):
            row: dict[str, Any] = {"evaluation": len(self.rows), "generation": gen}
            row.update({n: float(v) for n, v in zip(plan.space.names, vals, strict=True)})
            row.update({o: float(scored.values[i, j]) for j, o in enumerate(plan.objectives)})
            row.update({"feasible": bool(scored.feasible[i]), "divergence": float(scored.divergence[i]),
                        "violation": float(scored.violation[i]), "score": float(score[i])})  # fmt: skip
            if plan.limits:
                row[next(iter(plan.limits))] = float(scored.constraint[i])
            self.rows.append(row)
        return scored


def _check_entry(scored: Scored, objectives: Sequence[str], i: int) -> dict[str, Any]:
    return {
        "objectives": {o: (None if math.isnan(scored.values[i, j]) else float(scored.values[i, j]))
                       for j, o in enumerate(objectives)},  # fmt: skip
        "feasible": bool(scored.feasible[i]),
        "divergence": float(scored.divergence[i]),
    }


def run_tuning(plan: TunePlan, *, out: str | Path | None = None, executor: str = "local", chunk_size: int = 64,
               scheduler: str | None = None, workers: int | None = None,
               on_runs: Callable[[int], None] | None = None, checks: bool = True) -> TuneOutcome:  # fmt: skip
    """Run a planned tuning and (``checks``) its checks; resumable when ``out`` is given.

    Raises:
        ConfigError: On a bad executor, chunk size, or a directory holding something else.
        TuningError: When no candidate was feasible.
        SimulationError: When chunks could not be simulated (finished ones are kept).

    """
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor: unknown executor {executor!r}; allowed: {', '.join(EXECUTORS)}")
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ConfigError(f"--chunk-size: must be an integer >= 1 (got {chunk_size!r})")
    if plan.controller is not None and executor == "dask":
        raise ConfigError("--executor dask: a Python controller is tuned in this process only (use local)")
    out_path = Path(out) if out is not None else None
    with contextlib.ExitStack() as held:
        if out_path is not None:
            held.enter_context(rundir.claim_directory(out_path, "tune", scenario=plan.scenario.name,
                                                      variant=plan.variant))  # fmt: skip
            _prepare_directory(out_path, plan)
        return _run(plan, out_path, executor, chunk_size, scheduler, workers, on_runs, checks)


def _run(plan: TunePlan, out_path: Path | None, executor: str, chunk_size: int, scheduler: str | None,
         workers: int | None, on_runs: Callable[[int], None] | None, with_checks: bool) -> TuneOutcome:  # fmt: skip
    import pandas as pd

    chunk_fn = PythonChunk(plan.controller) if plan.controller is not None else None
    evaluator = Evaluator(plan.scenario.name, plan.fingerprint, out_path, executor=executor, chunk_size=chunk_size,
                          scheduler=scheduler, workers=workers, chunk_function=chunk_fn, on_runs=on_runs)  # fmt: skip
    population = _Population(plan, evaluator)
    start = time.perf_counter()
    x0 = plan.space.default_unit()
    with evaluator.cluster():
        drive = differential_evolution if len(plan.objectives) == 1 else nsga2
        settings = drive(population, plan.space.dim, plan.budget, plan.seed, x0)
        history = pd.DataFrame(population.rows)
        feasible = history["feasible"].to_numpy(bool)
        if not feasible.any():
            latest = history.sort_values("divergence").iloc[0]
            where = ", ".join(f"{n} = {latest[n]:.4g}" for n in plan.space.names)
            raise TuningError(
                f"tune: none of the {len(history)} candidates was feasible (every one diverged"
                + (" or violated the constraint" if plan.limits else "")
                + f"); the best infeasible one was {where} (divergence {latest['divergence']:.3g} of the horizon); "
                "narrow the --param bounds towards the scenario's values"
            )
        pareto = None
        if len(plan.objectives) == 1:
            best_i = int(np.argmin(history["score"].to_numpy(float)))
        else:
            mask = pareto_mask(history[plan.objectives].to_numpy(float), feasible)
            pareto = history[mask].reset_index(drop=True)
            best_i = knee_point(history[plan.objectives].to_numpy(float), mask)
        best_row = history.iloc[best_i]
        best = {n: float(best_row[n]) for n in plan.space.names}
        best_obj = {o: float(best_row[o]) for o in plan.objectives}
        history["best_so_far"] = np.minimum.accumulate(history["score"].to_numpy(float))
        checks = _checks(plan, population, best) if with_checks else {}
    wall = time.perf_counter() - start
    outcome = TuneOutcome(plan, history, best, best_obj, pareto, checks,
                          {"population": settings.population, "generations": settings.generations},
                          wall, evaluator.runs_simulated, evaluator.runs_reused, evaluator.steps, out_path)  # fmt: skip
    if out_path is not None:
        with atomic_write_path(out_path / HISTORY) as tmp:
            history.to_parquet(tmp, index=False)
        write_json(out_path / MANIFEST, {"fingerprint": plan.fingerprint, "status": "complete",
                                         **plan.definition(), "outcome": outcome.summary()})  # fmt: skip
    return outcome


def _checks(plan: TunePlan, population: _Population, best: Mapping[str, float]) -> dict[str, Any]:
    """Tuned versus scenario gains: training objective, full length, held-out seeds, held-out trajectory."""
    candidates = [[best[n] for n in plan.space.names]]
    has_default = all(d is not None for d in plan.space.defaults)
    if has_default:
        candidates.append([float(d) for d in plan.space.defaults])  # type: ignore[arg-type]
    values = np.array(candidates)
    train = [plan.base_seed + i for i in range(plan.robust.samples)]
    held = [plan.base_seed + HOLDOUT_SEED_OFFSET + i for i in range(plan.holdout_seeds)]
    cases = {
        "training": (train, {"sim.duration": plan.horizon}, plan.horizon),
        "full": (train, {}, plan.duration),
        "holdout_seeds": (held, {}, plan.duration),
    }
    if plan.holdout:
        cases["holdout_trajectory"] = (held, dict(plan.holdout), plan.duration)
    checks: dict[str, Any] = {}
    for name, (seeds, extra, horizon) in cases.items():
        scored = population.score(values, seeds, extra, horizon)
        entry = {"seeds": list(seeds), "horizon": horizon, "overrides": extra,
                 "tuned": _check_entry(scored, plan.objectives, 0)}  # fmt: skip
        if has_default:
            entry["default"] = _check_entry(scored, plan.objectives, 1)
        checks[name] = entry
    return checks
