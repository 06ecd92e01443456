"""Build compiled inputs from validated configurations, run the kernel, and name the outputs.

``simulate(configs)`` runs a list of :class:`~iicontrol.quadrotor.config.QuadrotorConfig`
as one batch (one code path for B >= 1) and returns one
:class:`~iicontrol.sim.result.Result` per element. Elements of a batch must share
``sim.duration``, ``sim.dt``, ``sim.integrator``, ``sim.control`` and
``sim.save_every``; everything else may differ.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from . import layout as L
from ..errors import ConfigError
from .config import QuadrotorConfig
from ..sim.signals import signal_key
from ..sim.result import Result
from ..sim.tableau import get_tableau
from .model import quaternion_from_euler
from .observers import luenberger_gains
from .params import PLANT_PARAM_NAMES

UNCERTAINTY_KEYS = np.array([signal_key(f"uncertainty.{n}") for n in PLANT_PARAM_NAMES], dtype=np.int64)
_EMPTY_TABLE = np.zeros((1, 10))
#: Largest time-series buffer one batch may allocate, bytes.
MAX_TIMESERIES_BYTES = 4 * 2**30


def build_element(cfg: QuadrotorConfig) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(x0, prm, opt)`` for one configuration (layout of :mod:`iicontrol.quadrotor.layout`)."""
    prm = np.zeros(L.PARAM_SIZE)
    opt = np.zeros(L.OPT_SIZE, dtype=np.int64)
    S = L.PARAM_SLICES
    true = cfg.plant.params()
    prm[S["plant_true"]] = true.to_array()
    nominal = true._replace(**cfg.inner.nominal).validated()
    prm[S["plant_nom"]] = nominal.to_array()
    inn = cfg.inner
    for field, value in (
        ("kp", cfg.outer.kp), ("kd", cfg.outer.kd), ("mu", inn.mu), ("gamma", inn.gamma),
        ("Lambda", inn.Lambda), ("Gamma1", inn.Gamma1), ("Gamma2", inn.Gamma2), ("T", inn.T),
        ("K_B", inn.K_B), ("K_F", inn.K_F), ("Gamma_eta", inn.Gamma_eta),
        ("adapt_gamma_kr", inn.gamma_kr), ("adapt_gamma_d", inn.gamma_d), ("l1_a", inn.a), ("l1_K_eta", inn.K_eta),
        ("l1_Gamma", inn.Gamma), ("l1_k", inn.k), ("l1_theta_max", inn.theta_max), ("l1_sigma_max", inn.sigma_max),
        ("l1_eps", inn.eps), ("att_ref_offset", inn.att_offset), ("att_ref_amplitude", inn.att_amplitude),
        ("att_ref_frequency", inn.att_frequency), ("att_ref_phase", inn.att_phase), ("att_ref_thrust", inn.att_thrust),
        ("omega_iterations", inn.omega_iterations), ("omega_tolerance", inn.omega_tolerance),
    ):  # fmt: skip
        prm[S[field]] = value
    obs = cfg.observer
    k_t_obs = nominal.k_t if obs.k_t is None else obs.k_t
    kappa_obs = k_t_obs / nominal.m
    prm[S["obs_lambda"]] = obs.lambda_
    l1, l2 = luenberger_gains(obs.poles[0], obs.poles[1], kappa_obs)
    prm[S["obs_l1"]] = l1
    prm[S["obs_l2"]] = l2
    prm[S["obs_k_t"]] = k_t_obs
    sen = cfg.sensor
    prm[S["sensor_sigma_pos"]] = sen.position_sigma
    prm[S["sensor_sigma_att"]] = sen.attitude_sigma
    prm[S["sensor_sigma_rate"]] = sen.body_rate_sigma
    prm[S["sensor_rate"]] = sen.rate
    ref = cfg.reference
    prm[S["ref_radius"]] = ref.radius
    prm[S["ref_omega"]] = ref.omega
    prm[S["ref_climb"]] = ref.climb_rate
    prm[S["ref_yaw"]] = ref.yaw
    prm[S["ref_center"]] = ref.center
    prm[S["ref_setpoint"]] = ref.position
    idx = {n: i for i, n in enumerate(PLANT_PARAM_NAMES)}
    for name, unc in cfg.uncertainty.items():
        j = idx[name]
        opt[L.OPT_UNC_KIND + j] = L.UNCERTAINTY_KINDS[unc.kind]
        prm[L.P["unc_amplitude"] + j] = unc.amplitude
        prm[L.P["unc_frequency"] + j] = unc.frequency
        prm[L.P["unc_phase"] + j] = unc.phase
        prm[L.P["unc_relative"] + j] = 1.0 if unc.relative else 0.0
        prm[L.P["unc_interval"] + j] = unc.interval
        prm[L.P["unc_tau"] + j] = unc.tau
    dist = cfg.disturbance
    opt[L.OPT_DISTURBANCE] = L.DISTURBANCES[dist.kind]
    prm[S["dist_bound"]] = dist.bound
    prm[S["dist_hold"]] = dist.hold
    prm[S["dist_offset"]] = dist.offset if dist.kind == "constant" else [0.0, 0.0, 0.0]
    prm[S["omega_sign"]] = 1.0 if cfg.plant.omega_sign == "thesis" else -1.0
    prm[S["limit_theta"]] = math.radians(cfg.limits.theta_deg)
    prm[S["limit_pos_err"]] = cfg.limits.position_error
    prm[S["limit_rotor_force"]] = cfg.limits.rotor_force
    prm[S["duration"]] = cfg.sim.duration
    opt[L.OPT_CONTROLLER] = L.CONTROLLERS[inn.controller]
    opt[L.OPT_OBSERVER] = L.OBSERVERS[obs.kind]
    opt[L.OPT_REFERENCE] = L.REFERENCES[ref.kind]
    opt[L.OPT_ATT_REF] = L.ATTITUDE_REFERENCES[inn.attitude_reference]
    opt[L.OPT_ATT_MODEL] = L.ATTITUDE_MODELS[cfg.plant.attitude]
    opt[L.OPT_SEED] = cfg.sim.seed
    opt[L.OPT_TARGET] = 1 if inn.target == "rate" else 0
    x0 = np.zeros(L.STATE_SIZE)
    ini = cfg.initial
    x0[L.POS : L.POS + 3] = ini.position
    x0[L.VEL : L.VEL + 3] = ini.velocity
    if cfg.plant.attitude == "quaternion":
        x0[L.ATT : L.ATT + 4] = quaternion_from_euler(*ini.attitude)
    else:
        x0[L.ATT : L.ATT + 3] = ini.attitude
    x0[L.RATE : L.RATE + 3] = ini.body_rates
    return x0, prm, opt


