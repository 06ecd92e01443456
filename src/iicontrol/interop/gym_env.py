"""Gymnasium environment ``iicontrol/QuadrotorTrack-v0``: track a scenario's reference with the quadrotor.

The plant is the engine's (docs/model.md, Quadrotor plant: (4.10), (4.14), corrected J2 of (4.5),
mixer (4.15) with ``d_y = c_d/k``) in its Euler form, with the true, possibly time-varying
parameters of the config's ``[uncertainty.<param>]`` tables and the disturbance d(t) of
``[disturbance]`` (5.45). The agent's action replaces the outer loop (and, in torque mode, the
inner loop too); every other stage is the compiled engine's own: the signals of
:mod:`~iicontrol.quadrotor.uncertainty`, the tracking differentiator (5.31), the ``ii`` inner loop,
the Ω fixed point, inverse mixer and rotor clipping of :mod:`~iicontrol.quadrotor.actuation`, the
plant right-hand side :func:`~iicontrol.quadrotor.model.plant_rates`, the Runge-Kutta stages of
:mod:`iicontrol.sim.rk` and the exit rules of :mod:`~iicontrol.quadrotor.limits`. Each
:meth:`~QuadrotorTrackEnv.step` holds the action for ``frame_skip`` steps of ``sim.dt`` of the
config's Runge-Kutta scheme (RK4 by default), compiled with numba.

Actions (``Box(-1, 1, (4,))``; zero is hover; :meth:`~QuadrotorTrackEnv.command_from_action`
gives the physical command):

* ``mode="torque"``: ``(u_T, τ_p, τ_q, τ_r)`` with ``u_T = m g (1 + a0)`` in N and
  ``τ_i = max_torque_i · a_i`` in N·m, mixed to rotor forces by the inverse of (4.15) and
  clipped at zero (docs/model.md, Rotor mixer).
* ``mode="attitude"`` (default): ``(φd, θd, ψ̇d, u_T)`` with ``φd = max_tilt·a0``,
  ``θd = max_tilt·a1`` (rad), ``ψ̇d = max_yaw_rate·a2`` (rad/s; with ``yaw="angle"``:
  ``ψd = π·a2`` rad) and ``u_T = m g (1 + a3)``. The attitude command is tracked by the built-in
  ``ii`` inner loop (docs/model.md, Euler-coordinate I&I law; gains ``inner.mu``, ``inner.gamma``)
  behind the tracking differentiator (5.31) (``inner.Lambda``), with Ω from the controller's own
  command (docs/model.md, Net rotor speed inside the controllers); the controller uses the
  nominal parameters (``inner.nominal``) and the true state.

Observation (``Box``, shape (12,), float64): ``η1 − η1d`` (m), ``η̇1 − η̇1d`` (m/s),
``(φ, θ, ψ)`` (rad; φ and ψ wrapped to [−π, π)), ``(p, q, r)`` (rad/s), plus Gaussian sensor
noise of ``sensor.position_sigma``, ``attitude_sigma`` and ``body_rate_sigma`` (drawn from the
episode's counter-based stream ``env.observation``, sample index = frame). ``info["state"]`` holds
the noise-free 12-state. ``dtype=np.float32`` gives float32 observations (computed in float64).

Reward: ``−‖η1 − η1d‖₂ − control_cost·‖a‖²`` after the step (``−limits.position_error`` when the
error is not finite).

Termination (docs/model.md, Exit status; limits from ``[limits]``): non-finite state,
``|θ| ≥ limits.theta_deg``, position error ``> limits.position_error``, a commanded rotor force
``> limits.rotor_force``, or an observation outside its box (velocity error
``> max_velocity_error``, body rate ``> max_body_rate``:
:attr:`~iicontrol.sim.status.ExitStatus.STATE_BOUND`); ``info["status"]`` is then ``"diverged"``
with ``info["diverged_reason"]``. Truncation after ``duration`` seconds (default ``sim.duration``).

Reset: ``initial.*`` of the config plus uniform offsets in ``±initial_position_range`` (m) and
``±initial_attitude_range`` (rad); ``options={"state": x12}`` starts from a given state instead.
With ``randomize={"m": 0.1, "I_x": 0.2, ...}`` each episode's true plant parameter ``p`` is
``p0 (1 + w u)``, ``u`` uniform in [−1, 1] (the controller keeps the nominal values). Every random
draw of an episode (offsets, randomised parameters, the random-signal seed of the disturbance and
the Gaussian parameter processes, observation noise) comes from counter-based streams (docs/model.md,
Random streams) keyed by the reset seed and the episode number: ``reset(seed=s)`` starts episode 0
of key ``s``, each later ``reset()`` the next episode (an unseeded first reset draws the key from
``np_random``). Element i of the vector environment
(:class:`~iicontrol.interop.vector_env.QuadrotorTrackVectorEnv`) seeded ``s`` is this environment
seeded ``s + i``, bit for bit: both run the compiled step of :mod:`~iicontrol.interop.env_kernel`,
this one as a batch of one.

Rendering: ``render_mode="rgb_array"`` makes :meth:`~QuadrotorTrackEnv.render` return an RGB frame
(uint8, (H, W, 3)) of the vehicle, its recent trail and the reference
(:func:`iicontrol.plots.animation.render_rgb_frame`, imported on the first call).

:func:`register_envs` registers both the single environment (``entry_point``) and the vector one
(``vector_entry_point``: ``gymnasium.make_vec(ENV_ID, num_envs=N, vectorization_mode="vector_entry_point")``).
Gymnasium >= 1.0 no longer loads the ``gymnasium.envs`` entry point by itself: import this module
(``import iicontrol.interop.gym_env``) or use ``gymnasium.make("iicontrol.interop.gym_env:
iicontrol/QuadrotorTrack-v0")``; older Gymnasium versions call :func:`register_envs` through the
entry point declared in ``pyproject.toml``.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the optional dependency
    raise ImportError("iicontrol.interop.gym_env needs Gymnasium: pip install 'iicontrol[gym]'") from exc

from ..errors import ConfigError
from ..sim.status import ExitStatus
from . import ENV_ID
from . import env_kernel as ek
from .env_core import EnvBatch, make_config

__all__ = ["ENV_ID", "QuadrotorTrackEnv", "register_envs"]

EF, EI = ek.EF, ek.EI
_MESSAGES = {s.value: s.message for s in ExitStatus}
#: Positions kept for the rendered trail.
TRAIL_LENGTH = 300
_DTYPES = {np.dtype(np.float64): np.float64, np.dtype(np.float32): np.float32}


def observation_dtype(dtype) -> type:
    """``np.float64`` or ``np.float32`` from a dtype-like; ConfigError otherwise."""
    try:
        key = np.dtype(dtype)
    except TypeError:
        key = None
    if key not in _DTYPES:
        raise ConfigError(f"dtype: must be float64 or float32, got {dtype!r}")
    return _DTYPES[key]


class QuadrotorTrackEnv(gymnasium.Env):
    """Reference tracking with the engine's quadrotor (see the module docstring for the spaces).

    Args:
        config: :class:`~iicontrol.quadrotor.config.QuadrotorConfig` or a mapping (validated like a
            scenario file); default: built from ``scenario``/``variant``/``overrides``
            (``iicontrol.api.make_config``), i.e. the defaults (helix) when none is given.
        scenario: Scenario name or TOML path (ignored when ``config`` is given).
        variant: Variant of ``scenario``.
        overrides: Dotted-key overrides (``{"reference.kind": "setpoint"}``).
        mode: ``"attitude"`` (default) or ``"torque"``.
        yaw: Attitude mode only: ``"rate"`` (action 2 is ψ̇d, default) or ``"angle"`` (ψd).
        frame_skip: Integration steps of ``sim.dt`` per action (default 10: 100 Hz at 1 ms).
        duration: Episode length, s (default ``sim.duration``).
        initial_position_range: Half-width of the uniform initial position offset, m.
        initial_attitude_range: Half-width of the uniform initial roll/pitch/yaw offset, rad.
        max_tilt: Attitude mode: roll/pitch command at ``|a| = 1``, rad (< 89°).
        max_yaw_rate: Attitude mode, ``yaw="rate"``: yaw-rate command at ``|a| = 1``, rad/s.
        max_torque: Torque mode: ``(τ_p, τ_q, τ_r)`` at ``|a| = 1``, N·m.
        max_velocity_error: Observation bound of ``η̇1 − η̇1d``, m/s (the episode ends beyond it).
        max_body_rate: Observation bound of ``(p, q, r)``, rad/s (the episode ends beyond it).
        control_cost: Weight of ``‖a‖²`` in the reward.
        randomize: Per-episode randomisation of the true plant parameters: relative half-width per
            parameter name (``m``, ``k_t``, ``k_r``, ``I_x``, ``I_y``, ``I_z``, ...); default none.
        dtype: Observation dtype, ``np.float64`` (default) or ``np.float32``.
        render_mode: ``None`` or ``"rgb_array"``.

    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array"], "render_fps": 100}

    def __init__(
        self,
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
        config = make_config(config, scenario, variant, overrides)
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode: unsupported {render_mode!r}; allowed: None, 'rgb_array'")
        self.dtype = observation_dtype(dtype)
        batch = EnvBatch(
            config, 1, mode=mode, yaw=yaw, frame_skip=frame_skip, duration=duration,
            initial_position_range=initial_position_range, initial_attitude_range=initial_attitude_range,
            max_tilt=max_tilt, max_yaw_rate=max_yaw_rate, max_torque=max_torque,
            max_velocity_error=max_velocity_error, max_body_rate=max_body_rate, control_cost=control_cost,
            randomize=randomize,
        )  # fmt: skip
        self._batch = batch
        self.config = config
        self.mode, self.yaw, self.frame_skip, self.dt = batch.mode, batch.yaw, batch.frame_skip, batch.dt
        self.n_frames, self.duration = batch.n_frames, batch.duration
        self.initial_position_range = batch.initial_position_range
        self.initial_attitude_range = batch.initial_attitude_range
        self.max_tilt, self.max_yaw_rate, self.max_torque = batch.max_tilt, batch.max_yaw_rate, batch.max_torque
        self.control_cost = batch.control_cost
        self.render_mode = render_mode
        self.metadata = {**self.metadata, "render_fps": round(1.0 / batch.period)}  # actions per second
        high = batch.obs_high
        self.observation_space = spaces.Box(-high.astype(self.dtype), high.astype(self.dtype), dtype=self.dtype)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        self._f, self._i = batch.F[0], batch.I[0]
        self._key: int | None = None
        self._trail: deque = deque(maxlen=TRAIL_LENGTH)
        self._done = True

    # ------------------------------------------------------------------ helpers
    def command_from_action(self, action) -> np.ndarray:
        """Physical command of an action (clipped to ``[-1, 1]``), shape (4,).

        Returns:
            Torque mode ``(u_T [N], τ_p, τ_q, τ_r [N·m])``; attitude mode
            ``(φd, θd [rad], ψ̇d [rad/s] or ψd [rad], u_T [N])``.

        """
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(4), -1.0, 1.0)
        weight = self._batch.weight
        if self.mode == "torque":
            return np.array([weight * (1.0 + a[0]), *(self.max_torque * a[1:])])
        yaw = self.max_yaw_rate * a[2] if self.yaw == "rate" else math.pi * a[2]
        return np.array([self.max_tilt * a[0], self.max_tilt * a[1], yaw, weight * (1.0 + a[3])])

    def plant_parameters(self) -> np.ndarray:
        """Return the episode's true plant parameters (before time variation), shape (N_PLANT,)."""
        return self._batch.plant_parameters()[0]

    @property
    def t(self) -> float:
        """Simulated time of the current state, s."""
        return int(self._i[EI.frame]) * self.frame_skip * self.dt

    def _observation(self) -> np.ndarray:
        return self._f[EF.obs : EF.obs + 12].astype(self.dtype)

    def _info(self) -> dict:
        f, iv = self._f, self._i
        code = int(iv[EI.status])
        frame = int(iv[EI.frame])
        t = frame * self.frame_skip * self.dt
        return {
            "t": t,
            "status": "ok" if code == 0 else "diverged",
            "diverged_reason": _MESSAGES[code],
            "diverged_at": None if code == 0 else (frame - 1) * self.frame_skip * self.dt + int(iv[EI.steps]) * self.dt,
            "position_error": float(f[EF.error]),
            "state": f[EF.state + ek.PLANT12],
            "reference": f[EF.reference : EF.reference + 3].copy(),
            "rotor_forces": f[EF.forces : EF.forces + 4].copy(),
            "command": f[EF.command : EF.command + 4].copy(),
        }

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode (see the module docstring); returns ``(observation, info)``."""
        super().reset(seed=seed)
        iv = self._i
        if seed is not None:
            self._key, iv[EI.episode] = int(seed) & ek.KEY_MASK, 0
        elif self._key is None:
            self._key, iv[EI.episode] = int(self.np_random.integers(0, ek.KEY_MASK)), 0
        else:
            iv[EI.episode] += 1
        iv[EI.key] = self._key
        phase = ek.PHASE_RESET
        state = (options or {}).get("state")
        if state is not None:
            x12 = np.asarray(state, dtype=np.float64)
            if x12.shape != (12,) or not np.all(np.isfinite(x12)):
                raise ConfigError("options.state: must be 12 finite numbers (x y z vx vy vz phi theta psi p q r)")
            self._batch.x12[0] = x12
            phase = ek.PHASE_RESET_GIVEN
        self._batch.run(phase, parallel=False)
        self._done = False
        self._trail.clear()
        if self.render_mode is not None:
            self._trail.append(self._f[EF.state + ek.PLANT12[:3]])
        return self._observation(), self._info()

    def step(self, action):
        """Hold ``action`` for ``frame_skip`` steps; return ``(obs, reward, terminated, truncated, info)``."""
        if self._done:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        self._batch.actions[0] = np.reshape(action, 4)
        self._batch.run(ek.PHASE_STEP, parallel=False)
        iv = self._i
        terminated, truncated = bool(iv[EI.terminated]), bool(iv[EI.truncated])
        self._done = terminated or truncated
        if self.render_mode is not None:
            self._trail.append(self._f[EF.state + ek.PLANT12[:3]])
        return self._observation(), float(self._f[EF.reward]), terminated, truncated, self._info()

    def render(self):
        """RGB frame of the current state (``render_mode="rgb_array"``), uint8 of shape (H, W, 3); else None."""
        if self.render_mode != "rgb_array":
            return None
        from ..plots.animation import render_rgb_frame
        from ..quadrotor.model import quaternion_from_euler

        x = self._f[EF.state + ek.PLANT12]
        quaternion = np.array(quaternion_from_euler(x[6], x[7], x[8]))
        trail = np.array(self._trail) if self._trail else x[None, 0:3]
        reference = self._f[EF.reference : EF.reference + 3].copy()
        return render_rgb_frame(
            x[0:3].copy(), quaternion, trail, reference, self.t, arm_length=float(self.config.plant.l)
        )


def register_envs() -> None:
    """Register ``iicontrol/QuadrotorTrack-v0`` (single and vector entry points) with Gymnasium (idempotent)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(
            id=ENV_ID,
            entry_point="iicontrol.interop.gym_env:QuadrotorTrackEnv",
            vector_entry_point="iicontrol.interop.vector_env:QuadrotorTrackVectorEnv",
        )


register_envs()
