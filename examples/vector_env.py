"""Vector environment: 4,096 quadrotors of ``iicontrol/QuadrotorTrack-v0`` stepped in one compiled call.

A random policy and a vectorised PD policy (the outer loop (5.38) without feed-forward, the attitude
extraction (5.41)-(5.42) with ψd = 0 and u_T = m‖U'‖, as ``examples/gym_pd_agent.py`` for one
vehicle) each run for a number of steps; the script prints samples (environment steps) per second
and the mean reward. Usage: ``python examples/vector_env.py [num_envs] [steps]``.
"""

import sys
import time

import gymnasium
import numpy as np

import iicontrol.interop.gym_env  # noqa: F401  (registers iicontrol/QuadrotorTrack-v0)


def pd_policy(obs: np.ndarray, m: float, g: float, max_tilt: float, kp: float = 4.0, kd: float = 4.0) -> np.ndarray:
    """Actions in [−1, 1], shape (N, 4), for observations (e_pos, e_vel, attitude, body rates) of shape (N, 12)."""
    u = -kp * obs[:, 0:3] - kd * obs[:, 3:6]
    u[:, 2] += g
    norm = np.linalg.norm(u, axis=1)
    theta_d = np.arctan2(u[:, 0], u[:, 2])
    phi_d = np.arcsin(np.clip(-u[:, 1] / np.maximum(norm, 1e-12), -1.0, 1.0))
    actions = np.stack([phi_d / max_tilt, theta_d / max_tilt, -obs[:, 8], m * norm / (m * g) - 1.0], axis=1)
    return np.clip(actions, -1.0, 1.0).astype(np.float32)


def run(envs, policy, steps: int) -> tuple[float, float]:
    """Step ``envs`` ``steps`` times with ``policy(obs)``; return (samples per second, mean reward)."""
    obs, _ = envs.reset(seed=0)
    total = 0.0
    start = time.perf_counter()
    for _ in range(steps):
        obs, reward, _terminated, _truncated, _ = envs.step(policy(obs))
        total += float(reward.sum())
    elapsed = time.perf_counter() - start
    return steps * envs.num_envs / elapsed, total / (steps * envs.num_envs)


def main(num_envs: int = 4096, steps: int = 50) -> dict[str, tuple[float, float]]:
    """Run both policies; return ``{policy: (samples per second, mean reward)}``."""
    envs = gymnasium.make_vec("iicontrol/QuadrotorTrack-v0", num_envs=num_envs, vectorization_mode="vector_entry_point")
    rng = np.random.default_rng(0)
    envs.reset(seed=0)
    envs.step(np.zeros((num_envs, 4), dtype=np.float32))  # compile (first run) outside the timing
    m, g = envs.config.plant.m, envs.config.plant.g
    policies = {
        "random": lambda obs: rng.uniform(-1.0, 1.0, (num_envs, 4)).astype(np.float32),
        "pd": lambda obs: pd_policy(obs, m, g, envs.max_tilt),
    }
    return {name: run(envs, policy, steps) for name, policy in policies.items()}


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 4096
    k = int(sys.argv[2]) if len(sys.argv) > 2 else 50
    for name, (rate, reward) in main(n, k).items():
        print(f"{name:>6} policy: {rate:12,.0f} samples/s on {n} envs; mean reward {reward:.3f}")
