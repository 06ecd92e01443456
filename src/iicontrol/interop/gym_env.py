"""Gymnasium environment ``iicontrol/QuadrotorTrack-v0``: track a scenario's reference with the quadrotor.

The plant is the 12-state Euler form of SPEC 3.1 (thesis (4.10), (4.14), corrected J2 of (4.5),
mixer (4.15) with ``d_y = c_d/k``), with the true, possibly time-varying parameters of the
config's ``[uncertainty.<param>]`` tables and the disturbance d(t) of ``[disturbance]`` (5.45).
Each :meth:`~QuadrotorTrackEnv.step` holds the action for ``frame_skip`` steps of ``sim.dt``
of the config's Runge-Kutta scheme (RK4 by default), compiled with numba.

Actions (``Box(-1, 1, (4,))``; zero is hover; :meth:`~QuadrotorTrackEnv.command_from_action`
gives the physical command):

* ``mode="torque"``: ``(u_T, τ_p, τ_q, τ_r)`` with ``u_T = m g (1 + a0)`` in N and
  ``τ_i = max_torque_i · a_i`` in N·m, mixed to rotor forces by the inverse of (4.15) and
  clipped at zero (SPEC 6.1).
* ``mode="attitude"`` (default): ``(φd, θd, ψ̇d, u_T)`` with ``φd = max_tilt·a0``,
  ``θd = max_tilt·a1`` (rad), ``ψ̇d = max_yaw_rate·a2`` (rad/s; with ``yaw="angle"``:
  ``ψd = π·a2`` rad) and ``u_T = m g (1 + a3)``. The attitude command is tracked by the built-in
  ``ii`` inner loop of SPEC 3.5A (gains ``inner.mu``, ``inner.gamma``) behind the tracking
  differentiator (5.31) (``inner.Lambda``), with Ω from the controller's own command (SPEC 6.2);
  the controller uses the nominal parameters (``inner.nominal``) and the true state.

Observation (``Box``, shape (12,), float64): ``η1 − η1d`` (m), ``η̇1 − η̇1d`` (m/s),
``(φ, θ, ψ)`` (rad; φ and ψ wrapped to [−π, π)), ``(p, q, r)`` (rad/s), plus Gaussian sensor
noise of ``sensor.position_sigma``, ``attitude_sigma`` and ``body_rate_sigma`` (drawn from the
environment's ``np_random``). ``info["state"]`` holds the noise-free 12-state.

Reward: ``−‖η1 − η1d‖₂ − control_cost·‖a‖²`` after the step.

Termination (SPEC 6.3, limits from ``[limits]``): non-finite state, ``|θ| ≥ limits.theta_deg``,
position error ``> limits.position_error``, a commanded rotor force ``> limits.rotor_force``,
or an observation outside its box (velocity error ``> max_velocity_error``, body rate
``> max_body_rate``); ``info["status"]`` is then ``"diverged"`` with ``info["diverged_reason"]``.
Truncation after ``duration`` seconds (default ``sim.duration``).

Reset: ``initial.*`` of the config plus uniform offsets in ``±initial_position_range`` (m) and
``±initial_attitude_range`` (rad) drawn from ``np_random``, so ``reset(seed=s)`` is reproducible;
``options={"state": x12}`` starts from a given state instead. The random-signal seed of the
episode (disturbance, Gaussian parameter processes) is drawn from ``np_random`` as well.

Gymnasium >= 1.0 no longer loads the ``gymnasium.envs`` entry point by itself: import this module
(``import iicontrol.interop.gym_env``) or use ``gymnasium.make("iicontrol.interop.gym_env:
iicontrol/QuadrotorTrack-v0")``; older Gymnasium versions call :func:`register_envs` through the
entry point declared in ``pyproject.toml``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numba import njit

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as exc:  # pragma: no cover - exercised only without the optional dependency
    raise ImportError("iicontrol.interop.gym_env needs Gymnasium: pip install 'iicontrol[gym]'") from exc

from ..quadrotor import layout as L
from ..errors import ConfigError
from ..quadrotor.attitude_ii import ii_torque
from ..quadrotor.closed_loop import disturbance, reference_at, true_parameters
from ..quadrotor.differentiator import differentiator_acceleration
from ..quadrotor.model import (
    I_CD,
    I_G,
    I_IR,
    I_IX,
    I_IY,
    I_IZ,
    I_K,
    I_KR,
    I_KT,
    I_L,
    I_M,
    euler_rates,
    mixer,
    mixer_inverse,
    net_rotor_speed,
    rotational_drift,
    thrust_axis,
    translational_acceleration,
)
from . import ENV_ID
from .control import as_config, uncertainty_knots

__all__ = ["ENV_ID", "QuadrotorTrackEnv", "register_envs"]

MODE_TORQUE, MODE_ATTITUDE = 0, 1
_MODES = {"torque": MODE_TORQUE, "attitude": MODE_ATTITUDE}
_YAW = {"rate": True, "angle": False}
#: Joint state of the environment: plant (12), differentiator X1, X2 (6), yaw command ψd (1).
N_STATE = 19
#: Divergence reasons (codes 1-4 as :data:`iicontrol.quadrotor.layout.STATUS_REASONS`, SPEC 6.3).
REASONS = {
    0: None,
    1: L.STATUS_REASONS[1],
    2: L.STATUS_REASONS[2],
    3: L.STATUS_REASONS[3],
    4: L.STATUS_REASONS[4],
    6: "state bound exceeded (velocity error or body rate outside the observation box)",
}
_NOM = L.P_plant_nom


# --------------------------------------------------------------------------- compiled step
@njit(cache=True)
def plant_rhs(x, f1, f2, f3, f4, ptrue, sign, d, dx):
    """12-state Euler form of SPEC 3.1 driven by applied (clipped) rotor forces; writes ``dx[0:12]``.

    Args:
        x: State ``(x, y, z, vx, vy, vz, φ, θ, ψ, p, q, r)``, shape (>= 12,).
        f1: Applied force of rotor 1, N (>= 0).
        f2: Applied force of rotor 2, N (>= 0).
        f3: Applied force of rotor 3, N (>= 0).
        f4: Applied force of rotor 4, N (>= 0).
        ptrue: True plant parameters in ``PLANT_PARAM_NAMES`` order, shape (N_PLANT,).
        sign: Ω sign convention, +1 thesis, −1 physical.
        d: Angular-acceleration disturbance of (5.45), rad/s², 3-tuple.
        dx: Output, shape (>= 12,).

    """
    tp, tq, tr, thrust = mixer(f1, f2, f3, f4, ptrue[I_L], ptrue[I_CD] / ptrue[I_K])
    omega = net_rotor_speed(f1, f2, f3, f4, ptrue[I_K], sign)
    ax, ay, az = thrust_axis(x[6], x[7], x[8])
    m, g, k_t = ptrue[I_M], ptrue[I_G], ptrue[I_KT]
    acc = translational_acceleration(x[3], x[4], x[5], ax, ay, az, thrust, m, g, k_t)
    rates = euler_rates(x[6], x[7], x[9], x[10], x[11])
    fx, fy, fz = rotational_drift(
        x[9], x[10], x[11], omega, ptrue[I_IX], ptrue[I_IY], ptrue[I_IZ], ptrue[I_IR], ptrue[I_KR]
    )
    for a in range(3):
        dx[a] = x[3 + a]
        dx[3 + a] = acc[a]
        dx[6 + a] = rates[a]
    dx[9] = fx + tp / ptrue[I_IX] + d[0]
    dx[10] = fy + tq / ptrue[I_IY] + d[1]
    dx[11] = fz + tr / ptrue[I_IZ] + d[2]


@njit(cache=True)
def env_stage(t, t_held, s, cmd, mode, yaw_rate, prm, opt, knots, ptrue, ds, forces):
    """Joint derivative of the environment state at one Runge-Kutta stage.

    Torque mode applies ``cmd = (u_T, τ)``. Attitude mode computes τ with the ``ii`` law of
    SPEC 3.5A (:func:`~iicontrol.quadrotor.attitude_ii.ii_torque`) for ``η2d = (cmd0, cmd1, ψd)``
    behind the tracking differentiator (5.31), adds the gyroscopic term ``I_R (ν2 × e3) Ω`` with Ω
    found by the fixed-point iteration of SPEC 6.2 (as ``closed_loop_rhs`` does), and applies
    ``u_T = cmd3``. The commanded rotor forces are written to ``forces``.
    """
    true_parameters(t, prm, opt, knots, ptrue)
    l_n = prm[_NOM + I_L]
    dy_n = prm[_NOM + I_CD] / prm[_NOM + I_K]
    sign = prm[L.P_omega_sign]
    if mode == MODE_TORQUE:
        thrust = cmd[0]
        tau = (cmd[1], cmd[2], cmd[3])
        for i in range(12, N_STATE):
            ds[i] = 0.0
    else:
        eta = (s[6], s[7], s[8])
        nu = (s[9], s[10], s[11])
        psi_d = s[18] if yaw_rate else cmd[2]
        eta_d = (cmd[0], cmd[1], psi_d)
        X1 = (s[12], s[13], s[14])
        X2 = (s[15], s[16], s[17])
        X2dot = differentiator_acceleration(prm, X1, X2, eta_d)
        tau0, _z = ii_torque(prm, eta, nu, eta_d, X2, X2dot)
        thrust = cmd[3]
        ir_n = prm[_NOM + I_IR]
        gq = ir_n * nu[1]
        gp = -ir_n * nu[0]
        omega_c = 0.0
        tol = prm[L.P_omega_tolerance]
        for _ in range(int(prm[L.P_omega_iterations])):
            fc = mixer_inverse(tau0[0] + gq * omega_c, tau0[1] + gp * omega_c, tau0[2], thrust, l_n, dy_n)
            omega_new = net_rotor_speed(fc[0], fc[1], fc[2], fc[3], prm[_NOM + I_K], sign)
            done = abs(omega_new - omega_c) < tol
            omega_c = omega_new
            if done:
                break
        tau = (tau0[0] + gq * omega_c, tau0[1] + gp * omega_c, tau0[2])
        for a in range(3):
            ds[12 + a] = X2[a]
            ds[15 + a] = X2dot[a]
        ds[18] = cmd[2] if yaw_rate else 0.0
    f = mixer_inverse(tau[0], tau[1], tau[2], thrust, l_n, dy_n)
    for i in range(4):
        forces[i] = f[i]
    d = disturbance(t_held, prm, opt)
    plant_rhs(s, max(f[0], 0.0), max(f[1], 0.0), max(f[2], 0.0), max(f[3], 0.0), ptrue, sign, d, ds)


@njit(cache=True)
def _check(t, s, forces, prm, opt, knots, table, half_dt, bounds):
    """Exit code after a step (SPEC 6.3 and the observation box); 0 when the run goes on."""
    for i in range(N_STATE):
        if not math.isfinite(s[i]):
            return 1
    if abs(s[7]) >= prm[L.P_limit_theta]:
        return 2
    pos_d, vel_d, _acc, _psi = reference_at(t, prm, opt, table, half_dt)
    e2 = 0.0
    for a in range(3):
        e2 += (s[a] - pos_d[a]) ** 2
    if math.sqrt(e2) > prm[L.P_limit_pos_err]:
        return 3
    for i in range(4):
        if forces[i] > prm[L.P_limit_rotor_force]:
            return 4
    for a in range(3):
        if abs(s[3 + a] - vel_d[a]) > bounds[0] or abs(s[9 + a]) > bounds[1]:
            return 6
    return 0


@njit(cache=True)
def env_advance(
    t0, s, cmd, mode, yaw_rate, prm, opt, knots, table, half_dt, dt, n, A, bw, cc, bounds, forces
):
    """Advance the joint state ``s`` in place by up to ``n`` fixed steps of ``dt`` with the action held.

    Returns:
        ``(steps taken, exit code)``; the code is 0, or a key of :data:`REASONS` (the state is
        kept at the step where the run diverged).

    """
    ns = bw.shape[0]
    k = np.zeros((ns, N_STATE))
    xs = np.zeros(N_STATE)
    ptrue = np.zeros(L.N_PLANT)
    scratch = np.zeros(4)
    for step in range(n):
        t = t0 + step * dt
        env_stage(t, t, s, cmd, mode, yaw_rate, prm, opt, knots, ptrue, k[0], forces)
        for st in range(1, ns):
            for i in range(N_STATE):
                acc = 0.0
                for j in range(st):
                    acc += A[st, j] * k[j, i]
                xs[i] = s[i] + dt * acc
            t_st = t + cc[st] * dt
            t_held = t + cc[st] * dt * (1.0 - 1e-6)  # left limit for held signals, as the engine
            env_stage(t_st, t_held, xs, cmd, mode, yaw_rate, prm, opt, knots, ptrue, k[st], scratch)
        for i in range(N_STATE):
            acc = 0.0
            for j in range(ns):
                acc += bw[j] * k[j, i]
            s[i] += dt * acc
        code = _check(t + dt, s, forces, prm, opt, knots, table, half_dt, bounds)
        if code != 0:
            return step + 1, code
    return n, 0


# --------------------------------------------------------------------------- environment
def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _positive(value: float, field: str) -> float:
    value = float(value)
    if not (value > 0 and math.isfinite(value)):
        raise ConfigError(f"{field}: must be > 0 and finite, got {value!r}")
    return value


def _nonnegative(value: float, field: str) -> float:
    value = float(value)
    if not (value >= 0 and math.isfinite(value)):
        raise ConfigError(f"{field}: must be >= 0 and finite, got {value!r}")
    return value


class QuadrotorTrackEnv(gymnasium.Env):
    """Reference tracking with the quadrotor of SPEC 3.1 (see the module docstring for the spaces).

    Args:
        config: :class:`~iicontrol.quadrotor.config.QuadrotorConfig` or a mapping (validated like a
            scenario file); default: built from ``scenario``/``variant``/``overrides``
            (``iicontrol.api.make_config``), i.e. the SPEC defaults (helix) when none is given.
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
        render_mode: Only ``None`` (no rendering).

    """

    metadata: dict[str, Any] = {"render_modes": [], "render_fps": 100}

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
        render_mode: str | None = None,
    ) -> None:
        from ..quadrotor.simulate import build_element
        from ..sim.tableau import get_tableau

        if config is None:
            config = self._make_config(scenario, variant, overrides)
        else:
            config = as_config(config)
        if mode not in _MODES:
            raise ConfigError(f"mode: unknown mode {mode!r}; allowed: {', '.join(_MODES)}")
        if yaw not in _YAW:
            raise ConfigError(f"yaw: unknown value {yaw!r}; allowed: {', '.join(_YAW)}")
        if render_mode is not None:
            raise ConfigError(f"render_mode: unsupported {render_mode!r}; allowed: None")
        if isinstance(frame_skip, bool) or not isinstance(frame_skip, (int, np.integer)) or frame_skip < 1:
            raise ConfigError(f"frame_skip: must be an integer >= 1, got {frame_skip!r}")
        torque = np.asarray(max_torque, dtype=np.float64)
        if torque.shape != (3,) or not np.all(np.isfinite(torque)) or np.any(torque <= 0):
            raise ConfigError(f"max_torque: must be 3 numbers > 0 (N·m), got {max_torque!r}")
        self.config = config
        self.mode = mode
        self.yaw = yaw
        self.frame_skip = int(frame_skip)
        self.render_mode = render_mode
        self.dt = float(config.sim.dt)
        period = self.frame_skip * self.dt
        self.metadata = {**self.metadata, "render_fps": round(1.0 / period)}  # actions per second
        episode = _positive(config.sim.duration if duration is None else duration, "duration")
        self.n_frames = max(1, int(round(episode / period)))
        self.duration = self.n_frames * period
        self.initial_position_range = _nonnegative(initial_position_range, "initial_position_range")
        self.initial_attitude_range = _nonnegative(initial_attitude_range, "initial_attitude_range")
        tilt = _positive(max_tilt, "max_tilt")
        if tilt >= math.radians(89.0):
            raise ConfigError(f"max_tilt: must be < 89 deg (1.553 rad), got {tilt!r}")
        self.max_tilt = tilt
        self.max_yaw_rate = _positive(max_yaw_rate, "max_yaw_rate")
        self.max_torque = torque
        self.control_cost = _nonnegative(control_cost, "control_cost")
        _x0, prm, opt = build_element(config)
        prm[L.P_duration] = self.duration
        self._prm, self._opt = prm, opt
        self._table = np.zeros((1, 10))
        tab = get_tableau(config.sim.integrator)
        self._tableau = (tab.a, tab.b, tab.c)
        self._weight = float(config.inner.nominal.get("m", config.plant.m)) * float(
            config.inner.nominal.get("g", config.plant.g)
        )
        self._bounds = np.array(
            [_positive(max_velocity_error, "max_velocity_error"), _positive(max_body_rate, "max_body_rate")]
        )
        pos_lim = float(config.limits.position_error)
        theta_lim = math.radians(config.limits.theta_deg)
        vel_lim, rate_lim = self._bounds
        high = np.array([pos_lim] * 3 + [vel_lim] * 3 + [math.pi, theta_lim, math.pi] + [rate_lim] * 3)
        self.observation_space = spaces.Box(-high, high, dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(4,), dtype=np.float32)
        sen = config.sensor
        self._sigma = (sen.position_sigma, sen.attitude_sigma, sen.body_rate_sigma)
        self._state = np.zeros(N_STATE)
        self._knots = np.zeros((L.N_PLANT, 2, 2))
        self._forces = np.zeros(4)
        self._frame = 0
        self._done = True

    @staticmethod
    def _make_config(scenario, variant, overrides):
        from ..api import make_config

        dotted = {k.replace(".", "__"): v for k, v in (overrides or {}).items()}
        return make_config(scenario, variant, **dotted)

    # ------------------------------------------------------------------ helpers
    def command_from_action(self, action) -> np.ndarray:
        """Physical command of an action (clipped to ``[-1, 1]``), shape (4,).

        Returns:
            Torque mode ``(u_T [N], τ_p, τ_q, τ_r [N·m])``; attitude mode
            ``(φd, θd [rad], ψ̇d [rad/s] or ψd [rad], u_T [N])``.

        """
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(4), -1.0, 1.0)
        if self.mode == "torque":
            return np.array([self._weight * (1.0 + a[0]), *(self.max_torque * a[1:])])
        yaw = self.max_yaw_rate * a[2] if self.yaw == "rate" else math.pi * a[2]
        return np.array([self.max_tilt * a[0], self.max_tilt * a[1], yaw, self._weight * (1.0 + a[3])])

    @property
    def t(self) -> float:
        """Simulated time of the current state, s."""
        return self._frame * self.frame_skip * self.dt

    def _reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        pos_d, vel_d, _acc, _psi = reference_at(t, self._prm, self._opt, self._table, 0.5 * self.dt)
        return np.array(pos_d), np.array(vel_d)

    def _observe(self) -> tuple[np.ndarray, float]:
        s = self._state
        pos_d, vel_d = self._reference(self.t)
        e_pos = s[0:3] - pos_d
        err = float(np.linalg.norm(e_pos))
        obs = np.empty(12)
        obs[0:3] = e_pos
        obs[3:6] = s[3:6] - vel_d
        obs[6:9] = (_wrap(s[6]), s[7], _wrap(s[8]))
        obs[9:12] = s[9:12]
        rng = self.np_random
        for start, sigma in zip((0, 6, 9), self._sigma, strict=True):
            if sigma > 0:
                obs[start : start + 3] += sigma * rng.standard_normal(3)
        obs = np.clip(np.nan_to_num(obs), self.observation_space.low, self.observation_space.high)
        return obs, err

    def _info(
        self, err: float, code: int, command: np.ndarray | None, diverged_at: float | None = None
    ) -> dict:
        pos_d, _vel_d = self._reference(self.t)
        return {
            "t": self.t,
            "status": "ok" if code == 0 else "diverged",
            "diverged_reason": REASONS[code],
            "diverged_at": diverged_at,
            "position_error": err,
            "state": self._state[:12].copy(),
            "reference": pos_d,
            "rotor_forces": self._forces.copy(),
            "command": np.zeros(4) if command is None else command.copy(),
        }

    # ------------------------------------------------------------------ gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Start an episode (see the module docstring); returns ``(observation, info)``."""
        super().reset(seed=seed)
        rng = self.np_random
        cfg = self.config.initial
        s = np.zeros(N_STATE)
        state = (options or {}).get("state")
        if state is not None:
            x12 = np.asarray(state, dtype=np.float64)
            if x12.shape != (12,) or not np.all(np.isfinite(x12)):
                raise ConfigError(
                    "options.state: must be 12 finite numbers (x y z vx vy vz phi theta psi p q r)"
                )
            s[:12] = x12
        else:
            s[0:3] = np.asarray(cfg.position) + rng.uniform(-1.0, 1.0, 3) * self.initial_position_range
            s[3:6] = cfg.velocity
            s[6:9] = np.asarray(cfg.attitude) + rng.uniform(-1.0, 1.0, 3) * self.initial_attitude_range
            s[9:12] = cfg.body_rates
        s[12:15] = s[6:9]  # differentiator starts at the current attitude, X2(0) = 0
        s[18] = s[8]  # yaw command starts at the current yaw
        self._state = s
        self._opt[L.OPT_SEED] = int(rng.integers(0, 2**31 - 1))
        self._knots = uncertainty_knots(self._prm, self._opt)
        self._forces = np.full(4, self._weight / 4.0)
        self._frame = 0
        self._done = False
        obs, err = self._observe()
        return obs, self._info(err, 0, None)

    def step(self, action):
        """Hold ``action`` for ``frame_skip`` steps; return ``(obs, reward, terminated, truncated, info)``."""
        if self._done:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(4), -1.0, 1.0)
        command = self.command_from_action(a)
        A, bw, cc = self._tableau
        steps, code = env_advance(
            self.t, self._state, command, _MODES[self.mode], _YAW[self.yaw], self._prm, self._opt,
            self._knots, self._table, 0.5 * self.dt, self.dt, self.frame_skip, A, bw, cc, self._bounds,
            self._forces,
        )  # fmt: skip
        t0 = self.t
        self._frame += 1
        obs, err = self._observe()
        terminated = code != 0
        truncated = (not terminated) and self._frame >= self.n_frames
        self._done = terminated or truncated
        if math.isfinite(err):
            reward = -err - self.control_cost * float(a @ a)
        else:
            reward = -float(self._prm[L.P_limit_pos_err])
        info = self._info(err, code, command, t0 + steps * self.dt if terminated else None)
        return obs, float(reward), bool(terminated), bool(truncated), info


def register_envs() -> None:
    """Register ``iicontrol/QuadrotorTrack-v0`` with Gymnasium (idempotent; the entry-point hook)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="iicontrol.interop.gym_env:QuadrotorTrackEnv")


register_envs()
