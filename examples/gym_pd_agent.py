"""Gymnasium interop: a hand-written PD policy flies ``iicontrol/QuadrotorTrack-v0`` along the helix.

Attitude mode: the policy turns the observed tracking error into the desired force direction
U' = −K_P e − K_D ė + g e3 (the outer loop (5.38) without the reference's feed-forward terms),
extracts (φd, θd) by (5.41)-(5.42) and u_T = m‖U'‖, and scales them to the [−1, 1] action box
(docs/tutorial.md, section 7).
"""

import math

import gymnasium
import numpy as np

import iicontrol.interop.gym_env  # noqa: F401  (registers iicontrol/QuadrotorTrack-v0)
from iicontrol.quadrotor.position import extract_attitude


def pd_policy(obs, env, kp=4.0, kd=4.0):
    """Return the action in [−1, 1]⁴ for an observation (e_pos, e_vel, attitude, body rates)."""
    m, g = env.config.plant.m, env.config.plant.g
    u = -kp * obs[0:3] - kd * obs[3:6] + np.array([0.0, 0.0, g])
    phi_d, theta_d = extract_attitude(u[0], u[1], u[2], 0.0)
    thrust = m * float(np.linalg.norm(u))
    yaw_rate = -obs[8]  # steer ψ back to 0 at 1 rad/s per rad (max_yaw_rate = 1)
    return np.array([phi_d / env.max_tilt, theta_d / env.max_tilt, yaw_rate, thrust / (m * g) - 1.0])


def main(seed: int = 0, duration: float = 20.0):
    """Fly one episode; return the mean position error (m) and the final info."""
    env = gymnasium.make("iicontrol/QuadrotorTrack-v0", mode="attitude", duration=duration)
    obs, info = env.reset(seed=seed)
    errors = []
    while True:
        action = np.clip(pd_policy(obs, env.unwrapped), -1.0, 1.0).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        errors.append(-reward)
        if terminated or truncated:
            return float(np.mean(errors)), info


if __name__ == "__main__":
    mean_error, info = main()
    print(f"status {info['status']} after {info['t']:.1f} s; mean position error {mean_error:.3f} m")
    print(f"final yaw {math.degrees(info['state'][8]):.2f} deg")
