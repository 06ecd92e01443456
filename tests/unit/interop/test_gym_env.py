"""Gymnasium environment ``iicontrol/QuadrotorTrack-v0``.

API: ``check_env`` passes without a single warning in every mode, through ``gymnasium.make`` after
importing the module, through the declared entry point and through the ``module:id`` form;
seeded resets reproduce episodes. Physics: hover is an equilibrium of the torque mode; the
torque mode agrees with an independent adaptive solver of the numpy plant; the
attitude mode's ``ii`` loop gives the closed-form error of (5.19)/F5; divergence ends an
episode with the engine's exit-status reason.
"""

from __future__ import annotations

import math
import subprocess
import sys
import warnings
from importlib.metadata import entry_points

import numpy as np
import pytest
from scipy.integrate import solve_ivp

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from iicontrol.errors import ConfigError  # noqa: E402
from iicontrol.interop import ENV_ID  # noqa: E402
from iicontrol.interop.gym_env import QuadrotorTrackEnv, register_envs  # noqa: E402
from iicontrol.quadrotor.model import mixer_inverse, plant_derivative  # noqa: E402
from iicontrol.quadrotor.params import QuadrotorParams  # noqa: E402

SETPOINT = {"reference.kind": "setpoint", "reference.position": [1.0, 0.0, 0.0]}


def level_state(body_rates=(0.0, 0.0, 0.0)) -> np.ndarray:
    x = np.zeros(12)
    x[0] = 1.0
    x[9:12] = body_rates
    return x


@pytest.mark.parametrize(
    "kwargs", [{"mode": "attitude"}, {"mode": "attitude", "yaw": "angle"}, {"mode": "torque"}], ids=str
)
def test_check_env_passes_without_warnings(kwargs):
    env = gymnasium.make(ENV_ID, **kwargs)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any gymnasium checker warning fails the test
        check_env(env.unwrapped)
    assert env.observation_space.shape == (12,) and env.action_space.shape == (4,)


def test_entry_point_registers_the_environment():
    (ep,) = [e for e in entry_points(group="gymnasium.envs") if e.name == "iicontrol"]
    assert ep.value == "iicontrol.interop.gym_env:register_envs"
    hook = ep.load()
    gymnasium.registry.pop(ENV_ID, None)
    hook()
    hook()  # idempotent: no "overriding environment" warning, same spec
    assert gymnasium.spec(ENV_ID).entry_point == "iicontrol.interop.gym_env:QuadrotorTrackEnv"
    assert isinstance(gymnasium.make(ENV_ID).unwrapped, QuadrotorTrackEnv)


def test_module_colon_id_form_works_in_a_fresh_interpreter():
    code = (
        "import gymnasium; env = gymnasium.make('iicontrol.interop.gym_env:iicontrol/QuadrotorTrack-v0');"
        "obs, info = env.reset(seed=3); print(env.spec.id, obs.shape)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True
    )
    assert out.stdout.split() == ["iicontrol/QuadrotorTrack-v0", "(12,)"]


def rollout(env, seed: int, n: int = 25) -> tuple[np.ndarray, list[float]]:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards = [obs], []
    for _ in range(n):
        obs, rew, term, trunc, _ = env.step(env.action_space.sample() * 0.2)
        observations.append(obs)
        rewards.append(rew)
        if term or trunc:
            break
    return np.array(observations), rewards


@pytest.mark.parametrize("mode", ["attitude", "torque"])
def test_seeded_resets_reproduce_episodes(mode):
    overrides = {"disturbance.kind": "uniform", "sensor.position_sigma": 0.01}  # random signals included
    env_a = QuadrotorTrackEnv(mode=mode, overrides=overrides)
    env_b = QuadrotorTrackEnv(mode=mode, overrides=overrides)
    obs_a, rew_a = rollout(env_a, seed=11)
    obs_b, rew_b = rollout(env_b, seed=11)
    np.testing.assert_array_equal(obs_a, obs_b)
    assert rew_a == rew_b
    obs_c, _ = rollout(env_a, seed=12)
    assert not np.allclose(obs_a[0], obs_c[0])  # initial offsets come from np_random
    # the random initial offsets stay inside the documented ranges
    for seed in range(20):
        _, info = env_a.reset(seed=seed)
        x = info["state"]
        assert np.all(np.abs(x[0:3] - [1.0, 0.0, 0.0]) <= env_a.initial_position_range)
        assert np.all(np.abs(x[6:9]) <= env_a.initial_attitude_range)


def test_hover_action_keeps_the_torque_mode_at_its_equilibrium():
    env = QuadrotorTrackEnv(mode="torque", overrides=SETPOINT)
    env.reset(seed=0, options={"state": level_state()})
    np.testing.assert_allclose(env.command_from_action(np.zeros(4)), [0.52 * 9.8, 0, 0, 0])
    for _ in range(50):
        obs, reward, term, trunc, info = env.step(np.zeros(4))
    np.testing.assert_allclose(info["state"], level_state(), atol=1e-12)
    np.testing.assert_allclose(info["rotor_forces"], 0.52 * 9.8 / 4, rtol=1e-12)
    assert reward == pytest.approx(0.0, abs=1e-12) and not term and not trunc


