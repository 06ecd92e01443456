"""The "each tuned" step of ``reproduce``: every compared controller of chapters 5-7 tuned by one rule.

Each controller is tuned with the same optimiser (differential evolution, :mod:`iicontrol.analysis.tune`),
the same budget (:data:`DEFAULT_BUDGET` candidates, ``--tune-budget``), the same seed and the same bounds
rule (every tuned gain one decade either side of its thesis value, log scale) on its scenario's
objective (docs/tuning.md):

- chapter 5, ``ch5-nominal``: the inner-loop gains of ``ii`` (μ, γ) and ``backstepping`` (Γ1, Γ2, T) on
  ``pos_err_rms``;
- chapter 6, ``ch6-observers``: the observer gains (I&I λ; Luenberger poles p1, p2) on ``vel_est_err_std``,
  both under the same constraint: a 2 % settling time of the velocity estimate after an initial velocity
  error no longer than the slower of the two thesis tunings' (:mod:`~iicontrol.analysis.tune.constraints`);
- chapter 7, ``ch7-adaptive``: the adaptation gains (I&I γ_kr, γ_d; L1 Γ) on ``pos_err_rms`` with the
  scenario's random uncertainty, the mean over :data:`CH7_SEEDS` seeds.

The tuned gains are then run at full length on a held-out seed (``seed + 10000``) and written as the
scenario ``<scenario>-tuned`` of the reproduction tree (same variant names; the report's "each tuned"
tuning). Every tuning is run again with twice the budget, whose tuned gains are evaluated on the same
held-out seed, so that the report can say whether each verdict survives a doubled budget.

Output: ``out/tuning/<scenario>-<variant>[-2x]/`` (the tuning directories, resumable),
``out/<scenario>-tuned/`` and ``out/tuning.json`` (schema in docs/tuning.md). Everything is keyed by a
fingerprint of the rule, the budget and the scenario files: an unchanged rerun reads ``tuning.json``
and simulates nothing.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..errors import IIControlError
from ..io import staged_output, write_json
from ..report.provenance import package_version
from ..scenarios.registry import load_scenario
from .tuning_robustness import CONTROLLERS as ROBUSTNESS_CONTROLLERS
from .tuning_robustness import MAP, UNCERTAIN, doubled_robustness, write_robustness

TUNING_JSON = "tuning.json"
TUNING_DIR = "tuning"
DEFAULT_BUDGET = 48
"""Candidates per controller (the doubled-budget check evaluates twice as many)."""
MIN_BUDGET = 24
"""Smallest budget: two populations of differential evolution for three tuned gains."""
SEED = 0
CH7_SEEDS = 2
HOLDOUT_SEED_OFFSET = 10_000
OPTIMISER = "differential_evolution"
BOUNDS_RULE = "one decade either side of the thesis value, log scale"


@dataclass(frozen=True)
class Study:
    """One controller's tuning in the reproduction."""

    scenario: str
    variant: str
    params: tuple[str, ...]
    objective: str
    horizon: float
    robust: str | None = None
    settling_constraint: bool = False


STUDIES = (
    Study("ch5-nominal", "ii", ("inner.mu", "inner.gamma"), "pos_err_rms", 5.0),
    Study("ch5-nominal", "backstepping", ("inner.Gamma1", "inner.Gamma2", "inner.T"), "pos_err_rms", 5.0),
    Study("ch6-observers", "ii-observer", ("observer.lambda",), "vel_est_err_std", 8.0, settling_constraint=True),
    Study("ch6-observers", "luenberger", ("observer.poles[0]", "observer.poles[1]"), "vel_est_err_std", 8.0,
          settling_constraint=True),
    Study("ch7-adaptive", "ii-adaptive", ("inner.gamma_kr", "inner.gamma_d"), "pos_err_rms", 5.0,
          robust=f"mean:{CH7_SEEDS}"),
    Study("ch7-adaptive", "l1-adaptive", ("inner.Gamma",), "pos_err_rms", 5.0, robust=f"mean:{CH7_SEEDS}"),
)  # fmt: skip


