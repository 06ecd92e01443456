"""Per-step cost of the drilling DDE closed loop (compiled kernel), written to results/drilling.json.

Usage: ``python benchmarks/bench_drilling.py [--repeat N] [--out PATH]``.
Each controller runs the full 200 m (200 000 RK4 steps, 4 stages each, two
Hermite delay lookups per stage) after a warm-up call that loads or compiles
the numba cache; the best of ``--repeat`` runs is reported as steps/s.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from iicontrol.drilling import kernel as kn
from iicontrol.drilling.config import steps_of, validate_config
from iicontrol.drilling.simulate import build_kernel_inputs, derivative_breaks
from iicontrol.sim.history import delay_steps, make_history
from iicontrol.sim.tableau import get_tableau

CASES = {
    "ii-adaptive": {"inner": {"controller": "ii-adaptive"}, "plant": {"K_anis": 1.0, "WOB": 5e4}},
    "l1-adaptive": {"inner": {"controller": "l1-adaptive"}, "plant": {"K_anis": 1.0, "WOB": 5e4}},
    "ii-adaptive-gauss": {
        "inner": {"controller": "ii-adaptive"},
        "uncertainty": {"K_anis": {"kind": "gauss"}, "WOB": {"kind": "gauss"}},
    },
    "open-loop": {"inner": {"controller": "open-loop", "F_amplitude": 100.0, "F_frequency": 0.5}},
}


def time_case(data: dict, repeat: int) -> dict:
    cfg = validate_config({**data, "sim": {"save_every": 1000}})
    p, x0 = build_kernel_inputs(cfg)
    h = cfg.sim.ds
    tau = delay_steps([cfg.plant.b, cfg.plant.d], h)
    tab = get_tableau(cfg.sim.integrator)
    ta, tb, tc = tab.a, tab.b, tab.c
    n = steps_of(cfg)
    breaks = derivative_breaks(cfg, tau)

    def once(n_steps: int) -> float:
        hist = make_history(1, h, cfg.plant.d, 0.0)
        t0 = time.perf_counter()
        kn.run_kernel(p, x0, hist, tau, h, n_steps, 1000, ta, tb, tc, 150.0, 200.0, 1.0, breaks)
        return time.perf_counter() - t0

    warm = once(10)
    best = min(once(n) for _ in range(repeat))
    return {"steps": n, "seconds": best, "steps_per_s": n / best, "first_call_s": warm}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "drilling.json")
    args = ap.parse_args()
    results = {name: time_case(data, args.repeat) for name, data in CASES.items()}
    report = {
        "benchmark": "drilling DDE closed loop, RK4, ds = 1e-3 m, 200 m",
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
        },
        "cases": results,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n")
    os.replace(tmp, args.out)
    for name, r in results.items():
        ms = r["seconds"] * 1e3
        print(f"{name:20s} {r['steps_per_s']:12,.0f} steps/s  ({ms:.1f} ms for {r['steps']} steps)")


if __name__ == "__main__":
    main()