def test_torque_mode_agrees_with_an_independent_solver():
    """Env RK4 at dt = 1 ms vs scipy RK45 (rtol 1e-11) of the numpy plant with the same rotor forces."""
    env = QuadrotorTrackEnv(mode="torque", overrides=SETPOINT)
    action = np.array([0.1, 0.3, -0.2, 0.5])
    x0 = level_state((0.2, -0.1, 0.05))
    env.reset(seed=0, options={"state": x0})
    cmd = env.command_from_action(action)
    p = QuadrotorParams()
    forces = mixer_inverse(cmd[1], cmd[2], cmd[3], cmd[0], p.l, p.d_y)
    assert min(forces) > 0  # no clipping in this check
    period = env.frame_skip * env.dt
    times = period * np.arange(1, 21)
    sol = solve_ivp(
        lambda t, x: plant_derivative(x, forces, p), (0, times[-1]), x0, rtol=1e-11, atol=1e-13, t_eval=times
    )
    for k in range(len(times)):
        _, _, _, _, info = env.step(action)
        np.testing.assert_allclose(info["state"], sol.y[:, k], atol=1e-9, rtol=0)
    assert np.linalg.norm(info["state"] - x0) > 0.1  # it moved


def test_attitude_mode_ii_loop_has_the_closed_form_error():
    """Level command from level attitude with body rates ν0: X1 ≡ η2d, so e1 obeys
    ë1 + (γ+μ)ė1 + γμ e1 = 0 (corrected (5.50), F5): e1(t) = ν0 (e^{−μt} − e^{−γt})/(γ − μ)."""
    mu, gamma = 6.0, 25.0
    env = QuadrotorTrackEnv(mode="attitude", overrides={**SETPOINT, "inner.mu": mu, "inner.gamma": gamma})
    nu0 = np.array([0.3, -0.2, 0.1])
    env.reset(seed=0, options={"state": level_state(nu0)})
    for _ in range(60):
        _, _, _, _, info = env.step(np.zeros(4))
        t = info["t"]
        e1 = nu0 * (math.exp(-mu * t) - math.exp(-gamma * t)) / (gamma - mu)
        np.testing.assert_allclose(info["state"][6:9], e1, atol=1e-9)
    assert info["t"] == pytest.approx(0.6)


def test_attitude_command_is_reached():
    env = QuadrotorTrackEnv(mode="attitude", yaw="angle", overrides=SETPOINT)
    env.reset(seed=0, options={"state": level_state()})
    action = np.array([0.2, -0.4, 0.1, 0.0])
    for _ in range(300):  # 3 s: the slowest mode e^{−μt} (μ = 8) is down to 4e-11
        _, _, term, _, info = env.step(action)
    assert not term
    np.testing.assert_allclose(info["state"][6:9], [0.2 * 0.5, -0.4 * 0.5, 0.1 * math.pi], atol=1e-6)
    np.testing.assert_allclose(info["command"][:3], [0.1, -0.2, 0.1 * math.pi])


def test_divergence_terminates_with_the_spec_reason():
    env = QuadrotorTrackEnv(mode="torque", overrides=SETPOINT, max_body_rate=50.0)
    obs, _ = env.reset(seed=0, options={"state": level_state()})
    for _ in range(1000):
        obs, reward, term, trunc, info = env.step(np.array([0.0, 0.0, 1.0, 0.0]))  # full pitch torque
        if term or trunc:
            break
    assert term and not trunc
    assert info["status"] == "diverged" and "pitch" in info["diverged_reason"]
    assert abs(info["state"][7]) >= math.radians(89.0)
    assert 0 < info["diverged_at"] <= info["t"]
    assert obs in env.observation_space
    with pytest.raises(RuntimeError, match="finished episode"):
        env.step(np.zeros(4))


def test_episode_truncates_at_the_duration():
    env = QuadrotorTrackEnv(mode="attitude", overrides=SETPOINT, duration=0.25, frame_skip=5)
    env.reset(seed=0, options={"state": level_state()})
    flags = [env.step(np.zeros(4))[3] for _ in range(50)]
    assert flags == [False] * 49 + [True]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"mode": "rpm"}, "mode: unknown mode 'rpm'"),
        ({"yaw": "heading"}, "yaw: unknown value"),
        ({"frame_skip": 0}, "frame_skip: must be an integer >= 1"),
        ({"max_tilt": 2.0}, "max_tilt: must be < 89 deg"),
        ({"max_torque": (0.1, 0.1)}, "max_torque: must be 3 numbers > 0"),
        ({"render_mode": "human"}, "render_mode: unsupported"),
        ({"overrides": {"inner.mu": -1}}, "inner.mu"),
    ],
)
def test_bad_arguments_raise_config_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        QuadrotorTrackEnv(**kwargs)


def test_config_may_be_a_mapping_validated_like_a_scenario_file():
    env = QuadrotorTrackEnv(config={"reference": {"kind": "setpoint", "position": [0.0, 0.0, 2.0]}})
    _, info = env.reset(seed=0)
    np.testing.assert_allclose(info["reference"], [0.0, 0.0, 2.0])
    with pytest.raises(ConfigError, match="reference.kind"):
        QuadrotorTrackEnv(config={"reference": {"kind": "lemniscate"}})
    with pytest.raises(ConfigError, match="config: expected a QuadrotorConfig or a mapping, got int"):
        QuadrotorTrackEnv(config=3)


def test_bad_reset_state_raises():
    env = QuadrotorTrackEnv()
    with pytest.raises(ConfigError, match="options.state: must be 12 finite numbers"):
        env.reset(options={"state": [0.0] * 11})


def test_register_envs_is_idempotent():
    register_envs()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        register_envs()