def settling_limit(scenario: str) -> float:
    """Return the slower thesis observer's 2 % settling time in ``scenario`` (the chapter 6 constraint), s."""
    from ..analysis.tune.constraints import observer_settling_time

    scn = load_scenario(scenario)
    return max(observer_settling_time(scn.validate(v)) for v in ("ii-observer", "luenberger"))


def fingerprint(budget: int, chapters: list[int]) -> str:
    """Hash of the rule, the budget, the studies and the scenario files they read."""
    names = sorted({s.scenario for s in STUDIES} | ({*UNCERTAIN, MAP} if 5 in chapters else set()))
    payload = {
        "studies": [s.__dict__ for s in STUDIES if int(s.scenario[2]) in chapters], "budget": budget,
        "seed": SEED, "holdout": HOLDOUT_SEED_OFFSET, "version": package_version(),
        "scenarios": {n: {"base": load_scenario(n).base, "variants": load_scenario(n).variants} for n in names},
    }  # fmt: skip
    return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()


def _tune(study: Study, budget: int, out: Path, limit: float | None):
    from ..analysis.tune import plan_tuning, run_tuning

    plan = plan_tuning(
        study.scenario, [f"{p}=decade" for p in study.params], variant=study.variant, objectives=[study.objective],
        budget=budget, seed=SEED, robust=study.robust, horizon=study.horizon, holdout_seeds=1,
        limits={"observer_settling_time": limit} if limit is not None else None,
    )  # fmt: skip
    return run_tuning(plan, out=out, checks=False)  # the held-out runs are done here, at full length


def _held_out(study: Study, overrides: dict[str, Any], name: str):
    """Full-length run of ``study.variant`` with ``overrides`` on the held-out seed (time series kept)."""
    from ..quadrotor.simulate import simulate

    scn = load_scenario(study.scenario)
    seed = int(scn.resolve(study.variant).get("sim", {}).get("seed", 0)) + HOLDOUT_SEED_OFFSET
    cfg = scn.validate(study.variant, {**overrides, "sim.seed": seed})
    return simulate([cfg], [name])[0]


