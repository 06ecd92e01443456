"""Throughput of the compiled quadrotor engine against the bare-PD yardstick, with its throughput targets.

Writes ``benchmarks/results/engine.json`` (list ``runs``, one object per measurement with
``engine``, ``B``, ``dt``, ``sim_seconds``, ``wall_seconds``, ``steps_per_s``,
``vehicle_steps_per_s``, ``compile_s``, ``threads``), and the scaling study
``benchmarks/results/scaling.json`` + ``scaling.png`` (vehicle-steps/s against B and against
the number of threads, peak RSS per vehicle against B).

Case: ``ch5-nominal``, controller ``ii``, RK4, ``dt = 1e-3 s``, 30 s; metrics accumulated in
the loop (no time series) so that both engines do the same kind of work as the yardstick
(``benchmarks/baseline_pd.py``: 12 states, PD position and attitude, RK4, no logging), which
runs in the same invocation at the same ``dt`` and ``B``. ``wall_seconds`` is the compiled
run; ``setup_seconds`` the configuration validation and packing before it.

Also measured: cold start (``iicontrol run ch5-nominal`` in a fresh process with an empty numba
cache: import, compile, run, files and figures) and warm start (median of 5 whole
``iicontrol run ch5-nominal --set sim.duration=1 --variant ii`` processes minus the simulation;
the cost of the files and figures is reported beside it), see :func:`start_times`; the
per-step cost of the L1 (quadrotor ``ch7-adaptive``) and drilling DDE kernels
relative to ``ii``; ``B = 1`` with time series kept (the default for small batches).

The machine is shared: run when the load is low (the JSON records the load average before
and after). Usage::

    python benchmarks/bench_engine.py            # full (about 10 minutes on 2 cores)
    python benchmarks/bench_engine.py --quick    # smoke test, short runs, writes *_quick files
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import baseline_pd  # noqa: E402
from machine import load_average, machine_info  # noqa: E402

DT = 1e-3
DURATION = 30.0
#: Throughput targets on the 2-core reference machine: ``minimum`` is what a release must reach,
#: ``goal`` what the optimised kernels aim for.
TARGETS = {
    "B1_steps_per_s": {"minimum": 1.0e6, "goal": 2.0e6},
    "B10000_vehicle_steps_per_s": {"minimum": 2.0e6, "goal": 5.0e6},
    "fraction_of_yardstick": {"goal": 0.40},
    "per_step_cost_ratio_max": {"goal": 3.0},
    "cold_start_s_max": {"goal": 10.0},
    "warm_start_s_max": {"goal": 0.5},
}


def _threads(n: int | None) -> int:
    import numba

    n = n or numba.config.NUMBA_NUM_THREADS
    numba.set_num_threads(n)
    return n


def ours(
    batch: int,
    duration: float = DURATION,
    *,
    threads: int | None = None,
    repeats: int = 1,
    keep_timeseries: bool = False,
    scenario: str = "ch5-nominal",
    variant: str = "ii",
    dt: float = DT,
) -> dict:
    """Best of ``repeats`` compiled runs of ``batch`` copies of a scenario variant."""
    from iicontrol import api
    from iicontrol.quadrotor.simulate import metrics_from_row, run_kernel

    threads = _threads(threads)
    cfg = api.make_config(scenario, variant, sim__duration=duration, sim__dt=dt)
    t0 = time.perf_counter()
    run_kernel([api.make_config(scenario, variant, sim__duration=10 * dt, sim__dt=dt)], keep_timeseries=False)
    compile_s = time.perf_counter() - t0  # first call in this process: cache load (or compile)
    best, setup, cpu = math.inf, math.inf, math.inf
    out = None
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        res = run_kernel([cfg] * batch, keep_timeseries=keep_timeseries)
        total, cpu_run = time.perf_counter() - t0, time.process_time() - c0
        if res.wall_seconds < best:
            best, setup, out, cpu = res.wall_seconds, total - res.wall_seconds, res, cpu_run
    n_steps = int(round(duration / dt))
    m = metrics_from_row(out.metrics[0], cfg)
    return {
        "engine": "iicontrol",
        "scenario": scenario,
        "controller": cfg.inner.controller,
        "B": batch,
        "dt": dt,
        "sim_seconds": duration,
        "steps": n_steps,
        "wall_seconds": best,
        "setup_seconds": setup,
        "steps_per_s": n_steps / best,
        "vehicle_steps_per_s": batch * n_steps / best,
        "cpu_seconds": cpu,
        "vehicle_steps_per_cpu_s": batch * n_steps / cpu,
        "ns_per_vehicle_step": best / (batch * n_steps) * 1e9 * threads if batch > 1 else best / n_steps * 1e9,
        "real_time_factor": duration / best * batch,
        "compile_s": compile_s,
        "threads": threads,
        "keep_timeseries": keep_timeseries,
        "status": m["status"],
        "pos_err_max_20_30": m.get("pos_err_max_20_30"),
    }


def yardstick(batch: int, duration: float = DURATION, *, threads: int | None = None, repeats: int = 1) -> dict:
    """The bare-PD numba loop at the same ``dt`` and ``B``."""
    threads = _threads(threads)
    r = baseline_pd.measure(batch, duration, DT, repeats)
    r.update(engine="baseline_pd", threads=threads, real_time_factor=duration / r["wall_seconds"] * batch)
    return r


_IN_MEMORY = """
from iicontrol import api
api.run_scenario("ch5-nominal", variant="ii", overrides={"sim.duration": 1.0})
"""
_CLI = [sys.executable, "-m", "iicontrol.cli", "run", "ch5-nominal"]
_WARM = ["--set", "sim.duration=1", "--variant", "ii"]


def _process_wall(cmd: list[str], env: dict) -> tuple[float, str]:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    return time.perf_counter() - t0, r.stderr


def _process_cpu(cmd: list[str], env: dict) -> tuple[float, float]:
    """Wall and CPU seconds (user + system, the process and its figure workers) of one run of ``cmd``."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall, _ = _process_wall(cmd, env)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def start_times(repeats: int = 5) -> dict:
    """Cold start: ``iicontrol run ch5-nominal`` on an empty numba cache; warm start: median of ``repeats``.

    Warm start is the wall time of a whole ``iicontrol run ch5-nominal --set sim.duration=1
    --variant ii`` process (interpreter, imports, loading the cached kernels, the run, its files
    and figures) minus the simulation itself (the kernel time of that 1 s flight, measured here);
    ``outputs_s`` is what the files and figures cost (the same run kept in memory through
    ``api.run_scenario``, subtracted from the CLI's).
    """
    import re
    import statistics

    from iicontrol import api
    from iicontrol.quadrotor.simulate import run_kernel

    cfg = api.make_config("ch5-nominal", "ii", sim__duration=1.0)
    sim_s = min(run_kernel([cfg], keep_timeseries=True).wall_seconds for _ in range(6))
    with tempfile.TemporaryDirectory(prefix="iicontrol-cold-") as tmp:
        env = {**os.environ, "NUMBA_CACHE_DIR": str(Path(tmp) / "cache")}
        cold, err = _process_wall([*_CLI, "--out", str(Path(tmp) / "cold")], env)
        found = re.search(r"compiled the kernels in ([0-9.]+) s", err)
        warm_cpu = [_process_cpu([*_CLI, *_WARM, "--out", str(Path(tmp) / f"warm{k}")], env) for k in range(repeats)]
        warm = [wall for wall, _ in warm_cpu]
        memory = [_process_wall([sys.executable, "-c", _IN_MEMORY], env)[0] for _ in range(repeats)]
    warm_s = statistics.median(warm) - sim_s
    return {
        "cold_start_s": cold,
        "warm_start_s": warm_s,
        "start": {
            "cold_compile_s": float(found.group(1)) if found else None,
            "cold_notice_printed": "compiling the simulation kernels" in err,
            "warm_process_walls_s": warm,
            "warm_process_cpu_s": [cpu for _, cpu in warm_cpu],
            "sim_s": sim_s,
            "warm_in_memory_s": statistics.median(memory) - sim_s,
            "outputs_s": statistics.median(warm) - statistics.median(memory),
            "note": "cold: `iicontrol run ch5-nominal` (both variants, files and figures) on an empty cache, whole "
            "process; warm: median of whole `iicontrol run ch5-nominal --set sim.duration=1 --variant ii` "
            "processes minus the 1 s simulation; outputs_s: files and figures (warm CLI minus the same run "
            "in memory through api.run_scenario); warm_process_cpu_s: user + system seconds of each warm process "
            "with its figure workers (less dependent on the machine's load than the wall time)",
        },
    }


