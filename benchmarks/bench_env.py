"""Throughput of the tracking environments against PyFlyt and RotorPy, measured in one invocation.

iicontrol's single environment and its vector environment at N = 1, 64, 1024, 4096, 16384
(attitude mode with the built-in ``ii`` inner loop, RK4, random actions drawn before the timing
from a pool of 16 batches and cycled, resets included), at two physics steps:

* ``pyflyt_step``: PyFlyt's physics step 1/240 s with PyFlyt's default control rate of 40 Hz
  (``frame_skip`` 6), the step every peer is compared at;
* ``default``: the environment's own default, 1 ms with ``frame_skip`` 10 (100 Hz control).

PyFlyt's ``QuadX-Hover`` (240 Hz physics, 40 Hz agent) and RotorPy's ``Quadrotor-v0`` (its
batched torch environment, ``cmd_ctbr`` control: collective thrust and body rates) run in
their own virtual environments (``benchmarks/.venv-peers/<name>``, gitignored, created and filled
from PyPI on first use; RotorPy's needs torch, torchdiffeq, roma and stable-baselines3) through
:mod:`env_peer_worker`. RotorPy's environment advances 1/sim_rate per step with one RK4 step: it
is run at ``sim_rate = 240`` (the same step; N = 1 and N = 1024) and at its default 100 (N = 1).
Each number is the median of ``--repeats`` (3) measurements; the repeats alternate iicontrol
and the peers. Reported: env-steps/s, physics steps/s, simulated seconds per wall second.
``summary`` holds the ratios at 1/240 s of the vector environment at N = 1024 and of the single
environment to the faster peer (simulated seconds per wall second).

Usage::

    python benchmarks/bench_env.py [--repeats 3] [--out benchmarks/results/env.json] [--no-peers]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
import venv
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from machine import load_average, machine_info  # noqa: E402

PEERS = {"pyflyt": ["PyFlyt"], "rotorpy": ["rotorpy", "gymnasium", "torch", "torchdiffeq", "roma", "stable-baselines3"]}
STEPS = {"pyflyt_step": (1.0 / 240.0, 6), "default": (1e-3, 10)}
SIZES = (1, 64, 1024, 4096, 16384)


def ensure_venv(name: str, root: Path) -> tuple[Path | None, str | None]:
    """The peer's virtual environment, created and filled from PyPI if needed: (python, None) or (None, reason)."""
    path = root / name
    py = path / "bin" / "python"
    if not py.exists():
        venv.EnvBuilder(with_pip=True, clear=True).create(path)
    module = {"pyflyt": "PyFlyt", "rotorpy": "rotorpy, torch, torchdiffeq, roma, stable_baselines3"}[name]
    if subprocess.run([str(py), "-c", f"import {module}, gymnasium"], capture_output=True).returncode != 0:
        r = subprocess.run([str(py), "-m", "pip", "install", "--quiet", *PEERS[name]], capture_output=True, text=True)
        if r.returncode != 0:
            return None, f"pip install {' '.join(PEERS[name])} failed: " + (r.stderr or r.stdout).strip()[-1500:]
    return py, None


