"""Gymnasium environment ``iicontrol/QuadrotorTrack-v0``: track a scenario's reference with the quadrotor.

The plant is the engine's (docs/model.md, Quadrotor plant: (4.10), (4.14), corrected J2 of (4.5),
mixer (4.15) with ``d_y = c_d/k``) in its Euler form, with the true, possibly time-varying
parameters of the config's ``[uncertainty.<param>]`` tables, the disturbance d(t) of
``[disturbance]`` (5.45) and the wind of ``[wind]`` (docs/model.md, Wind). The agent's action
replaces the outer loop (and, in torque mode, the inner loop too); every other stage is the
compiled engine's own: the signals of :mod:`~iicontrol.quadrotor.uncertainty` and
:mod:`~iicontrol.quadrotor.wind`, the tracking differentiator (5.31), the ``ii`` inner loop,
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
environment's ``np_random``). ``info["state"]`` holds the noise-free 12-state.

Reward: ``−‖η1 − η1d‖₂ − control_cost·‖a‖²`` after the step.

Termination (docs/model.md, Exit status; limits from ``[limits]``): non-finite state,
``|θ| ≥ limits.theta_deg``, position error ``> limits.position_error``, a commanded rotor force
``> limits.rotor_force``, or an observation outside its box (velocity error
``> max_velocity_error``, body rate ``> max_body_rate``:
:attr:`~iicontrol.sim.status.ExitStatus.STATE_BOUND`); ``info["status"]`` is then ``"diverged"``
with ``info["diverged_reason"]``. Truncation after ``duration`` seconds (default ``sim.duration``).

Reset: ``initial.*`` of the config plus uniform offsets in ``±initial_position_range`` (m) and
``±initial_attitude_range`` (rad) drawn from ``np_random``, so ``reset(seed=s)`` is reproducible;
``options={"state": x12}`` starts from a given state instead. The random-signal seed of the
episode (disturbance, Gaussian parameter processes, turbulence) is drawn from ``np_random`` as well.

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

from ..errors import ConfigError
from ..quadrotor.actuation import apply_command, omega_fixed_point, rotor_command
from ..quadrotor.closed_loop import LoopInputs, LoopWork, element_knots, element_wind_knots
from ..quadrotor.controllers import ii
from ..quadrotor.controllers.registry import controller_row
from ..quadrotor.differentiator import DIFFERENTIATOR, differentiator_acceleration
from ..quadrotor.layout import O, P
from ..quadrotor.limits import LL, exit_status
from ..quadrotor.model import LP as PLANT_P
from ..quadrotor.model import PLANT, X, euler_trig, plant_rates, thrust_axis_trig
from ..quadrotor.params import N_PLANT
from ..quadrotor.references import reference_at
from ..quadrotor.uncertainty import disturbance, true_parameters
from ..quadrotor.wind import wind_velocity
from ..sim.blocks import index
from ..sim.rk import combine, stage_state
from ..sim.status import ExitStatus
from . import ENV_ID
from .control import as_config

__all__ = ["ENV_ID", "QuadrotorTrackEnv", "register_envs"]

MODE_TORQUE, MODE_ATTITUDE = 0, 1
_MODES = {"torque": MODE_TORQUE, "attitude": MODE_ATTITUDE}
_YAW = {"rate": True, "angle": False}
#: Joint state of the environment: the plant block (Euler model), the differentiator X1, X2 (5.31), ψd.
E = index("EnvState", (("plant", PLANT.n_states), ("td", DIFFERENTIATOR.n_states), ("psi_d", 1)))
N_STATE = E.psi_d + 1
#: Plant-block indices of the 12-state form ``x y z vx vy vz φ θ ψ p q r`` (observation and ``info["state"]``).
PLANT12 = np.array([X.x, X.y, X.z, X.vx, X.vy, X.vz, X.att0, X.att1, X.att2, X.p, X.q, X.r]) + E.plant
#: The attitude mode's inner loop cancels the gyroscopic torque (its registry row).
_II_GYRO = 1.0 if controller_row("ii").gyroscopic else 0.0


# --------------------------------------------------------------------------- compiled step
@njit(cache=True, error_model="numpy", _nrt=False)
def env_rates(t, t_held, s, cmd, mode, yaw_rate, inp, work, ds, forces):
    """Joint derivative of the environment state at one Runge-Kutta stage; writes ``ds`` (N_STATE,).

    Torque mode applies ``cmd = (u_T, τ)``. Attitude mode runs the ``ii`` inner loop for
    ``η2d = (cmd0, cmd1, ψd)`` behind the tracking differentiator (5.31), with the gyroscopic
    term and Ω from the engine's fixed point, and applies ``u_T = cmd3``. The commanded rotor
    forces (before clipping) are written to ``forces`` (4,).

    Args:
        t: Stage time, s.
        t_held: Left-limit time within the step for held signals, s.
        s: Environment state, shape (N_STATE,) (offsets :data:`E`).
        cmd: Physical command of the action, shape (4,).
        mode: ``MODE_TORQUE`` or ``MODE_ATTITUDE``.
        yaw_rate: Attitude mode: ``cmd2`` is ψ̇d (else ψd).
        inp: :class:`~iicontrol.quadrotor.closed_loop.LoopInputs` of the episode.
        work: :class:`~iicontrol.quadrotor.closed_loop.LoopWork` (hold never active).
        ds: Output derivative, shape (N_STATE,).
        forces: Output commanded rotor forces, N, shape (4,).

    """
    prm, opt = inp.prm, inp.opt
    nom = prm[P.nominal :]
    sign = prm[P.plant + PLANT_P.omega_sign]
    true_parameters(t, prm[P.plant :], prm[P.uncertainty :], opt[O.uncertainty_kind :], inp.knots, work.ptrue)
    d = disturbance(t_held, prm[P.disturbance :], opt[O.disturbance], opt[O.seed])
    wind = wind_velocity(t, prm[P.wind :], opt[O.wind], inp.wind)
    xp = s[E.plant :]
    eta = (xp[X.att0], xp[X.att1], xp[X.att2])
    trig = euler_trig(eta[0], eta[1], eta[2])
    if mode == MODE_TORQUE:
        thrust = cmd[0]
        tau = (cmd[1], cmd[2], cmd[3])
        f_cmd = rotor_command(nom, thrust, tau)
        for i in range(E.td, N_STATE):
            ds[i] = 0.0
    else:
        nu = (xp[X.p], xp[X.q], xp[X.r])
        eta_d = (cmd[0], cmd[1], s[E.psi_d] if yaw_rate else cmd[2])
        X1 = (s[E.td], s[E.td + 1], s[E.td + 2])
        X2 = (s[E.td + 3], s[E.td + 4], s[E.td + 5])
        X2dot = differentiator_acceleration(prm[P.differentiator :], X1, X2, eta_d)
        tau0, _z = ii.torque_trig(prm[P.controller :], nom, trig, eta, nu, eta_d, X2, X2dot)
        thrust = cmd[3]
        tau, f_cmd, _omega_c = omega_fixed_point(prm[P.actuation :], nom, sign, thrust, tau0, _II_GYRO, nu)
        for a in range(3):
            ds[E.td + a] = X2[a]
            ds[E.td + 3 + a] = X2dot[a]
        ds[E.psi_d] = cmd[2] if yaw_rate else 0.0
    for i in range(4):
        forces[i] = f_cmd[i]
    f = apply_command(nom, work.hold, thrust, tau, f_cmd, False)[3]
    plant_rates(
        xp, trig, thrust_axis_trig(trig), f[0], f[1], f[2], f[3], work.ptrue, sign, d, wind, False, False,
        ds[E.plant :],
    )


@njit(cache=True, error_model="numpy", _nrt=False)
def step_status(t, s, forces, inp, bounds):
    """Exit status code after a step: the engine's rules, then the observation box (``STATE_BOUND``).

    The agent commands the attitude, so the engine's ``U'3 <= 0`` rule of the outer loop does not
    apply. Returns the :class:`~iicontrol.sim.status.ExitStatus` value as an int (an enum member
    returned to Python would be rebuilt on every call).
    """
    prm, opt = inp.prm, inp.opt
    bad = False
    for i in range(N_STATE):
        bad |= not math.isfinite(s[i])
    pos_d, vel_d, _acc, _psi = reference_at(t, prm[P.reference :], opt[O.reference], inp.table, inp.half_dt)
    e2 = 0.0
    for a in range(3):
        e2 += (s[E.plant + X.x + a] - pos_d[a]) ** 2
    over = False
    for i in range(4):
        over |= forces[i] > prm[P.run + LL.limit_rotor_force]
    code = exit_status(bad, over, s[E.plant + X.att1], math.sqrt(e2), 1.0, prm[P.run :])
    if code != ExitStatus.OK:
        return code.value
    for a in range(3):
        if abs(s[E.plant + X.vx + a] - vel_d[a]) > bounds[0] or abs(s[E.plant + X.p + a]) > bounds[1]:
            return ExitStatus.STATE_BOUND.value
    return ExitStatus.OK.value


@njit(cache=True, error_model="numpy", _nrt=False)
def env_advance(
    t0, s, cmd, mode, yaw_rate, prm, opt, knots, wind, table, half_dt, dt, n, A, bw, cc, bounds, forces, k, xs, scratch
):  # fmt: skip
    """Advance the state ``s`` in place by up to ``n`` fixed steps of ``dt`` with the action held.

    The arguments are arrays rather than the loop's NamedTuples, which are built here: a
    dispatch from Python types arrays fast and tuples slowly.

    Args:
        t0: Time of ``s``, s.
        s: Environment state, shape (N_STATE,), advanced in place.
        cmd: Physical command, shape (4,).
        mode: ``MODE_TORQUE`` or ``MODE_ATTITUDE``.
        yaw_rate: Attitude mode: ``cmd2`` is ψ̇d (else ψd).
        prm: Parameter vector (layout :data:`~iicontrol.quadrotor.layout.P`).
        opt: Integer options (layout :data:`~iicontrol.quadrotor.layout.O`).
        knots: The episode's Gaussian-process knots, shape (N_PLANT, n, 2).
        wind: The episode's wind-filter knots (:func:`~iicontrol.quadrotor.wind.wind_knots`), shape (n, 8).
        table: Reference table (unused by the built-in references), shape (m, 10).
        half_dt: Half the step, s.
        dt: Step, s.
        n: Number of steps.
        A: Butcher matrix, shape (stages, stages).
        bw: Butcher weights, shape (stages,).
        cc: Butcher nodes, shape (stages,).
        bounds: Observation box ``(max velocity error m/s, max body rate rad/s)``.
        forces: Output commanded rotor forces at the last step's first stage, N, shape (4,).
        k: Stage-derivative scratch, shape (stages, N_STATE).
        xs: Stage-state scratch, shape (N_STATE,).
        scratch: Scratch, shape (9 + N_PLANT,): stage rotor forces, held command, true parameters.

    Returns:
        ``(steps taken, exit status code)``; the state is kept at the step where the run diverged.

    """
    inp = LoopInputs(prm, opt, knots, table, half_dt, wind)
    work = LoopWork(scratch[4:9], scratch[9:])  # the hold is never active: the agent's command is the control
    stage_forces = scratch[0:4]
    ns = bw.shape[0]
    for step in range(n):
        t = t0 + step * dt
        env_rates(t, t, s, cmd, mode, yaw_rate, inp, work, k[0], forces)
        for st in range(1, ns):
            stage_state(s, k, A, st, dt, N_STATE, xs)
            t_held = t + cc[st] * dt * (1.0 - 1e-6)  # left limit for held signals, as the engine
            env_rates(t + cc[st] * dt, t_held, xs, cmd, mode, yaw_rate, inp, work, k[st], stage_forces)
        combine(s, k, bw, dt, N_STATE, xs)
        code = step_status(t + dt, s, forces, inp, bounds)
        if code != ExitStatus.OK:
            return step + 1, code
    return n, ExitStatus.OK.value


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
        # the attitude mode's inner loop is ``ii`` whatever ``inner.controller`` says: its gains fill the view
        _x0, prm, opt = build_element(
            config.model_copy(update={"inner": config.inner.model_copy(update={"controller": "ii"})})
        )
        prm[P.run + LL.duration] = self.duration
        self._prm, self._opt = prm, opt
        self._table = np.zeros((1, 10))
        self._reference_params = prm[P.reference :]
        tab = get_tableau(config.sim.integrator)
        self._tableau = (tab.a, tab.b, tab.c)
        self._scratch = (np.zeros((tab.stages, N_STATE)), np.zeros(N_STATE), np.zeros(9 + N_PLANT))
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
        self._knots = np.zeros((N_PLANT, 2, 2))
        self._wind = np.zeros((1, 8))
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
        pos_d, vel_d, _acc, _psi = reference_at(
            t, self._reference_params, self._opt[O.reference], self._table, 0.5 * self.dt
        )
        return np.array(pos_d), np.array(vel_d)

    def _observe(self) -> tuple[np.ndarray, float, np.ndarray]:
        """Observation, position error (m) and reference position (m) at the current state."""
        xp = self._state[E.plant :]
        pos_d, vel_d = self._reference(self.t)
        e_pos = xp[X.x : X.x + 3] - pos_d
        err = float(np.linalg.norm(e_pos))
        obs = np.empty(12)
        obs[0:3] = e_pos
        obs[3:6] = xp[X.vx : X.vx + 3] - vel_d
        obs[6:9] = (_wrap(xp[X.att0]), xp[X.att1], _wrap(xp[X.att2]))
        obs[9:12] = xp[X.p : X.p + 3]
        rng = self.np_random
        for start, sigma in zip((0, 6, 9), self._sigma, strict=True):
            if sigma > 0:
                obs[start : start + 3] += sigma * rng.standard_normal(3)
        obs = np.clip(np.nan_to_num(obs), self.observation_space.low, self.observation_space.high)
        return obs, err, pos_d

    def _info(
        self, err: float, pos_d: np.ndarray, code: int, command: np.ndarray | None, diverged_at: float | None = None
    ) -> dict:
        return {
            "t": self.t,
            "status": "ok" if code == ExitStatus.OK else "diverged",
            "diverged_reason": ExitStatus(code).message,
            "diverged_at": diverged_at,
            "position_error": err,
            "state": self._state[PLANT12],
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
        x12 = np.zeros(12)
        state = (options or {}).get("state")
        if state is not None:
            x12 = np.asarray(state, dtype=np.float64)
            if x12.shape != (12,) or not np.all(np.isfinite(x12)):
                raise ConfigError("options.state: must be 12 finite numbers (x y z vx vy vz phi theta psi p q r)")
        else:
            x12[0:3] = np.asarray(cfg.position) + rng.uniform(-1.0, 1.0, 3) * self.initial_position_range
            x12[3:6] = cfg.velocity
            x12[6:9] = np.asarray(cfg.attitude) + rng.uniform(-1.0, 1.0, 3) * self.initial_attitude_range
            x12[9:12] = cfg.body_rates
        s = np.zeros(N_STATE)
        s[PLANT12] = x12
        s[E.td : E.td + 3] = x12[6:9]  # differentiator starts at the current attitude, X2(0) = 0
        s[E.psi_d] = x12[8]  # yaw command starts at the current yaw
        self._state = s
        self._opt[O.seed] = int(rng.integers(0, 2**31 - 1))
        self._knots = element_knots(self._prm, self._opt)  # the episode's Gaussian-process knots
        self._wind = element_wind_knots(self._prm, self._opt)  # and wind-filter knots
        self._forces = np.full(4, self._weight / 4.0)
        self._frame = 0
        self._done = False
        obs, err, pos_d = self._observe()
        return obs, self._info(err, pos_d, ExitStatus.OK, None)

    def step(self, action):
        """Hold ``action`` for ``frame_skip`` steps; return ``(obs, reward, terminated, truncated, info)``."""
        if self._done:
            raise RuntimeError("step() called on a finished episode; call reset() first")
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(4), -1.0, 1.0)
        command = self.command_from_action(a)
        A, bw, cc = self._tableau
        steps, code = env_advance(
            self.t, self._state, command, _MODES[self.mode], _YAW[self.yaw], self._prm, self._opt, self._knots,
            self._wind, self._table, 0.5 * self.dt, self.dt, self.frame_skip, A, bw, cc, self._bounds, self._forces,
            *self._scratch,
        )  # fmt: skip
        t0 = self.t
        self._frame += 1
        obs, err, pos_d = self._observe()
        terminated = code != ExitStatus.OK
        truncated = (not terminated) and self._frame >= self.n_frames
        self._done = terminated or truncated
        if math.isfinite(err):
            reward = -err - self.control_cost * float(a @ a)
        else:
            reward = -float(self._prm[P.run + LL.limit_position_error])
        info = self._info(err, pos_d, code, command, t0 + steps * self.dt if terminated else None)
        return obs, float(reward), bool(terminated), bool(truncated), info


def register_envs() -> None:
    """Register ``iicontrol/QuadrotorTrack-v0`` with Gymnasium (idempotent; the entry-point hook)."""
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="iicontrol.interop.gym_env:QuadrotorTrackEnv")


register_envs()
