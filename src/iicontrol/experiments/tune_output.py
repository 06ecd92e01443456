"""The run directory of ``iicontrol tune`` (docs/tuning.md): tuned scenario, history, figures, tuned run, checks.

Layout (beside the tuning's own ``tune.json``, ``chunks/`` and ``history.parquet``,
:mod:`iicontrol.analysis.tune.study`)::

    DIR/tuned.toml          scenario file: the variant's resolved configuration with two variants,
                            <variant>-tuned (the tuned gains) and <variant> (the scenario's gains);
                            ``iicontrol run DIR/tuned.toml`` accepts it as it is
    DIR/checks.json         tuned versus scenario gains: training objective, full length,
                            held-out seeds, held-out trajectory
    DIR/pareto.parquet      the Pareto front (two objectives)
    DIR/figures/            convergence.{png,svg}; pareto.{png,svg} (two objectives)
    DIR/run/                the tuned scenario run at full length (both variants, figures)

Each file is written atomically (a temporary name renamed into place); ``run/`` is a run
directory of its own, published whole.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from ..analysis.tune.study import TuneOutcome
from ..io import atomic_write_path, write_json
from ..sim.result import write_config_toml

TUNED_SCENARIO = "tuned.toml"
CHECKS = "checks.json"
RUN = "run"


def tuned_scenario(outcome: TuneOutcome) -> dict[str, Any]:
    """Scenario-file data of the tuned configuration (base: the resolved variant; two variants)."""
    plan = outcome.plan
    data = {k: v for k, v in plan.data.items() if k != plan.scenario.section}
    meta = dict(data.get("scenario", {}))
    for key in ("runner", "figures"):
        meta.pop(key, None)
    what = ", ".join(f"{k} = {v:.4g}" for k, v in outcome.best.items())
    meta.update({
        "name": f"{plan.scenario.name}-tuned",
        "description": f"{plan.scenario.name}/{plan.variant} tuned on {', '.join(plan.objectives)} "
                       f"({plan.optimiser}, budget {plan.budget}, seed {plan.seed}): {what}",
    })  # fmt: skip
    data["scenario"] = meta
    data["variants"] = {f"{plan.variant}-tuned": outcome.tuned_overrides(), plan.variant: {}}
    return data


def write_tuning_outputs(outcome: TuneOutcome, out: str | Path, *, fmt: str = "parquet", run: bool = True) -> Path:
    """Write the run directory's tuned scenario, checks, figures and (``run``) the tuned run into ``out``.

    Args:
        outcome: A finished tuning.
        out: The tuning directory (it holds ``tune.json``).
        fmt: Time-series format of the tuned run.
        run: Simulate the tuned scenario at full length into ``out/run``.

    Returns:
        The path of ``tuned.toml``.

    """
    from ..plots import tuning as figures
    from .registry import run_scenario

    out = Path(out)
    plan = outcome.plan
    title = f"{plan.scenario.name}/{plan.variant}: {plan.optimiser}, budget {plan.budget}"
    write_config_toml(out / TUNED_SCENARIO, tuned_scenario(outcome))
    write_json(out / CHECKS, {"best": outcome.best, "checks": outcome.checks})
    training = outcome.checks.get("training", {}).get("default", {}).get("objectives", {})
    first = plan.objectives[0]
    figures.convergence(outcome.history, first, out / "figures" / "convergence", title, training.get(first))
    if outcome.pareto is not None:
        with atomic_write_path(out / "pareto.parquet") as tmp:
            outcome.pareto.to_parquet(tmp, index=False)
        figures.pareto(outcome.history, plan.objectives, outcome.pareto, outcome.best_objectives,
                       out / "figures" / "pareto", title, training or None)  # fmt: skip
    if run and plan.controller is None:
        run_scenario(out / TUNED_SCENARIO, out=out / RUN, fmt=fmt)
    return out / TUNED_SCENARIO


def tune(
    scenario: str | Path,
    params: Sequence[str],
    *,
    variant: str | None = None,
    objectives: str | Sequence[str] = ("pos_err_rms",),
    budget: int = 200,
    seed: int = 0,
    robust: str | None = None,
    horizon: float | None = None,
    overrides: dict[str, Any] | None = None,
    holdout: dict[str, Any] | None = None,
    holdout_seeds: int = 3,
    limits: dict[str, float] | None = None,
    controller: Callable[..., Any] | None = None,
    out: str | Path | None = None,
    executor: str = "local",
    scheduler: str | None = None,
    workers: int | None = None,
    chunk_size: int = 64,
    run: bool = True,
    fmt: str = "parquet",
    on_runs: Callable[[int], None] | None = None,
) -> TuneOutcome:
    """Plan, run and (with ``out``) write a tuning; arguments as :func:`iicontrol.tune`."""
    from ..analysis.tune import plan_tuning, run_tuning

    plan = plan_tuning(
        scenario, params, variant=variant, objectives=[objectives] if isinstance(objectives, str) else objectives,
        budget=budget, seed=seed, robust=robust, horizon=horizon, overrides=overrides, holdout=holdout,
        limits=limits, holdout_seeds=holdout_seeds, controller=controller,
    )  # fmt: skip
    outcome = run_tuning(plan, out=out, executor=executor, chunk_size=chunk_size, scheduler=scheduler,
                         workers=workers, on_runs=on_runs)  # fmt: skip
    if out is not None:
        write_tuning_outputs(outcome, out, fmt=fmt, run=run)
    return outcome
