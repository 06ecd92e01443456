"""Throughput of a 10,000-run sweep of ch5-nominal with uncertainty: local executor vs Dask LocalCluster.

Usage: ``python benchmarks/bench_sweep.py [--runs 10000] [--duration 30] [--chunk-size 250] [--out PATH]``.

The sweep is ``ch5-nominal`` (both variants, ii and backstepping) with the chapter 5
uncertainty ``k_r(t) = k_r (1 + A sin 2t)`` (A on a 50-point grid in [0, 1]),
``I_R(t) = I_R (1 + 0.5 sin 3t)`` and the uniform disturbance, ``runs / 100`` seeds per
point; every run is stable, so every run integrates the full duration (RK4, dt = 1e-3 s).
Each executor first runs a small warm-up sweep (loading the compiled kernel into its
processes, reported separately), then the timed sweep into a fresh directory. The two
tables are compared bit for bit, and resumability is shown by rerunning the local sweep
(every chunk skipped) and by deleting one chunk file and rerunning (only it is simulated).
The 1-minute load average before and after each timed sweep is recorded: on a shared
machine, other processes' load lowers both numbers. Results go to ``benchmarks/results/sweep.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import tempfile
import time
from pathlib import Path

import pandas as pd

from iicontrol.analysis.sweep import run_sweep

OVERRIDES = {
    "uncertainty.k_r.kind": "sine",
    "uncertainty.k_r.frequency": 2.0,
    "uncertainty.I_R.kind": "sine",
    "uncertainty.I_R.amplitude": 0.5,
    "uncertainty.I_R.frequency": 3.0,
    "disturbance.kind": "uniform",
    "disturbance.bound": 0.5,
    "disturbance.hold": 0.01,
}
AMPLITUDES = 50


def timed(label: str, **kwargs) -> tuple[dict, pd.DataFrame]:
    load_before = os.getloadavg()[0]
    start = time.perf_counter()
    outcome = run_sweep("ch5-nominal", **kwargs)
    wall = time.perf_counter() - start
    load_after = os.getloadavg()[0]
    s = outcome.summary()
    print(
        f"{label:14s} {s['runs']:6d} runs {wall:8.1f} s  {s['vehicle_steps'] / wall:12,.0f} vehicle-steps/s"
    )
    return {
        "runs": s["runs"],
        "chunks": outcome.plan.n_chunks,
        "chunks_run": s["chunks_run"],
        "chunks_skipped": s["chunks_skipped"],
        "stable": s["stable"],
        "diverged": s["diverged"],
        "wall_seconds": wall,
        "vehicle_steps": s["vehicle_steps"],
        "vehicle_steps_per_s": s["vehicle_steps"] / wall if wall > 0 else None,
        "runs_per_s": s["runs_simulated"] / wall if wall > 0 else None,
        "load_average_1min_before_after": [load_before, load_after],
    }, outcome.table


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=10_000, help="runs (a multiple of 100)")
    ap.add_argument("--duration", type=float, default=30.0, help="simulated seconds per run")
    ap.add_argument("--chunk-size", type=int, default=250)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="LocalCluster workers")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "sweep.json")
    args = ap.parse_args()
    if args.runs % (2 * AMPLITUDES) != 0:
        ap.error(f"--runs must be a multiple of {2 * AMPLITUDES}")
    seeds = args.runs // (2 * AMPLITUDES)
    grid = [f"uncertainty.k_r.amplitude=0:1:{AMPLITUDES}"]
    common = {"grid": grid, "seeds": seeds, "overrides": {**OVERRIDES, "sim.duration": args.duration},
              "chunk_size": args.chunk_size}  # fmt: skip
    warm = {"grid": grid, "seeds": 1, "overrides": {**OVERRIDES, "sim.duration": 0.5}, "chunk_size": 10}
    root = Path(tempfile.mkdtemp(prefix="iicontrol-bench-sweep-"))
    try:
        t0 = time.perf_counter()
        run_sweep("ch5-nominal", **warm)
        local_warm = time.perf_counter() - t0
        local, local_table = timed("local", out=root / "local", **common)
        rerun, _ = timed("local rerun", out=root / "local", **common)
        (root / "local" / "chunks" / "chunk-00003.parquet").unlink()
        partial, resumed_table = timed("local resume", out=root / "local", **common)
        from dask.distributed import Client, LocalCluster

        t0 = time.perf_counter()
        cluster = LocalCluster(
            n_workers=args.workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        cluster_start = time.perf_counter() - t0
        try:
            address = cluster.scheduler_address
            t0 = time.perf_counter()
            run_sweep("ch5-nominal", executor="dask", scheduler=address, **warm)
            dask_warm = time.perf_counter() - t0
            dask, dask_table = timed("dask", executor="dask", scheduler=address, out=root / "dask", **common)
            with Client(address) as client:
                n_workers = len(client.scheduler_info()["workers"])
        finally:
            cluster.close()
        identical = local_table.equals(dask_table) and local_table.equals(resumed_table)
        pd.testing.assert_frame_equal(local_table, dask_table, check_exact=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    steps_per_run = round(args.duration / 1e-3)
    report = {
        "benchmark": "sweep of ch5-nominal (ii + backstepping) with k_r(t), I_R(t) sinusoidal uncertainty "
        "and "
        "uniform disturbance; RK4, dt = 1e-3 s; metrics only (no time series)",
        "runs": args.runs,
        "duration_s": args.duration,
        "steps_per_run": steps_per_run,
        "note": (
            "full 30 s runs"
            if args.duration == 30.0
            else f"shortened runs: {args.duration} s instead of 30 s"
        ),
        "grid": grid,
        "seeds_per_point": seeds,
        "chunk_size": args.chunk_size,
        "machine": {
            "platform": platform.platform(),
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
        },
        "local": {**local, "warmup_seconds": local_warm, "numba_threads": _numba_threads()},
        "dask": {
            **dask,
            "cluster": f"LocalCluster({n_workers} workers x 1 thread, processes)",
            "cluster_start_seconds": cluster_start,
            "warmup_seconds": dask_warm,
        },  # fmt: skip
        "dask_over_local": dask["vehicle_steps_per_s"] / local["vehicle_steps_per_s"],
        "identical_local_dask": bool(identical),
        "resume": {
            "rerun_all_chunks_skipped": rerun["chunks_run"] == 0,
            "rerun_seconds": rerun["wall_seconds"],
            "one_chunk_deleted_then_rerun": {
                "chunks_run": partial["chunks_run"],
                "seconds": partial["wall_seconds"],
            },
        },
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(json.dumps(report, indent=2) + "\n")
    os.replace(tmp, args.out)
    print(f"dask / local throughput: {report['dask_over_local']:.3f}; identical: {identical}; -> {args.out}")


def _numba_threads() -> int:
    import numba

    return int(numba.get_num_threads())


if __name__ == "__main__":
    main()
