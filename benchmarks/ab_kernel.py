"""Paired A/B timing of two compiled step loops of the engine (or of the environment), alternating processes.

Each measurement runs in its own fresh process (kernels loaded from the cache); the variants
alternate (A, B, A, B, ...) so that a change of the machine's load hits both alike; the JSON
holds every wall time, the medians and the load average around each measurement. The engine
variants are runner functions of :mod:`iicontrol.quadrotor.kernel` called with the arguments
:func:`iicontrol.quadrotor.simulate.run_kernel` passes (``ch5-nominal``, ``--variant``, RK4,
``dt = 1e-3 s``, metrics only); their metrics must be bit-identical. The environment case
times :class:`iicontrol.interop.vector_env.QuadrotorTrackVectorEnv` steps (N elements, zero or
random actions) of whatever ``PYTHONPATH`` provides, so A and B there are two source trees.

Usage::

    python benchmarks/ab_kernel.py engine --a run_batch_serial --b run_batch --batch 1000 --pairs 3
    python benchmarks/ab_kernel.py engine-interleaved --a run_batch_serial --b run_batch --batch 64 --reps 15
    python benchmarks/ab_kernel.py env --a-path /tree/a/src --b-path /tree/b/src --n 1024 --pairs 3
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from machine import load_average, machine_info  # noqa: E402

_ENGINE = r"""
import json, sys, time, hashlib
import numba, numpy as np
from iicontrol import api
from iicontrol.quadrotor import kernel
from iicontrol.quadrotor.layout import LOG_SIZE, METRIC_SIZE
from iicontrol.quadrotor.simulate import build_element
from iicontrol.sim.tableau import get_tableau

runner_name, batch, duration, variant = sys.argv[1], int(sys.argv[2]), float(sys.argv[3]), sys.argv[4]
runner = getattr(kernel, runner_name)
if batch == 1 and runner_name == "run_batch":
    runner = kernel.run_batch_serial