class Peer:
    """The worker subprocess in a peer's environment (one JSON line per request)."""

    def __init__(self, python: Path):
        self.proc = subprocess.Popen(
            [str(python), str(HERE / "env_peer_worker.py")], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True
        )
        self.hello = json.loads(self.proc.stdout.readline())

    def ask(self, **req) -> dict:
        """Send one request and wait for its reply."""
        self.proc.stdin.write(json.dumps(req) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        return json.loads(line) if line else {"ok": False, "error": f"worker exited with {self.proc.wait()}"}

    def close(self) -> None:
        """Ask the worker to quit."""
        try:
            self.proc.stdin.write(json.dumps({"peer": "quit"}) + "\n")
            self.proc.stdin.flush()
        except BrokenPipeError:
            pass
        self.proc.wait(timeout=60)


def rates(env_steps: int, wall: float, frame_skip: int, dt: float) -> dict:
    """env-steps/s, physics steps/s and simulated seconds per wall second of a timed run."""
    per_s = env_steps / wall
    return {
        "env_steps_per_s": per_s,
        "physics_steps_per_s": per_s * frame_skip,
        "sim_s_per_wall_s": per_s * frame_skip * dt,
    }


def time_single(dt: float, frame_skip: int, steps: int) -> float:
    """Wall seconds of ``steps`` random-action steps of the single environment (resets included)."""
    from iicontrol.interop.gym_env import QuadrotorTrackEnv

    env = QuadrotorTrackEnv(overrides={"sim.dt": dt}, frame_skip=frame_skip)
    pool = np.random.default_rng(0).uniform(-1, 1, (1000, 4)).astype(np.float32)
    env.reset(seed=0)
    t0 = time.perf_counter()
    for k in range(steps):
        _o, _r, term, trunc, _i = env.step(pool[k % 1000])
        if term or trunc:
            env.reset()
    return time.perf_counter() - t0


def time_vector(dt: float, frame_skip: int, n: int, steps: int) -> float:
    """Wall seconds of ``steps`` random-action steps of the vector environment of ``n`` elements (autoreset)."""
    from iicontrol.interop.vector_env import QuadrotorTrackVectorEnv

    env = QuadrotorTrackVectorEnv(n, overrides={"sim.dt": dt}, frame_skip=frame_skip)
    pool = np.random.default_rng(0).uniform(-1, 1, (16, n, 4)).astype(np.float32)
    env.reset(seed=0)
    env.step(pool[0])
    t0 = time.perf_counter()
    for k in range(steps):
        env.step(pool[k % 16])
    return time.perf_counter() - t0


def summarise(report: dict) -> dict:
    """Ratios at 1/240 s, simulated seconds per wall second: against the best peer case and the best N = 1 peer."""
    equal = {
        k: v
        for k, v in report["peers"].items()
        if "sim_s_per_wall_s" in v and abs(v["physics_step_s"] - 1 / 240) < 1e-9
    }
    summary: dict = {"compared_at_physics_step_s": 1.0 / 240.0}
    if not equal:
        return summary
    ours = report["ours"]["pyflyt_step"]
    vector, single = ours["vector_N1024"]["sim_s_per_wall_s"], ours["single"]["sim_s_per_wall_s"]
    best_name = max(equal, key=lambda k: equal[k]["sim_s_per_wall_s"])
    best = equal[best_name]["sim_s_per_wall_s"]
    singles = {k: v for k, v in equal.items() if v["num_envs"] == 1}
    summary.update(
        best_peer=best_name,
        best_peer_sim_s_per_wall_s=best,
        vector_N1024_sim_s_per_wall_s=vector,
        single_sim_s_per_wall_s=single,
        vector_ratio_to_best_peer=vector / best,
        single_ratio_to_best_peer=single / best,
        targets={"vector_ratio_to_best_peer": 300, "single_ratio_to_best_peer": 5},
    )
    if singles:
        name = max(singles, key=lambda k: singles[k]["sim_s_per_wall_s"])
        summary.update(
            best_single_instance_peer=name,
            vector_ratio_to_best_single_instance_peer=vector / singles[name]["sim_s_per_wall_s"],
            single_ratio_to_best_single_instance_peer=single / singles[name]["sim_s_per_wall_s"],
        )
    summary["note"] = (
        "best_peer is taken over every peer case at 1/240 s, RotorPy's batched environment at N = 1024 "
        "included; best_single_instance_peer over the N = 1 cases (PyFlyt QuadX-Hover, RotorPy at N = 1)"
    )
    return summary


def main() -> None:
    from iicontrol.io import write_json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--samples", type=float, default=1e5, help="vector env samples per measurement (at 1/240 s)")
    ap.add_argument("--single-steps", type=int, default=10000)
    ap.add_argument("--peer-steps", type=int, default=300, help="PyFlyt steps per measurement (RotorPy: a fifth)")
    ap.add_argument("--peers-root", type=Path, default=HERE / ".venv-peers")
    ap.add_argument("--no-peers", action="store_true")
    ap.add_argument("--out", type=Path, default=HERE / "results" / "env.json")
    a = ap.parse_args()

    report: dict = {
        "benchmark": "iicontrol/QuadrotorTrack-v0 (attitude mode, ii inner loop, RK4) single and vector env vs "
        "PyFlyt QuadX-Hover and RotorPy Quadrotor-v0, random actions, resets included",
        "note": "the machine is shared with other jobs: see machine.load_average_start/end",
        "steps": {k: {"dt": dt, "frame_skip": fs, "control_hz": 1.0 / (dt * fs)} for k, (dt, fs) in STEPS.items()},
        "repeats": a.repeats,
        "machine": machine_info(),
        "ours": {},
        "peers": {},
    }
    peers: dict[str, Peer] = {}
    if not a.no_peers:
        for name in PEERS:
            py, reason = ensure_venv(name, a.peers_root)
            if py is None:
                report["peers"][name] = {"error": reason}
                print(f"{name}: {reason}", file=sys.stderr)
                continue
            peers[name] = Peer(py)
    # warm-up: compile or load the kernels before any timing
    for dt, fs in STEPS.values():
        time_single(dt, fs, 5)
        time_vector(dt, fs, 64, 2)
    raw_ours: dict = {}
    raw_peers: dict = {}
    peer_cases = [("pyflyt", None, 1), ("rotorpy", 240, 1), ("rotorpy", 100, 1), ("rotorpy", 240, 1024)]
    try:
        for rep in range(a.repeats):
            for key, (dt, fs) in STEPS.items():
                raw_ours.setdefault((key, "single"), []).append(time_single(dt, fs, a.single_steps))
                for n in SIZES:
                    steps = max(3, int(a.samples / n * (6 / fs)))
                    raw_ours.setdefault((key, n), []).append((steps, time_vector(dt, fs, n, steps)))
            for name, rate, n in peer_cases:
                if name not in peers:
                    continue
                steps = a.peer_steps if name == "pyflyt" else max(3, a.peer_steps // (5 * n))
                reply = peers[name].ask(peer=name, steps=steps, seed=rep, sim_rate=rate, num_envs=n)
                raw_peers.setdefault((name, rate, n), []).append(reply)
            print(f"repeat {rep + 1}/{a.repeats} done, load {load_average()}", flush=True)
    finally:
        for p in peers.values():
            p.close()
    for key, (dt, fs) in STEPS.items():
        walls = raw_ours[(key, "single")]
        entry = {"single": {**rates(a.single_steps, statistics.median(walls), fs, dt), "walls": walls}}
        for n in SIZES:
            steps = raw_ours[(key, n)][0][0]
            walls = [w for _, w in raw_ours[(key, n)]]
            med = statistics.median(walls)
            entry[f"vector_N{n}"] = {**rates(steps * n, med, fs, dt), "steps": steps, "walls": walls}
        report["ours"][key] = entry
    for (name, rate, n), replies in raw_peers.items():
        label = name if rate is None else f"{name}_sim_rate_{rate}_N{n}"
        good = [r for r in replies if r.get("ok")]
        if not good:
            report["peers"][label] = {"error": replies[0].get("error")}
            continue
        r0 = good[0]
        wall = statistics.median(r["wall_seconds"] for r in good)
        period, per_step = r0["period"], r0["physics_steps_per_env_step"]
        report["peers"][label] = {
            **rates(r0["steps"] * n, wall, per_step, period / per_step),
            "num_envs": n,
            "info": r0["info"],
            "physics_step_s": period / per_step,
            "walls": [r["wall_seconds"] for r in good],
            "resets": [r.get("resets") for r in good],
        }
    report["summary"] = summarise(report)
    report["machine"]["load_average_end"] = load_average()
    write_json(a.out, report)
    print(json.dumps(report["summary"], indent=1))


if __name__ == "__main__":
    main()
