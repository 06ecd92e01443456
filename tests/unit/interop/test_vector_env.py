"""Vector environment ``iicontrol/QuadrotorTrack-v0`` and the rules it shares with the single one.

Element i of the vector environment is the single environment seeded ``seed + i``, bit for bit,
over episodes with next-step autoresets; results do not depend on N or the thread count. Every
termination rule (pitch limit, state bound, position error, rotor force) and both reward terms
(tracking, action cost) are checked on both environments against quantities computed here.
"""

from __future__ import annotations

import math
import warnings

import numba
import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402
from gymnasium.vector import AutoresetMode  # noqa: E402

from iicontrol.errors import ConfigError  # noqa: E402
from iicontrol.interop import ENV_ID  # noqa: E402
from iicontrol.interop.env_kernel import EI  # noqa: E402
from iicontrol.interop.gym_env import QuadrotorTrackEnv  # noqa: E402
from iicontrol.interop.vector_env import QuadrotorTrackVectorEnv  # noqa: E402
from iicontrol.quadrotor.layout import O  # noqa: E402
from iicontrol.quadrotor.params import PLANT_PARAM_NAMES, QuadrotorParams  # noqa: E402
from iicontrol.quadrotor.wind import wind_series  # noqa: E402
from iicontrol.sim.status import ExitStatus  # noqa: E402

SETPOINT = {"reference.kind": "setpoint", "reference.position": [1.0, 0.0, 0.0]}
#: Random signals everywhere: disturbance, observation noise, randomised plant, short episodes.
BUSY = {
    "overrides": {"disturbance.kind": "uniform", "sensor.position_sigma": 0.01, "sensor.body_rate_sigma": 0.02},
    "randomize": {"m": 0.2, "I_x": 0.2, "I_y": 0.2, "I_z": 0.2, "k_t": 0.5, "k_r": 0.5},
    "duration": 0.12,
    "frame_skip": 4,
}
LEVEL = np.array([1.0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])


def both(**kwargs):
    """A single environment and a vector environment of 3 elements with the same arguments."""
    return QuadrotorTrackEnv(**kwargs), QuadrotorTrackVectorEnv(3, **kwargs)


def test_make_vec_builds_the_vector_env_with_next_step_autoreset():
    envs = gymnasium.make_vec(ENV_ID, num_envs=5, vectorization_mode="vector_entry_point", mode="torque")
    assert isinstance(envs, QuadrotorTrackVectorEnv) and envs.num_envs == 5 and envs.mode == "torque"
    assert envs.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, infos = envs.reset(seed=0)
    assert obs.shape == (5, 12) and obs in envs.observation_space
    assert envs.action_space.shape == (5, 4) and envs.single_action_space.shape == (4,)
    obs, rew, term, trunc, infos = envs.step(envs.action_space.sample())
    assert rew.shape == term.shape == trunc.shape == infos["status"].shape == (5,)


@pytest.mark.parametrize("mode", ["attitude", "torque"])
def test_element_i_equals_the_single_env_seeded_seed_plus_i(mode):
    """Whole episodes with resets (short episodes, terminations and truncations), bit for bit in float64."""
    n, seed = 3, 40
    kwargs = {**BUSY, "mode": mode, "duration": 0.2, "max_velocity_error": 1.0}
    fall = np.array([-1.0, 0, 0, 0] if mode == "torque" else [0, 0, 0, -1.0], dtype=np.float32)  # u_T = 0
    vec = QuadrotorTrackVectorEnv(n, **kwargs)
    singles = [QuadrotorTrackEnv(**kwargs) for _ in range(n)]
    obs_v, _ = vec.reset(seed=seed)
    obs_s = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_array_equal(obs_v, np.array(obs_s))
    rng = np.random.default_rng(1)
    done = np.zeros(n, dtype=bool)
    ends = {"terminated": 0, "truncated": 0}
    for _ in range(80):  # element 0 falls and terminates on the velocity bound, the others are truncated
        actions = (0.3 * rng.uniform(-1.0, 1.0, (n, 4))).astype(np.float32)
        actions[0] += fall
        obs_v, rew_v, term_v, trunc_v, _ = vec.step(actions)
        for i, env in enumerate(singles):
            if done[i]:  # next-step autoreset: the vector env resets, the action is ignored
                obs, _ = env.reset()
                rew, term, trunc = 0.0, False, False
            else:
                obs, rew, term, trunc, _ = env.step(actions[i])
            np.testing.assert_array_equal(obs_v[i], obs)
            assert (rew_v[i], term_v[i], trunc_v[i]) == (rew, term, trunc)
            np.testing.assert_array_equal(vec.element_state(i), env.unwrapped._batch.plant_state(0))
        ends["terminated"] += int(term_v.sum())
        ends["truncated"] += int(trunc_v.sum())
        done = term_v | trunc_v
    assert ends["terminated"] > 0 and ends["truncated"] > 0