def run(b, dur):
    cfg = api.make_config("ch5-nominal", variant, sim__duration=dur)
    built = [build_element(cfg) for _ in range(b)]
    X0 = np.stack([e[0] for e in built]); PRM = np.stack([e[1] for e in built]); OPT = np.stack([e[2] for e in built])
    n_steps = int(round(dur / cfg.sim.dt))
    TS = np.zeros((b, 0, LOG_SIZE)); MET = np.zeros((b, METRIC_SIZE))
    tab = get_tableau(cfg.sim.integrator)
    iterations = {"run_batch_pairs": (b + 1) // 2, "run_batch_quads": (b + 3) // 4}.get(runner_name, b)
    old = numba.set_parallel_chunksize(max(1, min(16, iterations // (8 * numba.get_num_threads()))))
    t0, c0 = time.perf_counter(), time.process_time()
    runner(X0, PRM, OPT, np.zeros((1, 10)), 0.5 * cfg.sim.dt, cfg.sim.dt, n_steps, tab.a, tab.b, tab.c,
           cfg.sim.control == "sampled", cfg.sim.save_every, TS, MET)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    numba.set_parallel_chunksize(old)
    return wall, cpu, n_steps, MET


run(min(batch, 3), 0.01)
wall, cpu, n_steps, MET = run(batch, duration)
print(json.dumps({"wall": wall, "vehicle_steps_per_s": batch * n_steps / wall, "cpu": cpu,
                  "vehicle_steps_per_cpu_s": batch * n_steps / cpu, "threads": numba.get_num_threads(),
                  "metrics_sha256": hashlib.sha256(MET.tobytes()).hexdigest()}))
"""

_ENGINE_INTERLEAVED = r"""
import json, sys, time
import numba, numpy as np
from iicontrol import api
from iicontrol.quadrotor import kernel
from iicontrol.quadrotor.layout import LOG_SIZE, METRIC_SIZE
from iicontrol.quadrotor.simulate import build_element
from iicontrol.sim.tableau import get_tableau

names, batch, duration = sys.argv[1].split(","), int(sys.argv[2]), float(sys.argv[3])
variant, reps = sys.argv[4], int(sys.argv[5])
cfg = api.make_config("ch5-nominal", variant, sim__duration=duration)
built = [build_element(cfg) for _ in range(batch)]
X0 = np.stack([e[0] for e in built]); PRM = np.stack([e[1] for e in built]); OPT = np.stack([e[2] for e in built])
n_steps = int(round(duration / cfg.sim.dt))
tab = get_tableau(cfg.sim.integrator)
out = {n: {"wall": [], "cpu": [], "met": None} for n in names}
for rep in range(reps + 1):
    for name in (names if rep % 2 == 0 else names[::-1]):
        runner = getattr(kernel, name)
        TS = np.zeros((batch, 0, LOG_SIZE)); MET = np.zeros((batch, METRIC_SIZE))
        iterations = {"run_batch_pairs": (batch + 1) // 2, "run_batch_quads": (batch + 3) // 4}.get(name, batch)
        old = numba.set_parallel_chunksize(max(1, min(16, iterations // (8 * numba.get_num_threads()))))
        t0, c0 = time.perf_counter(), time.process_time()
        runner(X0, PRM, OPT, np.zeros((1, 10)), 0.5 * cfg.sim.dt, cfg.sim.dt, n_steps, tab.a, tab.b, tab.c,
               cfg.sim.control == "sampled", cfg.sim.save_every, TS, MET)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        numba.set_parallel_chunksize(old)
        if rep:  # rep 0 loads the kernels
            out[name]["wall"].append(wall); out[name]["cpu"].append(cpu)
        if out[name]["met"] is None:
            out[name]["met"] = MET.copy()
ref = out[names[0]]["met"]
print(json.dumps({n: {"wall": v["wall"], "cpu": v["cpu"], "vehicle_steps": batch * n_steps,
                      "identical_to_first": bool(np.array_equal(v["met"], ref, equal_nan=True)) and
                      v["met"].tobytes() == ref.tobytes()} for n, v in out.items()}))
"""

_ENV = r"""
import json, sys, time, hashlib
import numpy as np
from iicontrol.interop.vector_env import QuadrotorTrackVectorEnv

n, steps, zero = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3] == "zero"
env = QuadrotorTrackVectorEnv(n)
rng = np.random.default_rng(0)
pool = np.zeros((16, n, 4), np.float32) if zero else rng.uniform(-1, 1, (16, n, 4)).astype(np.float32)
env.reset(seed=0)
env.step(pool[0])
digest = hashlib.sha256()
t0, c0 = time.perf_counter(), time.process_time()
for k in range(steps):
    obs, rew, term, trunc, _ = env.step(pool[k % 16])
    digest.update(obs.tobytes()); digest.update(rew.tobytes())
wall, cpu = time.perf_counter() - t0, time.process_time() - c0
print(json.dumps({"wall": wall, "physics_steps_per_s": steps * n * env.frame_skip / wall, "cpu": cpu,
                  "physics_steps_per_cpu_s": steps * n * env.frame_skip / cpu,
                  "obs_sha256": digest.hexdigest()}))
"""


def _run(code: str, args: list[str], pythonpath: str | None) -> dict:
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = pythonpath
    load = load_average()
    r = subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr[-2000:])
    out = json.loads(r.stdout.strip().splitlines()[-1])
    out["load_before"] = load
    return out


def interleaved(a: argparse.Namespace) -> None:
    """Both runners in one process, alternating A B B A ..., ``--reps`` each: best and median rates."""
    from iicontrol.io import write_json

    load = load_average()
    res = _run(_ENGINE_INTERLEAVED, [f"{a.a},{a.b}", str(a.batch), str(a.duration), a.variant, str(a.reps)], None)
    summary: dict = {}
    for name in (a.a, a.b):
        r = res[name]
        n = r["vehicle_steps"]
        summary[name] = {
            "best_vehicle_steps_per_s": n / min(r["wall"]),
            "median_vehicle_steps_per_s": n / statistics.median(r["wall"]),
            "best_vehicle_steps_per_cpu_s": n / min(r["cpu"]),
            "median_vehicle_steps_per_cpu_s": n / statistics.median(r["cpu"]),
            "identical_to_A": r["identical_to_first"],
        }
    summary["B_over_A"] = {k: summary[a.b][k] / summary[a.a][k] for k in summary[a.a] if k.endswith("_s")}
    print(json.dumps(summary, indent=1))
    if a.out:
        write_json(
            a.out,
            {
                "case": a.case,
                "args": vars(a) | {"out": str(a.out)},
                "machine": machine_info(),
                "load_before": load,
                "runs": res,
                "summary": summary,
                "load_average_end": load_average(),
            },
        )


def main() -> None:
    from iicontrol.io import write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", choices=("engine", "engine-interleaved", "env"))
    ap.add_argument("--reps", type=int, default=15, help="engine-interleaved: repetitions of each runner")
    ap.add_argument("--a", default="run_batch_serial", help="engine: runner of variant A")
    ap.add_argument("--b", default="run_batch", help="engine: runner of variant B")
    ap.add_argument("--a-path", help="env: PYTHONPATH of variant A")
    ap.add_argument("--b-path", help="env: PYTHONPATH of variant B")
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--variant", default="ii")
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--actions", choices=("zero", "random"), default="random")
    ap.add_argument("--pairs", type=int, default=3)
    ap.add_argument("--out", type=Path)
    a = ap.parse_args()
    if a.case == "engine-interleaved":
        interleaved(a)
        return
    results: dict = {"A": [], "B": []}
    for _ in range(a.pairs):
        for label in ("A", "B"):
            if a.case == "engine":
                runner = a.a if label == "A" else a.b
                res = _run(_ENGINE, [runner, str(a.batch), str(a.duration), a.variant], None)
            else:
                path = a.a_path if label == "A" else a.b_path
                res = _run(_ENV, [str(a.n), str(a.steps), a.actions], path)
            results[label].append(res)
            print(label, json.dumps(res), flush=True)
    key = "vehicle_steps_per_s" if a.case == "engine" else "physics_steps_per_s"
    digest = "metrics_sha256" if a.case == "engine" else "obs_sha256"
    summary: dict = {"identical": len({r[digest] for r in results["A"] + results["B"]}) == 1}
    for k in (key, key.replace("_per_s", "_per_cpu_s")):
        med_a = statistics.median(r[k] for r in results["A"])
        med_b = statistics.median(r[k] for r in results["B"])
        summary[k] = {"A_median": med_a, "B_median": med_b, "B_over_A": med_b / med_a}
    report = {"case": a.case, "args": vars(a) | {"out": str(a.out)}, "machine": machine_info(), "runs": results,
              "summary": summary, "load_average_end": load_average()}  # fmt: skip
    print(json.dumps(summary))
    if a.out:
        write_json(a.out, report)


if __name__ == "__main__":
    main()