def run_each_tuned(
    out: str | Path,
    *,
    budget: int = DEFAULT_BUDGET,
    chapters: list[int] | None = None,
    emit: Callable[[str], None] | None = None,
    fmt: str = "parquet",
) -> dict[str, Any]:
    """Tune every compared controller of the selected chapters (5-7) and write the each-tuned scenarios.

    Args:
        out: The reproduction tree.
        budget: Candidates per controller (the check uses twice as many).
        chapters: Chapters selected (None: 5, 6 and 7).
        emit: Called with one line per step.
        fmt: Time-series format of the held-out runs.

    Returns:
        The content of ``tuning.json``.

    """
    emit = emit or (lambda _line: None)
    out = Path(out)
    chosen = [c for c in (chapters or [5, 6, 7]) if c in (5, 6, 7)]
    studies = [s for s in STUDIES if int(s.scenario[2]) in chosen]
    if not studies:
        return {}
    digest = fingerprint(budget, chosen)
    previous = _read(out / TUNING_JSON)
    written = previous.get("scenarios_written", [])
    if previous.get("fingerprint") == digest and all((out / d / "summary.json").is_file() for d in written):
        emit(f"each tuned: unchanged since the last run (fingerprint {digest[:12]}), not rerun")
        return previous
    start = time.perf_counter()
    entries: list[dict[str, Any]] = []
    results: dict[str, dict[str, Any]] = {}
    gains: dict[str, dict[str, dict[str, Any]]] = {"tuned": {}, "doubled": {}}
    for study in studies:
        limit = settling_limit(study.scenario) if study.settling_constraint else None
        emit(f"each tuned: {study.scenario}/{study.variant} ({', '.join(study.params)}), "
             f"budget {budget} and {2 * budget}")
        base = out / TUNING_DIR / f"{study.scenario}-{study.variant}"
        try:
            once = _tune(study, budget, base, limit)
            twice = _tune(study, 2 * budget, base.with_name(base.name + "-2x"), limit)
        except IIControlError as exc:  # no feasible candidate: that controller has no each-tuned run
            emit(f"each tuned: {study.scenario}/{study.variant}: {exc}")
            entries.append({"scenario": study.scenario, "variant": study.variant, "error": str(exc)})
            continue
        res = _held_out(study, once.tuned_overrides(), study.variant)
        res_2x = _held_out(study, twice.tuned_overrides(), study.variant)
        res_thesis = _held_out(study, {}, study.variant)
        results.setdefault(study.scenario, {})[study.variant] = res
        if study.scenario == "ch5-nominal":
            gains["tuned"][study.variant] = once.tuned_overrides()
            gains["doubled"][study.variant] = twice.tuned_overrides()
        plan = once.plan
        entries.append({
            "scenario": study.scenario, "variant": study.variant, "tuned_scenario": f"{study.scenario}-tuned",
            "params": [{**p.to_dict(), "thesis": d} for p, d in zip(plan.space.params, plan.space.defaults,
                                                                       strict=True)],
            "objective": study.objective, "robust": plan.robust.to_dict(), "horizon": study.horizon,
            "constraint": None if limit is None else {"observer_settling_time": limit},
            "tuned": once.best, "tuned_doubled": twice.best,
            "training_objective": {"tuned": once.best_objectives[study.objective],
                                   "tuned_doubled": twice.best_objectives[study.objective],
                                   "thesis": _thesis_objective(once)},
            "heldout_seed": res.config["sim"]["seed"],
            "metrics": res.metrics, "metrics_doubled": res_2x.metrics, "metrics_thesis": res_thesis.metrics,
            "evaluations": once.evaluations, "evaluations_doubled": twice.evaluations,
        })  # fmt: skip
    for scenario, runs in results.items():
        _write_scenario(out / f"{scenario}-tuned", scenario, runs, fmt)
    robustness: dict[str, Any] = {}
    if 5 in chosen and set(gains["tuned"]) == set(ROBUSTNESS_CONTROLLERS):
        emit("each tuned: chapter 5 robustness at the tuned gains (A* searches)")
        where = set(UNCERTAIN) | {MAP}
        robustness = {"tuned": write_robustness(out, gains["tuned"], HOLDOUT_SEED_OFFSET, fmt, where),
                      "doubled": doubled_robustness(gains["doubled"], HOLDOUT_SEED_OFFSET, where)}  # fmt: skip
    data = {
        "fingerprint": digest, "optimiser": OPTIMISER, "budget": budget, "doubled_budget": 2 * budget,
        "seed": SEED, "bounds_rule": BOUNDS_RULE, "holdout_seed_offset": HOLDOUT_SEED_OFFSET,
        "statement": (f"each controller tuned with scipy differential evolution (vectorized populations), {budget} "
                      f"candidates, seed {SEED}, every gain searched over {BOUNDS_RULE}; verdicts on a held-out "
                      f"seed (seed + {HOLDOUT_SEED_OFFSET}) at full length; checked again with {2 * budget} "
                      "candidates"),
        "scenarios_written": sorted(f"{n}-tuned" for n in [*results, *robustness.get("tuned", {})]),
        "studies": entries, "robustness": robustness, "wall_seconds": time.perf_counter() - start,
    }  # fmt: skip
    write_json(out / TUNING_JSON, data)
    emit(f"each tuned: done in {data['wall_seconds']:.1f} s")
    return data


def _write_scenario(directory: Path, scenario: str, runs: dict[str, Any], fmt: str) -> None:
    from .common import summarise

    summary = summarise(f"{scenario}-tuned", runs, {"tuned_from": scenario, "tuning": TUNING_JSON})
    with staged_output(directory) as tmp:
        for name, res in runs.items():
            res.config.setdefault("scenario", {})["name"] = f"{scenario}-tuned"
            res.write_into(tmp / name, fmt=fmt)
        write_json(tmp / "summary.json", summary)


def _read(path: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def _thesis_objective(outcome) -> float | None:
    """Return the thesis gains' training objective: the first candidate of the history (the scenario's own gains)."""
    h = outcome.history
    plan = outcome.plan
    first = h.iloc[0]
    same = all(abs(first[n] - d) <= 1e-9 * abs(d) for n, d in zip(plan.space.names, plan.space.defaults, strict=True))
    value = float(first[plan.objectives[0]])
    return value if same and bool(first["feasible"]) else None