def test_results_do_not_depend_on_batch_size_or_threads():
    actions = np.random.default_rng(3).uniform(-1, 1, (12, 40, 4))

    def run(n, threads):
        previous = numba.get_num_threads()
        numba.set_num_threads(threads)
        try:
            env = QuadrotorTrackVectorEnv(n, **BUSY)
            out = [env.reset(seed=7)[0][:8]]
            for a in actions:
                obs, rew, term, trunc, _ = env.step(a[:n])
                out += [obs[:8], rew[:8], term[:8], trunc[:8]]
            return out
        finally:
            numba.set_num_threads(previous)

    base = run(8, 1)  # one chunk of 8 on one thread
    threads = numba.config.NUMBA_NUM_THREADS
    if threads == 1:
        pytest.skip("numba has one thread here: nothing runs in parallel")
    # 40 elements: three chunks, run in parallel with more than one thread
    for n, k in [(40, 1), (40, threads), (8, threads)]:
        for x, y in zip(base, run(n, k), strict=True):
            np.testing.assert_array_equal(x, y)


def test_first_elements_do_not_depend_on_batch_size():
    small, large = QuadrotorTrackVectorEnv(4, **BUSY), QuadrotorTrackVectorEnv(50, **BUSY)
    np.testing.assert_array_equal(small.reset(seed=5)[0], large.reset(seed=5)[0][:4])
    actions = np.random.default_rng(0).uniform(-1, 1, (50, 4))
    for _ in range(10):
        out_s, out_l = small.step(actions[:4]), large.step(actions)
        for x, y in zip(out_s[:4], out_l[:4], strict=True):
            np.testing.assert_array_equal(x, y[:4])


# --------------------------------------------------------------------------- termination rules
def _status_of(info_reason: str | None) -> int:
    return next(s.value for s in ExitStatus if s.message == info_reason)


@pytest.mark.parametrize(
    ("name", "kwargs", "action", "status"),
    [
        # full pitch torque from rest: θ reaches limits.theta_deg (89°) before |q| reaches 50 rad/s
        ("pitch", {"mode": "torque", "max_body_rate": 50.0}, [0.0, 0.0, 1.0, 0.0], ExitStatus.PITCH_LIMIT),
        # the same torque with a body-rate bound of 1 rad/s: the observation box ends it first
        ("body rate", {"mode": "torque", "max_body_rate": 1.0}, [0.0, 0.0, 1.0, 0.0], ExitStatus.STATE_BOUND),
        # free fall (u_T = 0): the velocity-error bound of 0.2 m/s
        ("velocity", {"mode": "torque", "max_velocity_error": 0.2}, [-1.0, 0.0, 0.0, 0.0], ExitStatus.STATE_BOUND),
        # free fall with a position-error limit of 0.05 m
        ("position", {"mode": "attitude", "overrides": {**SETPOINT, "limits.position_error": 0.05}},
         [0.0, 0.0, 0.0, -1.0], ExitStatus.POSITION_ERROR),
        # full thrust, 2 m g, is 2.548 N per rotor: above a rotor-force limit of 2 N at the first step
        ("rotor force", {"mode": "attitude", "overrides": {**SETPOINT, "limits.rotor_force": 2.0}},
         [0.0, 0.0, 0.0, 1.0], ExitStatus.ROTOR_FORCE),
    ],
    ids=lambda v: v if isinstance(v, str) else "",
)
def test_each_termination_rule_ends_both_envs(name, kwargs, action, status):
    kwargs = {"overrides": SETPOINT, **kwargs, "initial_position_range": 0.0, "initial_attitude_range": 0.0}
    single, vector = both(**kwargs)
    single.reset(seed=0, options={"state": LEVEL})
    vector.reset(seed=0, options={"state": LEVEL})
    action = np.array(action)
    ends = []
    for env in (single, vector):
        vector_env = env is vector
        for k in range(1, 400):  # noqa: B007  (k is the frame at the end)
            if vector_env:
                _, _, term, trunc, info = env.step(np.tile(action, (3, 1)))
                term, trunc, code = bool(term[0]), bool(trunc[0]), int(info["status"][0])
                x = env.element_state(0)
            else:
                _, _, term, trunc, info = env.step(action)
                code, x = _status_of(info["diverged_reason"]), info["state"]
            if term or trunc:
                break
        assert term and not trunc and code == status, (name, code)
        ends.append(k)
        # the rule's own quantity is past its limit at the end
        g, m = 9.8, 0.52
        if status == ExitStatus.PITCH_LIMIT:
            assert abs(x[7]) >= math.radians(89.0) and np.all(np.abs(x[9:12]) <= 50.0)
        elif name == "body rate":
            assert abs(x[10]) > 1.0 and abs(x[7]) < 1.0
        elif name == "velocity":
            assert abs(x[5]) > 0.2 and np.linalg.norm(x[0:3] - [1, 0, 0]) < 0.05
        elif status == ExitStatus.POSITION_ERROR:
            assert np.linalg.norm(x[0:3] - [1.0, 0.0, 0.0]) > 0.05
        elif status == ExitStatus.ROTOR_FORCE:
            assert k == 1 and 2 * m * g / 4 > 2.0
    assert ends[0] == ends[1]