@dataclass
class BatchOutput:
    """Raw kernel output of one batch.

    Attributes:
        timeseries: Log rows, shape (B, n_save, LOG_SIZE) (n_save may be 0).
        metrics: In-loop metrics, shape (B, METRIC_SIZE).
        wall_seconds: Wall time of the compiled run.

    """

    timeseries: np.ndarray
    metrics: np.ndarray
    wall_seconds: float


_SHARED = ("duration", "dt", "integrator", "control", "save_every", "keep_timeseries")


def run_kernel(
    configs: Sequence[QuadrotorConfig],
    *,
    keep_timeseries: bool | None = None,
    table: np.ndarray | None = None,
) -> BatchOutput:
    """Run a batch of configurations through the compiled kernel.

    Args:
        configs: Validated configurations sharing the ``[sim]`` settings listed in ``_SHARED``.
        keep_timeseries: Override ``sim.keep_timeseries`` (metrics are always computed).
        table: Optional tabulated reference (see :func:`~iicontrol.quadrotor.references.tabulate_trajectory`);
            when given, every element follows it instead of its ``[reference]``.

    """
    import time

    import numba

    from .kernel import run_batch, run_batch_serial

    if not configs:
        raise ConfigError("simulate: no configurations given")
    first = configs[0].sim
    for cfg in configs[1:]:
        for name in _SHARED:
            if getattr(cfg.sim, name) != getattr(first, name):
                raise ConfigError(f"sim.{name}: must be the same for every element of a batch")
    built = [build_element(c) for c in configs]
    X0 = np.stack([b[0] for b in built])
    PRM = np.stack([b[1] for b in built])
    OPT = np.stack([b[2] for b in built])
    n_steps = int(round(first.duration / first.dt))
    if abs(n_steps * first.dt - first.duration) > 1e-9 * max(1.0, first.duration):
        raise ConfigError(f"sim.dt: duration {first.duration} is not a whole number of steps of {first.dt}")
    keep = first.keep_timeseries if keep_timeseries is None else keep_timeseries
    if keep is None:  # SPEC 6.14: large batches keep metrics only unless asked
        keep = len(configs) <= 100
    n_save = n_steps // first.save_every + 1 if keep else 0
    need = len(configs) * n_save * L.LOG_SIZE * 8
    if need > MAX_TIMESERIES_BYTES:
        raise ConfigError(
            f"sim.save_every: keeping {n_save} rows x {len(configs)} elements needs {need / 2**30:.1f} GiB "
            f"(limit {MAX_TIMESERIES_BYTES / 2**30:.0f} GiB); raise sim.save_every or set sim.keep_timeseries = false"
        )
    TS = np.zeros((len(configs), n_save, L.LOG_SIZE))
    MET = np.zeros((len(configs), L.METRIC_SIZE))
    tab = get_tableau(first.integrator)
    if table is not None:
        OPT[:, L.OPT_REFERENCE] = 2
        ref_table = np.ascontiguousarray(table, dtype=np.float64)
    else:
        ref_table = _EMPTY_TABLE
    # same elements either way; threads only where there are two elements and two threads (kernel.py).
    # Small dynamic chunks keep both threads busy when elements diverge early or a core is shared.
    threads = numba.get_num_threads()
    runner = run_batch if len(configs) > 1 and threads > 1 else run_batch_serial
    old_chunk = numba.set_parallel_chunksize(max(1, min(16, len(configs) // (8 * threads))))
    start = time.perf_counter()
    try:
        runner(
            X0, PRM, OPT, UNCERTAINTY_KEYS, ref_table, 0.5 * first.dt, first.dt, n_steps, tab.a, tab.b, tab.c,
            first.control == "sampled", first.save_every, TS, MET,
        )  # fmt: skip
    finally:
        numba.set_parallel_chunksize(old_chunk)
    return BatchOutput(TS, MET, time.perf_counter() - start)


def metrics_from_row(met: np.ndarray, cfg: QuadrotorConfig) -> dict:
    """SPEC 6.9 metrics of one element from its in-loop accumulators (absent where not applicable)."""
    M = L.M
    code = int(met[M["status"]])
    t_end = float(met[M["t_end"]])
    out: dict = {
        "status": "ok" if code == 0 else "diverged",
        "diverged_at": None if code == 0 else float(met[M["diverged_at"]]),
        "diverged_reason": L.STATUS_REASONS[code],
        "t_end": t_end,
    }
    if t_end > 0:
        out["pos_err_rms"] = math.sqrt(met[M["pos_err_sq_int"]] / t_end)
        out["att_err_rms"] = math.sqrt(met[M["att_err_sq_int"]] / t_end)
    if t_end > 10.0:
        out["pos_err_rms_after_10"] = math.sqrt(met[M["pos_err_sq_int_after_10"]] / (t_end - 10.0))
    if met[M["pos_err_max_20_30"]] >= 0 and code == 0 and cfg.sim.duration >= 30.0 - 1e-9:
        out["pos_err_max_20_30"] = float(met[M["pos_err_max_20_30"]])
    out["pos_err_max"] = float(met[M["pos_err_max"]])
    out["att_err_max"] = float(met[M["att_err_max"]])
    out["pos_err_max_last_10"] = float(met[M["pos_err_max_last_10"]])
    out["att_err_max_last_10"] = float(met[M["att_err_max_last_10"]])
    out["effort_tau"] = float(met[M["effort_tau"]])
    out["effort_thrust"] = float(met[M["effort_thrust"]])
    out["tv_tau"] = float(met[M["tv_tau"]])
    out["rotor_force_min"] = float(met[M["rotor_force_min"]])
    out["rotor_force_max"] = float(met[M["rotor_force_max"]])
    out["clipped_steps"] = int(met[M["clipped_steps"]])
    if cfg.observer.kind != "none" and met[M["vel_n"]] > 1:
        mean = [float(met[M["vel_mean_x"] + a]) for a in range(3)]
        var = [float(met[M["vel_m2_x"] + a] / met[M["vel_n"]]) for a in range(3)]
        out["vel_est_err_mean"] = mean
        out["vel_est_err_std"] = [math.sqrt(v) for v in var]
        out["vel_est_err_rms"] = [math.sqrt(mu * mu + v) for mu, v in zip(mean, var, strict=True)]
    out["stable"] = bool(code == 0 and met[M["pos_err_max_last_10"]] < 0.5)
    return out


def columns_from_rows(rows: np.ndarray, cfg: QuadrotorConfig) -> dict[str, np.ndarray]:
    """Named time-series columns of one element (controller slots renamed, unused ones dropped)."""
    cols: dict[str, np.ndarray] = {}
    ctrl = cfg.inner.controller
    observer = cfg.observer.kind != "none"
    for i, name in enumerate(L.BASE_COLUMNS):
        if not observer and (name.endswith("_hat") or name.endswith("_meas")):
            continue
        if cfg.disturbance.kind == "none" and name in ("d_p", "d_q", "d_r"):
            continue
        cols[name] = rows[:, i].copy()
    for i, name in enumerate(L.CONTROLLER_LOG_NAMES.get(ctrl, ())):
        cols[name] = rows[:, L.L_CTRL + i].copy()
    for j, name in enumerate(PLANT_PARAM_NAMES):
        if name in cfg.uncertainty and cfg.uncertainty[name].kind != "none":
            cols[f"{name}_true"] = rows[:, L.L_TRUE + j].copy()
    if ctrl == "ii-adaptive":  # the per-axis drag estimates all estimate the plant's k_r
        for axis in ("p", "q", "r"):
            cols[f"k_r_{axis}_true"] = rows[:, L.L_TRUE + PLANT_PARAM_NAMES.index("k_r")].copy()
    cols["clipped"] = rows[:, L.C["clipped"]].copy()
    return cols


def simulate(
    configs: Sequence[QuadrotorConfig],
    names: Sequence[str] | None = None,
    *,
    keep_timeseries: bool | None = None,
    table: np.ndarray | None = None,
) -> list[Result]:
    """Simulate configurations as one batch and return one :class:`Result` per element."""
    out = run_kernel(configs, keep_timeseries=keep_timeseries, table=table)
    names = list(names) if names is not None else [c.scenario.name for c in configs]
    results = []
    for b, cfg in enumerate(configs):
        rows = int(out.metrics[b, L.M["rows"]])
        cols = columns_from_rows(out.timeseries[b, :rows], cfg) if out.timeseries.shape[1] else {}
        metrics = metrics_from_row(out.metrics[b], cfg)
        results.append(Result(name=names[b], config=cfg.to_dict(), columns=cols, metrics=metrics))
    return results


def metrics_table(configs: Sequence[QuadrotorConfig], metrics: np.ndarray):
    """Metrics of a batch as a pandas DataFrame (one row per element, list metrics split per axis)."""
    import pandas as pd

    rows = []
    for cfg, met in zip(configs, metrics, strict=True):
        m = metrics_from_row(met, cfg)
        flat = {}
        for k, v in m.items():
            if isinstance(v, list):
                for axis, val in zip("xyz", v, strict=True):
                    flat[f"{k}_{axis}"] = val
            else:
                flat[k] = v
        rows.append(flat)
    return pd.DataFrame(rows)
