"""Settings and batch arrays shared by the single and the vector tracking environment.

:class:`EnvBatch` validates the environment's arguments, builds the compiled closed loop's
parameter vector of the config (with the ``ii`` inner loop for the attitude mode) and holds the
batch arrays of :mod:`~iicontrol.interop.env_kernel`; :meth:`EnvBatch.run` makes the one
compiled call per step or reset. The single environment is a batch of one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numba import get_num_threads

from ..errors import ConfigError
from ..quadrotor.closed_loop import element_knots
from ..quadrotor.layout import P
from ..quadrotor.limits import LL
from ..quadrotor.model import PLANT
from ..quadrotor.params import N_PLANT, PLANT_PARAM_NAMES
from ..quadrotor.uncertainty import UNCERTAINTY_KEYS
from ..quadrotor.wind import KNOT_WIDTH, knot_count
from . import env_kernel as ek
from .control import as_config

MODES = {"torque": ek.MODE_TORQUE, "attitude": ek.MODE_ATTITUDE}
YAW = {"rate": 1, "angle": 0}
#: Largest batch: the ids ``seed + i`` and the arrays stay well within memory and int64.
MAX_ENVS = 1 << 20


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


def make_config(config, scenario: str | None, variant: str | None, overrides: Mapping[str, Any] | None):
    """Return the environment's config: ``config`` validated, or the scenario's (the defaults when none is given)."""
    if config is not None:
        return as_config(config)
    from ..api import make_config as api_make_config

    dotted = {k.replace(".", "__"): v for k, v in (overrides or {}).items()}
    return api_make_config(scenario, variant, **dotted)


def randomize_widths(randomize: Mapping[str, float] | None) -> np.ndarray:
    """Relative half-widths per plant parameter, shape (N_PLANT,), from ``{"m": 0.1, "I_x": 0.2, ...}``."""
    widths = np.zeros(N_PLANT)
    if randomize is None:
        return widths
    if not isinstance(randomize, Mapping):
        raise ConfigError(f"randomize: expected a mapping of plant parameter to relative width, got {randomize!r}")
    for name, width in randomize.items():
        if name not in PLANT_PARAM_NAMES:
            raise ConfigError(f"randomize.{name}: unknown plant parameter; allowed: {', '.join(PLANT_PARAM_NAMES)}")
        w = float(width)
        if not (0.0 <= w < 1.0):
            raise ConfigError(f"randomize.{name}: relative width must be in [0, 1), got {width!r}")
        widths[PLANT_PARAM_NAMES.index(name)] = w
    return widths


class EnvBatch:
    """Validated settings and the batch arrays of ``num_envs`` tracking-environment elements.

    Args:
        config: :class:`~iicontrol.quadrotor.config.QuadrotorConfig` (validated).
        num_envs: Number of elements.
        mode: ``"attitude"`` or ``"torque"``.
        yaw: ``"rate"`` or ``"angle"``.
        frame_skip: Integration steps of ``sim.dt`` per action.
        duration: Episode length, s (``None``: ``sim.duration``).
        initial_position_range: Half-width of the uniform initial position offset, m.
        initial_attitude_range: Half-width of the uniform initial attitude offset, rad.
        max_tilt: Roll/pitch command at ``|a| = 1``, rad (< 89°).
        max_yaw_rate: Yaw-rate command at ``|a| = 1``, rad/s.
        max_torque: ``(τ_p, τ_q, τ_r)`` at ``|a| = 1``, N·m.
        max_velocity_error: Observation bound of ``η̇1 − η̇1d``, m/s.
        max_body_rate: Observation bound of ``(p, q, r)``, rad/s.
        control_cost: Weight of ``‖a‖²`` in the reward.
        randomize: Relative half-width per plant parameter name of the per-episode randomisation.

    """

    def __init__(
        self,
        config,
        num_envs: int,
        *,
        mode: str,
        yaw: str,
        frame_skip: int,
        duration: float | None,
        initial_position_range: float,
        initial_attitude_range: float,
        max_tilt: float,
        max_yaw_rate: float,
        max_torque: Sequence[float],
        max_velocity_error: float,
        max_body_rate: float,
        control_cost: float,
        randomize: Mapping[str, float] | None,
    ) -> None:
        from ..quadrotor.simulate import build_element
        from ..sim.tableau import get_tableau

        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or not 1 <= num_envs <= MAX_ENVS:
            raise ConfigError(f"num_envs: must be an integer in [1, {MAX_ENVS}], got {num_envs!r}")
        if mode not in MODES:
            raise ConfigError(f"mode: unknown mode {mode!r}; allowed: {', '.join(MODES)}")
        if yaw not in YAW:
            raise ConfigError(f"yaw: unknown value {yaw!r}; allowed: {', '.join(YAW)}")
        if isinstance(frame_skip, bool) or not isinstance(frame_skip, (int, np.integer)) or frame_skip < 1:
            raise ConfigError(f"frame_skip: must be an integer >= 1, got {frame_skip!r}")
        torque = np.asarray(max_torque, dtype=np.float64)
        if torque.shape != (3,) or not np.all(np.isfinite(torque)) or np.any(torque <= 0):
            raise ConfigError(f"max_torque: must be 3 numbers > 0 (N·m), got {max_torque!r}")
        tilt = _positive(max_tilt, "max_tilt")
        if tilt >= math.radians(89.0):
            raise ConfigError(f"max_tilt: must be < 89 deg (1.553 rad), got {tilt!r}")
        self.config = config
        self.num_envs = int(num_envs)
        self.mode, self.yaw = mode, yaw
        self.frame_skip = int(frame_skip)
        self.dt = float(config.sim.dt)
        self.period = self.frame_skip * self.dt
        episode = _positive(config.sim.duration if duration is None else duration, "duration")
        self.n_frames = max(1, int(round(episode / self.period)))
        self.duration = self.n_frames * self.period
        self.initial_position_range = _nonnegative(initial_position_range, "initial_position_range")
        self.initial_attitude_range = _nonnegative(initial_attitude_range, "initial_attitude_range")
        self.max_tilt = tilt
        self.max_yaw_rate = _positive(max_yaw_rate, "max_yaw_rate")
        self.max_torque = torque
        self.control_cost = _nonnegative(control_cost, "control_cost")
        self.randomize = randomize_widths(randomize)
        vel_lim = _positive(max_velocity_error, "max_velocity_error")
        rate_lim = _positive(max_body_rate, "max_body_rate")
        # the attitude mode's inner loop is ``ii`` whatever ``inner.controller`` says: its gains fill the view
        _x0, prm, opt = build_element(
            config.model_copy(update={"inner": config.inner.model_copy(update={"controller": "ii"})})
        )
        prm[P.run + LL.duration] = self.duration
        self.prm, self.opt0 = prm, opt
        self.plant_base = prm[P.plant : P.plant + PLANT.n_params].copy()
        self.table = np.zeros((1, 10))
        tab = get_tableau(config.sim.integrator)
        self.A, self.bw, self.cc = tab.a, tab.b, tab.c
        self.weight = float(config.inner.nominal.get("m", config.plant.m)) * float(
            config.inner.nominal.get("g", config.plant.g)
        )
        pos_lim = float(config.limits.position_error)
        theta_lim = math.radians(config.limits.theta_deg)
        self.obs_high = np.array([pos_lim] * 3 + [vel_lim] * 3 + [math.pi, theta_lim, math.pi] + [rate_lim] * 3)
        ini, sen = config.initial, config.sensor
        initial = np.concatenate([ini.position, ini.velocity, ini.attitude, ini.body_rates]).astype(np.float64)
        cfg = np.zeros(ek.C_SIZE)
        EC = ek.EC
        cfg[EC.dt] = self.dt
        cfg[EC.weight] = self.weight
        cfg[EC.max_tilt] = self.max_tilt
        cfg[EC.max_yaw_rate] = self.max_yaw_rate
        cfg[EC.max_torque : EC.max_torque + 3] = torque
        cfg[EC.control_cost] = self.control_cost
        cfg[EC.max_velocity_error] = vel_lim
        cfg[EC.max_body_rate] = rate_lim
        cfg[EC.position_range] = self.initial_position_range
        cfg[EC.attitude_range] = self.initial_attitude_range
        cfg[EC.initial : EC.initial + 12] = initial
        cfg[EC.sigma : EC.sigma + 3] = (sen.position_sigma, sen.attitude_sigma, sen.body_rate_sigma)
        cfg[EC.obs_high : EC.obs_high + 12] = self.obs_high
        cfg[EC.randomize : EC.randomize + N_PLANT] = self.randomize
        self.cfg = cfg
        icfg = np.zeros(ek.O_SIZE, dtype=np.int64)
        icfg[ek.EO.mode], icfg[ek.EO.yaw_rate] = MODES[mode], YAW[yaw]
        icfg[ek.EO.frame_skip], icfg[ek.EO.n_frames] = self.frame_skip, self.n_frames
        self.icfg = icfg
        self.ukeys = UNCERTAINTY_KEYS.astype(np.int64)
        n = self.num_envs
        n_knots = element_knots(prm, opt).shape[1]
        self.F = np.zeros((n, ek.F_SIZE))
        self.I = np.zeros((n, ek.I_SIZE), dtype=np.int64)
        self.I[:, ek.EI.done] = 1
        self.KNOTS = np.zeros((n, N_PLANT, n_knots, 2))
        wind = config.wind
        n_wind = knot_count(self.duration, wind.sample_interval) if wind.kind == "dryden" else 1
        self.WKNOTS = np.zeros((n, n_wind, KNOT_WIDTH))  # the episode's wind-filter knots
        self.actions = np.zeros((n, 4))
        self.x12 = np.zeros((n, 12))
        chunks = (n + ek.CHUNK - 1) // ek.CHUNK
        self.K = np.zeros((chunks, len(self.bw), ek.N_STATE))
        self.XS = np.zeros((chunks, ek.N_STATE))
        self.SCR = np.zeros((chunks, 9 + N_PLANT))

    def run(self, phase: int, actions: np.ndarray | None = None, *, parallel: bool = True) -> None:
        """One compiled call over the batch (:func:`~iicontrol.interop.env_kernel.env_batch`)."""
        if actions is not None:
            self.actions[...] = actions  # any real dtype, broadcast to (num_envs, 4), converted to float64
        serial = not parallel or self.num_envs <= ek.CHUNK or get_num_threads() == 1
        kernel = ek.env_batch_serial if serial else ek.env_batch
        kernel(
            phase, self.actions, self.x12, self.F, self.I, self.KNOTS, self.WKNOTS, self.prm, self.plant_base,
            self.opt0, self.ukeys, self.cfg, self.icfg, self.table, self.A, self.bw, self.cc, self.K, self.XS, self.SCR,
        )  # fmt: skip

    # ------------------------------------------------------------------ views
    @property
    def observations(self) -> np.ndarray:
        """Observations after the last call, a view of shape (num_envs, 12)."""
        return self.F[:, ek.EF.obs : ek.EF.obs + 12]

    def plant_parameters(self) -> np.ndarray:
        """Return the true plant parameters of each element's episode before time variation, shape (num_envs, N_PLANT).

        Columns in :data:`~iicontrol.quadrotor.params.PLANT_PARAM_NAMES` order; they differ from
        the config's only under ``randomize``.
        """
        return self.F[:, ek.EF.plant : ek.EF.plant + N_PLANT].copy()

    def plant_state(self, i: int) -> np.ndarray:
        """Noise-free 12-state ``x y z vx vy vz φ θ ψ p q r`` of element ``i``, shape (12,)."""
        return self.F[i, ek.EF.state + ek.PLANT12]
