"""Throughput of a tuning: the ``ii`` inner loop (μ, γ, Λ) on ch5-nominal, budget 2,000 candidates.

Usage: ``python benchmarks/bench_tune.py [--budget 2000] [--horizon 10] [--chunk-size 64] [--out PATH]``.

Differential evolution (one objective, ``pos_err_rms``) over ``inner.mu``, ``inner.gamma`` and
``inner.Lambda``, each one decade either side of its thesis value (log scale), every generation
one population evaluated as batches of the compiled engine (RK4, dt = 1e-3 s) over a tuning
horizon of ``--horizon`` seconds. A small warm-up tuning first loads the compiled kernel. Reported:
wall time of the timed tuning (optimiser and checks included), candidates per second, runs and
vehicle-steps per second, the 1-minute load average before and after (on a shared machine other
processes' load lowers the numbers), and the tuned versus thesis objective. Results go to
``benchmarks/results/tune.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

from machine import machine_info

from iicontrol.analysis.tune import plan_tuning, run_tuning

PARAMS = ["inner.mu=decade", "inner.gamma=decade", "inner.Lambda=decade"]


def main() -> None:
    """Run the warm-up and the timed tuning; write the JSON."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=int, default=2000)
    ap.add_argument("--horizon", type=float, default=10.0)
    ap.add_argument("--chunk-size", type=int, default=64)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "tune.json")
    args = ap.parse_args()
    warm = plan_tuning("ch5-nominal", PARAMS, variant="ii", budget=24, horizon=1.0, holdout_seeds=1)
    run_tuning(warm, chunk_size=args.chunk_size)
    plan = plan_tuning("ch5-nominal", PARAMS, variant="ii", budget=args.budget, horizon=args.horizon, holdout_seeds=1)
    load_before = os.getloadavg()[0]
    start = time.perf_counter()
    outcome = run_tuning(plan, chunk_size=args.chunk_size)
    wall = time.perf_counter() - start
    load_after = os.getloadavg()[0]
    s = outcome.summary()
    result = {
        "benchmark": "iicontrol tune ch5-nominal --variant ii (differential evolution, vectorized populations)",
        "params": [p.to_dict() for p in plan.space.params],
        "objective": plan.objectives[0],
        "budget": args.budget,
        "horizon_s": args.horizon,
        "chunk_size": args.chunk_size,
        "population": s["settings"]["population"],
        "generations": s["settings"]["generations"],
        "evaluations": s["evaluations"],
        "runs_simulated": s["runs_simulated"],
        "wall_seconds": wall,
        "evaluations_per_second": s["evaluations"] / wall,
        "runs_per_second": s["runs_simulated"] / wall,
        "vehicle_steps_per_second": s["vehicle_steps"] / wall,
        "best": outcome.best,
        "checks": outcome.checks,
        "load_average_1min": {"before": load_before, "after": load_after},
        "note": "shared 2-core machine: other processes' load lowers the rates; wall time includes the optimiser "
        "and the checks at full length (tuned and thesis gains, training and held-out)",
        "machine": machine_info(),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"{s['evaluations']} evaluations in {wall:.1f} s: {s['evaluations'] / wall:.1f} evaluations/s "
          f"(load {load_before:.1f} -> {load_after:.1f}); best {outcome.best}")  # fmt: skip


if __name__ == "__main__":
    main()