def per_step_costs(ii_ns: float, quick: bool) -> dict:
    """Per-step cost of the L1 and drilling kernels relative to the quadrotor ``ii`` kernel (B = 1)."""
    costs = {"ch5-nominal/ii": {"ns_per_step": ii_ns}}
    for variant, dt in (("l1-adaptive", 1e-3), ("l1-adaptive", 1e-4), ("ii-adaptive", 1e-3)):
        dur = 2.0 if quick else 10.0
        if dt < 1e-3:
            dur /= 5
        r = ours(1, dur, repeats=2, scenario="ch7-adaptive", variant=variant, dt=dt)
        costs[f"ch7-adaptive/{variant} dt={dt:g}"] = {
            "ns_per_step": r["ns_per_vehicle_step"],
            "status": r["status"],
        }
    try:
        import bench_drilling

        for name in ("ii-adaptive", "l1-adaptive"):
            d = bench_drilling.time_case(bench_drilling.CASES[name], 1 if quick else 3)
            costs[f"drilling/{name}"] = {"ns_per_step": 1e9 / d["steps_per_s"], "steps": d["steps"]}
    except Exception as exc:  # a failing drilling kernel is recorded here, not fatal to this benchmark
        costs["drilling_error"] = f"{type(exc).__name__}: {exc}"
    for v in costs.values():
        if isinstance(v, dict) and "ns_per_step" in v:
            v["ratio_to_ii"] = v["ns_per_step"] / ii_ns
    return costs


