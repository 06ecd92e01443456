"""Peer side of ``bench_env.py``: steps PyFlyt's or RotorPy's Gymnasium environment in its own virtual environment.

Never imports iicontrol. Protocol: one JSON request per stdin line, one JSON reply per stdout line::

    {"peer": "pyflyt", "steps": 2000, "seed": 0}                  # PyFlyt/QuadX-Hover, agent_hz 40, physics 240 Hz
    {"peer": "rotorpy", "steps": 500, "seed": 0, "sim_rate": 240, "num_envs": 1}  # RotorPy's env, 1/sim_rate s
    {"peer": "quit"}

pybullet prints to the C-level standard output, so the replies go to a duplicate of the original
standard output and file descriptor 1 is pointed at standard error. Random actions from the
environment's own action space (drawn before the timing), resets on
termination or truncation included in the timing (as for iicontrol's environments).
"""

from __future__ import annotations

import json
import os
import sys
import time

import numpy as np


def make_pyflyt():
    import gymnasium
    import PyFlyt
    import PyFlyt.gym_envs  # noqa: F401  (registers PyFlyt/*)

    ids = sorted(k for k in gymnasium.registry if k.startswith("PyFlyt/QuadX-Hover"))
    env = gymnasium.make(ids[-1])
    agent_hz = int(env.unwrapped.agent_hz) if hasattr(env.unwrapped, "agent_hz") else 40
    physics_hz = 240
    aviary = getattr(env.unwrapped, "env", None)
    if aviary is not None and hasattr(aviary, "physics_hz"):
        physics_hz = int(aviary.physics_hz)
    info = {"id": ids[-1], "version": PyFlyt.__version__ if hasattr(PyFlyt, "__version__") else None,
            "agent_hz": agent_hz, "physics_hz": physics_hz}  # fmt: skip
    return env, info, 1.0 / agent_hz, physics_hz // agent_hz


def make_rotorpy(sim_rate: int, num_envs: int):
    import rotorpy
    import torch
    from rotorpy.learning.quadrotor_environments import make_default_vec_env
    from rotorpy.vehicles.crazyflie_params import quad_params

    torch.set_num_threads(2)
    env = make_default_vec_env(num_envs, quad_params, "cmd_ctbr", torch.device("cpu"), sim_rate=sim_rate)
    version = getattr(rotorpy, "__version__", None)
    info = {"id": "rotorpy.learning.quadrotor_environments.QuadrotorEnv (Quadrotor-v0)", "version": version,
            "num_envs": num_envs, "sim_rate": sim_rate, "control_mode": "cmd_ctbr",
            "integrator": "rk4 at 1/sim_rate (torch, CPU)"}  # fmt: skip
    return env, info, 1.0 / sim_rate, 1


def run_batched(env, steps: int, seed: int) -> tuple[float, int]:
    """RotorPy's stable-baselines3 VecEnv (autoreset inside ``step``): wall seconds and resets."""
    rng = np.random.default_rng(seed)
    actions = [rng.uniform(-1, 1, (env.num_envs, 4)).astype(np.float32) for _ in range(16)]
    env.seed(seed) if hasattr(env, "seed") else None
    env.reset()
    resets = 0
    t0 = time.perf_counter()
    for k in range(steps):
        _obs, _r, dones, _infos = env.step(actions[k % 16])
        resets += int(np.sum(dones))
    return time.perf_counter() - t0, resets


def run(env, steps: int, seed: int) -> tuple[float, int]:
    """Wall seconds of ``steps`` random-action steps and the number of resets among them."""
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(min(steps, 1000))]
    env.reset(seed=seed)
    resets = 0
    t0 = time.perf_counter()
    for k in range(steps):
        _obs, _r, term, trunc, _info = env.step(actions[k % len(actions)])
        if term or trunc:
            env.reset()
            resets += 1
    return time.perf_counter() - t0, resets


def main() -> None:
    replies = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)  # whatever the simulators print goes to standard error
    sys.stdout = sys.stderr
    envs: dict = {}
    print(json.dumps({"python": sys.version.split()[0], "numpy": np.__version__}), file=replies, flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        if req["peer"] == "quit":
            break
        try:
            n = int(req.get("num_envs", 1))
            key = (req["peer"], req.get("sim_rate"), n)
            if key not in envs:
                envs[key] = make_pyflyt() if req["peer"] == "pyflyt" else make_rotorpy(int(req["sim_rate"]), n)
            env, info, period, physics_per_step = envs[key]
            runner = run if req["peer"] == "pyflyt" else run_batched
            runner(env, min(20, req["steps"]), req["seed"])  # warm up (imports, first reset)
            wall, resets = runner(env, req["steps"], req["seed"])
            reply = {"ok": True, "info": info, "steps": req["steps"], "num_envs": n, "wall_seconds": wall,
                     "resets": resets, "period": period, "physics_steps_per_env_step": physics_per_step}  # fmt: skip
        except Exception as exc:  # report, do not crash the parent's run
            reply = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
        print(json.dumps(reply), file=replies, flush=True)


if __name__ == "__main__":
    main()
