"""Vector environment of ``iicontrol/QuadrotorTrack-v0``: ``num_envs`` quadrotors stepped in one compiled call.

``gymnasium.make_vec("iicontrol/QuadrotorTrack-v0", num_envs=N, vectorization_mode="vector_entry_point")``
(after ``import iicontrol.interop.gym_env``) or :class:`QuadrotorTrackVectorEnv` directly. Each
element is the single environment :class:`~iicontrol.interop.gym_env.QuadrotorTrackEnv` with the
same arguments (spaces, action modes, observation, reward, termination and truncation rules: see
that module): both run :func:`~iicontrol.interop.env_kernel.env_batch`, which steps every element
in one call, chunks of elements on numba's threads (``prange``), observation and reward included.

* Seeding: ``reset(seed=s)`` gives element i the key ``s + i``, so element i equals the single
  environment reset with ``seed=s + i``, bit for bit, over its episodes (a list of N seeds sets
  the keys one by one). ``reset()`` without a seed starts every element's next episode; an
  unseeded first reset draws ``s`` from the environment's ``np_random``.
* Autoreset: Gymnasium's next-step mode (``metadata["autoreset_mode"] = AutoresetMode.NEXT_STEP``):
  the step after an element terminated or was truncated resets it (its next episode, as the
  single environment's ``reset()``) and ignores its action; it then returns the first
  observation of the new episode, reward 0 and both flags false.
* ``infos``: ``status`` (:class:`~iicontrol.sim.status.ExitStatus` codes, 0 while running) and
  ``position_error`` (m, noise-free), arrays of shape (N,) with their ``_status`` and
  ``_position_error`` masks (all true).
* ``dtype=np.float32`` gives float32 observations and rewards (computed in float64).
* Results do not depend on the number of threads (``numba.set_num_threads``) or on N.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium.vector import AutoresetMode, VectorEnv
    from gymnasium.vector.utils import batch_space
except ImportError as exc:  # pragma: no cover - exercised only without the optional dependency
    raise ImportError("iicontrol.interop.vector_env needs Gymnasium >= 1.0: pip install 'iicontrol[gym]'") from exc

from ..errors import ConfigError
from . import env_kernel as ek
from .env_core import EnvBatch, make_config
from .gym_env import observation_dtype

__all__ = ["QuadrotorTrackVectorEnv"]

EF, EI = ek.EF, ek.EI


class QuadrotorTrackVectorEnv(VectorEnv):
    """``num_envs`` independent copies of :class:`~iicontrol.interop.gym_env.QuadrotorTrackEnv`, batched.

    Args:
        num_envs: Number of elements (1 to 2**20).
        config: As the single environment (one config for every element).
        scenario: As the single environment.
        variant: As the single environment.
        overrides: As the single environment.
        mode: ``"attitude"`` (default) or ``"torque"``.
        yaw: ``"rate"`` (default) or ``"angle"``.
        frame_skip: Integration steps of ``sim.dt`` per action (default 10).
        duration: Episode length, s (default ``sim.duration``).
        initial_position_range: Half-width of the uniform initial position offset, m.
        initial_attitude_range: Half-width of the uniform initial attitude offset, rad.
        max_tilt: Roll/pitch command at ``|a| = 1``, rad.
        max_yaw_rate: Yaw-rate command at ``|a| = 1``, rad/s.
        max_torque: ``(τ_p, τ_q, τ_r)`` at ``|a| = 1``, N·m.
        max_velocity_error: Observation bound of ``η̇1 − η̇1d``, m/s.
        max_body_rate: Observation bound of ``(p, q, r)``, rad/s.
        control_cost: Weight of ``‖a‖²`` in the reward.
        randomize: Per-episode, per-element randomisation of the true plant parameters
            (relative half-width per parameter name, e.g. ``{"m": 0.2, "I_x": 0.2, "k_t": 0.5}``).
        dtype: ``np.float64`` (default) or ``np.float32`` observations and rewards.
        render_mode: Only ``None``.

    """

    metadata: dict[str, Any] = {"render_modes": [], "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        config=None,
        *,
        scenario: str | None = None,
        variant: str | None = None,
        overrides: Mapping[str, Any] | None = None,
        mode: str = "attitude",
        yaw: str = "rate",
        frame_skip: int = 10,
        duration: float | None = None,
        initial_position_range: float = 0.1,
        initial_attitude_range: float = 0.05,
        max_tilt: float = 0.5,
        max_yaw_rate: float = 1.0,
        max_torque: Sequence[float] = (0.2, 0.2, 0.05),
        max_velocity_error: float = 20.0,
        max_body_rate: float = 20.0,
        control_cost: float = 0.0,
        randomize: Mapping[str, float] | None = None,
        dtype=np.float64,
        render_mode: str | None = None,
    ) -> None:
        if render_mode is not None:
            raise ConfigError(f"render_mode: unsupported {render_mode!r} for the vector environment; allowed: None")
        config = make_config(config, scenario, variant, overrides)
        self.dtype = observation_dtype(dtype)
        batch = EnvBatch(
            config, num_envs, mode=mode, yaw=yaw, frame_skip=frame_skip, duration=duration,
            initial_position_range=initial_position_range, initial_attitude_range=initial_attitude_range,
            max_tilt=max_tilt, max_yaw_rate=max_yaw_rate, max_torque=max_torque,
            max_velocity_error=max_velocity_error, max_body_rate=max_body_rate, control_cost=control_cost,
            randomize=randomize,
        )  # fmt: skip
        self._batch = batch
        self.config = config
        self.num_envs = batch.num_envs
        self.mode, self.yaw, self.frame_skip, self.dt = batch.mode, batch.yaw, batch.frame_skip, batch.dt
        self.n_frames, self.duration = batch.n_frames, batch.duration
        self.max_tilt, self.max_yaw_rate, self.max_torque = batch.max_tilt, batch.max_yaw_rate, batch.max_torque
        self.render_mode = None
        self.metadata = {**self.metadata, "render_fps": round(1.0 / batch.period)}
        high = batch.obs_high.astype(self.dtype)
        self.single_observation_space = gymnasium.spaces.Box(-high, high, dtype=self.dtype)
        self.single_action_space = gymnasium.spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._mask = np.ones(self.num_envs, dtype=bool)
        self._seeded = False

    def reset(self, *, seed: int | Sequence[int] | None = None, options: dict[str, Any] | None = None):
        """Reset every element (see the module docstring); returns ``(observations, infos)``.

        Args:
            seed: ``s`` (element i gets ``s + i``), a sequence of ``num_envs`` seeds, or None.
            options: ``{"state": x12}`` with ``x12`` of shape (12,) or (num_envs, 12) starts from
                given 12-states instead of random offsets.

        """
        keys = self._batch.I[:, EI.key]
        episodes = self._batch.I[:, EI.episode]
        if seed is not None and not isinstance(seed, (int, np.integer)):
            seeds = [int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ConfigError(f"seed: expected {self.num_envs} seeds, got {len(seeds)}")
            super().reset(seed=seeds[0])
            keys[:] = np.array(seeds, dtype=object) & ek.KEY_MASK
            episodes[:] = 0
        elif seed is not None or not self._seeded:
            super().reset(seed=None if seed is None else int(seed))
            base = int(seed) if seed is not None else int(self.np_random.integers(0, ek.KEY_MASK))
            keys[:] = (np.arange(self.num_envs, dtype=object) + base) & ek.KEY_MASK
            episodes[:] = 0
        else:
            episodes += 1
        self._seeded = True
        phase = ek.PHASE_RESET
        state = (options or {}).get("state")
        if state is not None:
            x12 = np.asarray(state, dtype=np.float64)
            if x12.shape not in ((12,), (self.num_envs, 12)) or not np.all(np.isfinite(x12)):
                raise ConfigError(f"options.state: must be finite, of shape (12,) or ({self.num_envs}, 12)")
            self._batch.x12[:] = x12
            phase = ek.PHASE_RESET_GIVEN
        self._batch.run(phase)
        return self._observations(), self._infos()

    def step(self, actions):
        """Step every element (next-step autoreset); returns ``(obs, rewards, terminations, truncations, infos)``."""
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs, 4):
            raise ConfigError(f"actions: expected shape ({self.num_envs}, 4), got {actions.shape}")
        self._batch.run(ek.PHASE_STEP, actions)
        iv = self._batch.I
        rewards = self._batch.F[:, EF.reward].astype(self.dtype)
        return (
            self._observations(),
            rewards,
            iv[:, EI.terminated].astype(bool),
            iv[:, EI.truncated].astype(bool),
            self._infos(),
        )

    def _observations(self) -> np.ndarray:
        return np.ascontiguousarray(self._batch.observations, dtype=self.dtype)

    def _infos(self) -> dict[str, np.ndarray]:
        return {
            "status": self._batch.I[:, EI.status].copy(),
            "_status": self._mask,
            "position_error": self._batch.F[:, EF.error].copy(),
            "_position_error": self._mask,
        }

    def plant_parameters(self) -> np.ndarray:
        """Return the true plant parameters of each element's episode (before time variation), (num_envs, N_PLANT)."""
        return self._batch.plant_parameters()

    def element_state(self, i: int) -> np.ndarray:
        """Noise-free 12-state ``x y z vx vy vz φ θ ψ p q r`` of element ``i``, shape (12,)."""
        return self._batch.plant_state(i)