_RSS = """
import sys
from iicontrol import api
from iicontrol.quadrotor.simulate import run_kernel


def status(key):
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) * 1024 for line in fh if line.startswith(key))


B, dur = int(sys.argv[1]), float(sys.argv[2])
cfg = api.make_config("ch5-nominal", "ii", sim__duration=dur)
run_kernel([cfg])  # load the kernels first
before = status("VmRSS:")
with open("/proc/self/clear_refs", "w") as fh:  # reset the peak (VmHWM) to the current RSS
    fh.write("5")
run_kernel([cfg] * B)
print(before, status("VmHWM:"))
"""


def memory(batches: list[int], duration: float) -> list[dict]:
    """Peak RSS of a process that runs B vehicles (by default time series only for B <= 100, docs/model.md)."""
    rows = []
    for b in batches:
        r = subprocess.run([sys.executable, "-c", _RSS, str(b), str(duration)], capture_output=True, text=True)
        if r.returncode != 0:
            rows.append({"B": b, "error": r.stderr.strip()[-500:]})
            continue
        before, peak = (int(v) for v in r.stdout.split())
        rows.append(
            {
                "B": b,
                "sim_seconds": duration,
                "keep_timeseries": b <= 100,
                "peak_rss_bytes": peak,
                "rss_before_run_bytes": before,
                "bytes_per_vehicle": (peak - before) / b,
            }
        )
    return rows


def scaling(quick: bool, ncpu: int) -> dict:
    """Vehicle-steps/s against B (1 to 100 000) and against threads; memory per vehicle against B."""
    budget = 2e6 if quick else 3e7  # vehicle-steps per point
    batches = [1, 10, 100, 1000, 10000] + ([] if quick else [100000])
    over_b = []
    for b in batches:
        dur = float(min(DURATION, max(0.2, round(budget / (b / DT), 1))))
        over_b.append(ours(b, dur, keep_timeseries=b <= 100))
        over_b.append(yardstick(b, dur))
    over_t = []
    b_t, dur_t = (200, 1.0) if quick else (2000, 5.0)
    for th in range(1, ncpu + 1):
        over_t.append(ours(b_t, dur_t, threads=th))
        over_t.append(yardstick(b_t, dur_t, threads=th))
    _threads(ncpu)
    mem = memory([1, 10, 100, 1000, 10000] + ([] if quick else [100000]), 0.2)
    return {"over_B": over_b, "over_threads": over_t, "memory": mem}


