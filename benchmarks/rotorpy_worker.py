"""RotorPy side of ``compare_rotorpy.py``: runs inside ``benchmarks/.rotorpy-venv`` (never imports iicontrol).

Protocol: one JSON request per stdin line, one JSON reply per stdout line, so that the
parent can alternate RotorPy and iicontrol measurements within one invocation while
this process keeps RotorPy imported. Requests::

    {"case": "single", "dt": 0.001, "t_final": 30.0}
    {"case": "batched", "B": 100, "dt": 0.01, "t_final": 30.0}   # needs torch
    {"case": "quit"}

RotorPy has no helix trajectory class, so :class:`HelixTraj` gives it the helix of
iicontrol's default reference (radius 1 m, 0.5 rad/s, climb 0.1 m/s, yaw 0) through its
trajectory interface (``update(t)`` returning the flat outputs and their derivatives).
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np


class HelixTraj:
    """Helix ``(R cos ωt, R sin ωt, v_z t)``, derivatives up to snap (RotorPy trajectory interface)."""

    def __init__(self, radius: float = 1.0, omega: float = 0.5, climb: float = 0.1):
        self.R, self.w, self.vz = radius, omega, climb

    def update(self, t):
        """Flat outputs at time ``t`` (s)."""
        R, w = self.R, self.w
        c, s = math.cos(w * t), math.sin(w * t)
        return {
            "x": np.array([R * c, R * s, self.vz * t]),
            "x_dot": np.array([-R * w * s, R * w * c, self.vz]),
            "x_ddot": np.array([-R * w**2 * c, -R * w**2 * s, 0.0]),
            "x_dddot": np.array([R * w**3 * s, -R * w**3 * c, 0.0]),
            "x_ddddot": np.array([R * w**4 * c, R * w**4 * s, 0.0]),
            "yaw": 0.0,
            "yaw_dot": 0.0,
            "yaw_ddot": 0.0,
        }


def _initial_state(params):
    hover = math.sqrt(params["mass"] * 9.81 / (4 * params["k_eta"]))
    return {
        "x": np.array([1.0, 0.0, 0.0]),
        "v": np.zeros(3),
        "q": np.array([0.0, 0.0, 0.0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, hover),
    }


def run_single(dt: float, t_final: float) -> dict:
    """One vehicle through ``rotorpy.simulate.simulate`` with the SE3 controller."""
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.estimators.nullestimator import NullEstimator
    from rotorpy.sensors.external_mocap import MotionCapture
    from rotorpy.sensors.imu import Imu
    from rotorpy.simulate import simulate
    from rotorpy.vehicles.hummingbird_params import quad_params
    from rotorpy.vehicles.multirotor import Multirotor
    from rotorpy.wind.default_winds import NoWind
    from rotorpy.world import World

    x0 = _initial_state(quad_params)
    vehicle = Multirotor(quad_params, initial_state=x0)
    controller = SE3Control(quad_params)
    traj = HelixTraj()
    rate = 1.0 / dt
    imu = Imu(p_BS=np.zeros(3), R_BS=np.eye(3), sampling_rate=rate)
    mocap_params = {
        "pos_noise_density": 0.0005 * np.ones(3),
        "vel_noise_density": 0.0010 * np.ones(3),
        "att_noise_density": 0.0005 * np.ones(3),
        "rate_noise_density": 0.0005 * np.ones(3),
        "vel_artifact_max": 5,
        "vel_artifact_prob": 0.001,
        "rate_artifact_max": 1,
        "rate_artifact_prob": 0.0002,
    }  # fmt: skip  (RotorPy's Environment defaults)
    mocap = MotionCapture(sampling_rate=rate, mocap_params=mocap_params, with_artifacts=False)
    world = World.empty((-30, 30, -30, 30, -30, 30))
    t0 = time.perf_counter()
    out = simulate(
        world, x0, vehicle, controller, traj, NoWind(), imu, mocap, NullEstimator(), t_final, dt, 0.25, False,
        terminate=False,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    t, state, flat, exit_status = out[0], out[1], out[3], out[8]
    err = np.linalg.norm(state["x"] - flat["x"], axis=1)
    steps = len(t) - 1
    return {
        "steps": steps,
        "wall_seconds": wall,
        "vehicle_steps_per_s": steps / wall,
        "exit_status": exit_status.name,
        "pos_err_max_20_30": float(err[(t >= 20.0 - 1e-9) & (t <= 30.0 + 1e-9)].max()) if t[-1] >= 30 - 1e-9 else None,
    }


def run_batched(batch: int, dt: float, t_final: float) -> dict:
    """``batch`` vehicles through ``rotorpy.simulate.simulate_batch``, BatchedSE3Control."""
    import torch
    from rotorpy.controllers.quadrotor_control import BatchedSE3Control
    from rotorpy.sensors.imu import BatchedImu
    from rotorpy.simulate import simulate_batch
    from rotorpy.trajectories.batched_traj import BatchedTrajectory
    from rotorpy.vehicles.hummingbird_params import quad_params
    from rotorpy.vehicles.multirotor import BatchedMultirotor, BatchedMultirotorParams
    from rotorpy.wind.default_winds import BatchedNoWind
    from rotorpy.world import World

    device = torch.device("cpu")
    params = BatchedMultirotorParams([quad_params] * batch, batch, device)
    x0 = _initial_state(quad_params)
    init = {k: torch.tensor(np.tile(v, (batch, 1)), device=device, dtype=torch.float64) for k, v in x0.items()}
    vehicles = BatchedMultirotor(params, batch, init, device=device, control_abstraction="cmd_motor_speeds")
    controller = BatchedSE3Control(params, batch, device)
    trajs = BatchedTrajectory([HelixTraj() for _ in range(batch)], device=device)
    world = World.empty((-30, 30, -30, 30, -30, 30))
    imu = BatchedImu(batch, sampling_rate=1.0 / dt, device=device)
    t0 = time.perf_counter()
    out = simulate_batch(
        world, init, vehicles, controller, trajs, BatchedNoWind(batch), imu, np.full(batch, t_final), dt,
        0.25,
        terminate=False,
    )  # fmt: skip
    wall = time.perf_counter() - t0
    steps = int(round(t_final / dt))
    return {
        "steps": steps,
        "wall_seconds": wall,
        "vehicle_steps_per_s": batch * steps / wall,
        "outputs": len(out),
    }


def main() -> None:
    import rotorpy

    version = getattr(rotorpy, "__version__", None)
    if version is None:
        from importlib.metadata import version as _v

        version = _v("rotorpy")
    print(json.dumps({"ready": True, "rotorpy": version, "numpy": np.__version__}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        if req.get("case") == "quit":
            break
        try:
            if req["case"] == "single":
                rep = run_single(req["dt"], req["t_final"])
            else:
                rep = run_batched(req["B"], req["dt"], req["t_final"])
            rep["ok"] = True
        except Exception as exc:  # reported to the parent, which records it in the JSON
            rep = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
        print(json.dumps(rep), flush=True)


if __name__ == "__main__":
    main()