# --------------------------------------------------------------------------- reward terms
@pytest.mark.parametrize("vector", [False, True], ids=["single", "vector"])
def test_reward_is_minus_the_tracking_error_minus_the_action_cost(vector):
    """Setpoint (1, 0, 0): reward = −‖x − (1, 0, 0)‖ − c ‖clip(a)‖², with x the noise-free position."""
    cost = 0.25
    kwargs = {"overrides": SETPOINT, "mode": "attitude", "control_cost": cost}
    env = QuadrotorTrackVectorEnv(3, **kwargs) if vector else QuadrotorTrackEnv(**kwargs)
    env.reset(seed=2)
    rng = np.random.default_rng(4)
    for _ in range(15):
        a = rng.uniform(-1.3, 1.3, 4)  # partly outside the box: the cost is of the clipped action
        if vector:
            _, rew, term, _, _ = env.step(np.tile(a, (3, 1)))
            rew, x = rew[0], env.element_state(0)
        else:
            _, rew, term, _, info = env.step(a)
            x = info["state"]
        assert not np.any(term)
        expected = -math.dist(x[0:3], (1.0, 0.0, 0.0)) - cost * float(np.sum(np.clip(a, -1, 1) ** 2))
        assert rew == pytest.approx(expected, rel=1e-13, abs=1e-15)
        assert cost * float(np.sum(np.clip(a, -1, 1) ** 2)) > 1e-3  # the action-cost term matters here


@pytest.mark.parametrize("vector", [False, True], ids=["single", "vector"])
def test_non_finite_error_gives_minus_the_position_limit(vector):
    # a huge initial velocity overflows the state within the first frame: NaN/inf state, reward −limit
    kwargs = {"overrides": {**SETPOINT, "limits.position_error": 7.0}, "mode": "torque",
              "max_velocity_error": 1e308}  # fmt: skip
    env = QuadrotorTrackVectorEnv(3, **kwargs) if vector else QuadrotorTrackEnv(**kwargs)
    state = LEVEL.copy()
    state[3] = 1e306
    env.reset(seed=0, options={"state": state})
    out = env.step(np.zeros((3, 4)) if vector else np.zeros(4))
    rew, term = (out[1][0], out[2][0]) if vector else (out[1], out[2])
    assert term and rew == -7.0


# --------------------------------------------------------------------------- randomisation, dtype, checks
def test_randomized_masses_are_per_element_and_per_episode_and_drive_the_plant():
    """Hover thrust m_n g on a true mass m from rest: v_z(t) = (m_n g − m g)/k_t (1 − e^{−k_t t/m})."""
    width = 0.2
    env = QuadrotorTrackVectorEnv(16, mode="torque", overrides=SETPOINT, randomize={"m": width, "k_t": 0.3})
    env.reset(seed=9, options={"state": LEVEL})
    params = env.plant_parameters()
    base = QuadrotorParams()
    m, k_t = params[:, PLANT_PARAM_NAMES.index("m")], params[:, PLANT_PARAM_NAMES.index("k_t")]
    assert np.all(np.abs(m / base.m - 1.0) <= width) and np.all(np.abs(k_t / base.k_t - 1.0) <= 0.3)
    assert len(np.unique(m)) == 16  # each element its own draw
    untouched = [j for j, n in enumerate(PLANT_PARAM_NAMES) if n not in ("m", "k_t")]
    np.testing.assert_array_equal(params[:, untouched], np.tile(base.to_array()[untouched], (16, 1)))
    env.step(np.zeros((16, 4)))
    t = env.frame_skip * env.dt
    for i in range(16):
        vz = (base.m * base.g - m[i] * base.g) / k_t[i] * (1.0 - math.exp(-k_t[i] * t / m[i]))
        assert env.element_state(i)[5] == pytest.approx(vz, rel=1e-9, abs=1e-14)
    env.reset()  # the next episode draws again
    assert not np.any(env.plant_parameters()[:, 0] == m)
    single = QuadrotorTrackEnv(mode="torque", overrides=SETPOINT, randomize={"m": width, "k_t": 0.3})
    single.reset(seed=9 + 5)
    single.reset()
    np.testing.assert_array_equal(single.plant_parameters(), env.plant_parameters()[5])