def figure(sc: dict, path: Path) -> None:
    """Three panels: throughput against B, against threads, and memory per vehicle."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    for eng, style in (("iicontrol", "o-"), ("baseline_pd", "s--")):
        rows = [r for r in sc["over_B"] if r["engine"] == eng]
        ax[0].loglog([r["B"] for r in rows], [r["vehicle_steps_per_s"] for r in rows], style, label=eng)
        rows = [r for r in sc["over_threads"] if r["engine"] == eng]
        ax[1].plot([r["threads"] for r in rows], [r["vehicle_steps_per_s"] for r in rows], style, label=eng)
    ax[0].axvline(100, color="0.7", lw=0.8)
    ax[0].text(110, ax[0].get_ylim()[0] * 1.5, "metrics only above B = 100", fontsize=8, color="0.4")
    ax[0].set(xlabel="batch size B", ylabel="vehicle-steps/s", title="throughput against B (dt = 1 ms, RK4)")
    ax[1].set(xlabel="threads", ylabel="vehicle-steps/s", title=f"threads (B = {sc['over_threads'][0]['B']})")
    ax[1].set_xticks(sorted({r["threads"] for r in sc["over_threads"]}))
    mem = [r for r in sc["memory"] if "bytes_per_vehicle" in r]
    ax[2].loglog([r["B"] for r in mem], [r["bytes_per_vehicle"] / 1024 for r in mem], "o-")
    ax[2].set(xlabel="batch size B", ylabel="peak RSS per vehicle, KiB", title="memory (0.2 s runs)")
    for a in ax:
        a.grid(True, which="both", alpha=0.3)
    ax[0].legend()
    ax[1].legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    fig.savefig(path.with_suffix(".svg"))
    plt.close(fig)


def main() -> None:
    from iicontrol.io import write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="short runs, small B (smoke test)")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--out-dir", type=Path, default=HERE / "results")
    ap.add_argument("--skip-scaling", action="store_true")
    ap.add_argument("--start-only", action="store_true", help="only cold and warm start (updates engine.json)")
    a = ap.parse_args()
    suffix = "_quick" if a.quick else ""
    if a.start_only:
        path = a.out_dir / f"engine{suffix}.json"
        report = json.loads(path.read_text()) if path.is_file() else {}
        for stale in ("compile_s", "detail", "note"):  # the start keys of earlier versions of this script
            report.pop(stale, None)
        machine = machine_info()
        report.update(start_times(), targets=TARGETS)
        report["start"]["machine"] = {**machine, "load_average_end": load_average()}
        write_json(path, report)
        print(json.dumps({k: report[k] for k in ("cold_start_s", "warm_start_s", "start")}, indent=2))
        return
    ncpu = _threads(None)
    report: dict = {
        "benchmark": "ch5-nominal / ii, RK4, dt = 1e-3 s, metrics in the loop; bare-PD yardstick, same run",
        "machine": machine_info(),
        "targets": TARGETS,
        "runs": [],
    }
    dur = 2.0 if a.quick else DURATION
    big = [1000, 2000] if a.quick else [1000, 10000]
    plan = [(1, dur)] + [(b, dur if not a.quick else 0.5) for b in big]
    for b, d in plan:
        for fn in (ours, yardstick):
            r = fn(b, d, repeats=a.repeats if b == 1 else 1)
            report["runs"].append(r)
            print(f"{r['engine']:12s} B={b:<6d} {r['vehicle_steps_per_s']:14,.0f} vehicle-steps/s", flush=True)
    r = ours(1, dur, repeats=a.repeats, keep_timeseries=True)
    report["runs"].append(r)
    print(f"iicontrol    B=1 with time series {r['steps_per_s']:14,.0f} steps/s", flush=True)
    report["machine"]["numba_threading_layer"] = machine_info()["numba_threading_layer"]

    def pick(engine: str, batch: int, keep: bool = False) -> dict:
        return next(
            r
            for r in report["runs"]
            if r["engine"] == engine and r["B"] == batch and r.get("keep_timeseries", False) == keep
        )

    ii1 = pick("iicontrol", 1)
    summary = {
        "B1_steps_per_s": ii1["steps_per_s"],
        "B1_real_time_factor": ii1["real_time_factor"],
        "B1_steps_per_s_with_timeseries": pick("iicontrol", 1, True)["steps_per_s"],
        "fraction_of_yardstick": {str(b): pick("iicontrol", b)["vehicle_steps_per_s"]
                                  / pick("baseline_pd", b)["vehicle_steps_per_s"] for b, _ in plan},
    }  # fmt: skip
    for b in big:
        summary[f"B{b}_vehicle_steps_per_s"] = pick("iicontrol", b)["vehicle_steps_per_s"]
    report["summary"] = summary
    report.update(start_times())
    print(f"cold start {report['cold_start_s']:.2f} s, warm start {report['warm_start_s']:.2f} s", flush=True)
    report["per_step_cost"] = per_step_costs(ii1["ns_per_vehicle_step"], a.quick)
    report["machine"]["load_average_end"] = load_average()
    write_json(a.out_dir / f"engine{suffix}.json", report)
    if not a.skip_scaling:
        sc = scaling(a.quick, ncpu)
        sc["machine"] = {**machine_info(), "load_average_end": load_average()}
        write_json(a.out_dir / f"scaling{suffix}.json", sc)
        figure(sc, a.out_dir / f"scaling{suffix}.png")
    print(json.dumps(summary, indent=2))


if __name__ == "__main__":
    main()