def test_float32_observations_and_rewards():
    env = QuadrotorTrackVectorEnv(4, dtype=np.float32)
    obs, _ = env.reset(seed=0)
    obs, rew, *_ = env.step(np.zeros((4, 4)))
    assert obs.dtype == np.float32 and rew.dtype == np.float32 and obs in env.observation_space
    ref = QuadrotorTrackVectorEnv(4)
    ref.reset(seed=0)
    obs64, rew64, *_ = ref.step(np.zeros((4, 4)))
    np.testing.assert_array_equal(obs, obs64.astype(np.float32))
    single = QuadrotorTrackEnv(dtype=np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(single, skip_render_check=True)


def test_vector_reset_with_seed_list_and_unseeded_continuation():
    env = QuadrotorTrackVectorEnv(3, **BUSY)
    a, _ = env.reset(seed=[10, 20, 30])
    b, _ = env.reset()
    singles = [QuadrotorTrackEnv(**BUSY) for _ in range(3)]
    for i, (env1, s) in enumerate(zip(singles, (10, 20, 30), strict=True)):
        np.testing.assert_array_equal(a[i], env1.reset(seed=s)[0])
        np.testing.assert_array_equal(b[i], env1.reset()[0])


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"num_envs": 0}, "num_envs: must be an integer in"),
        ({"randomize": {"mass": 0.1}}, "randomize.mass: unknown plant parameter"),
        ({"randomize": {"m": 1.5}}, r"randomize.m: relative width must be in \[0, 1\)"),
        ({"dtype": np.int32}, "dtype: must be float64 or float32"),
        ({"render_mode": "human"}, "render_mode: unsupported"),
    ],
)
def test_bad_vector_arguments_raise_config_errors(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        QuadrotorTrackVectorEnv(**{"num_envs": 2, **kwargs})


def test_bad_actions_and_states_raise():
    env = QuadrotorTrackVectorEnv(2)
    env.reset(seed=0)
    with pytest.raises(ConfigError, match=r"actions: expected shape \(2, 4\)"):
        env.step(np.zeros((3, 4)))
    with pytest.raises(ConfigError, match="seed: expected 2 seeds"):
        env.reset(seed=[1, 2, 3])
    with pytest.raises(ConfigError, match="options.state: must be finite"):
        env.reset(options={"state": np.zeros(11)})


def test_render_returns_an_rgb_frame():
    animation = pytest.importorskip("iicontrol.plots.animation")
    if not hasattr(animation, "render_rgb_frame"):
        pytest.skip("iicontrol.plots.animation.render_rgb_frame is not available")
    env = QuadrotorTrackEnv(render_mode="rgb_array", overrides=SETPOINT)
    env.reset(seed=0)
    for _ in range(5):
        env.step(np.zeros(4))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 1  # something is drawn
    assert QuadrotorTrackEnv().render() is None


GUSTS = {"wind.kind": "dryden", "wind.mean_speed": 2.0, "wind.speed_6m": 2.0, "wind.altitude": 6.1}


def test_dryden_wind_reaches_the_plant_through_the_drag():
    """Gusty minus calm horizontal velocity obeys dδv/dt = −(k_t/m)(δv − w): the attitude does not feel the wind.

    The same seeds give the same initial states and the same attitude motion with and without wind,
    so δv(t) = (k_t/m) ∫ e^{−(k_t/m)(t−s)} w(s) ds with w from the engine's own wind of the same seed.
    """
    kwargs = {"mode": "torque", "duration": 0.5, "frame_skip": 10}
    gusty = QuadrotorTrackVectorEnv(2, overrides=GUSTS, **kwargs)
    calm = QuadrotorTrackVectorEnv(2, **kwargs)
    gusty.reset(seed=7)
    calm.reset(seed=7)
    batch = gusty._batch
    frames = 30
    for _ in range(frames):
        gusty.step(np.zeros((2, 4)))
        calm.step(np.zeros((2, 4)))
    t_end = frames * batch.period
    k_t = gusty.config.plant.k_t
    m = gusty.config.plant.m
    rate = k_t / m
    s = np.linspace(0.0, t_end, 30001)
    for i in range(2):
        seed = int(batch.I[i, EI.opt + O.seed])
        w = wind_series(s, gusty.config.wind, seed, batch.duration)
        assert np.ptp(w[:, 0]) > 1e-3 and np.ptp(w[:, 1]) > 1e-3  # a wind that varies in both horizontal axes
        kernel = rate * np.exp(-rate * (t_end - s))
        expected = [np.trapezoid(kernel * w[:, a], s) for a in range(2)]
        delta = gusty.element_state(i)[3:5] - calm.element_state(i)[3:5]
        np.testing.assert_allclose(delta, expected, rtol=2e-5, atol=1e-9)
