"""Build compiled inputs from validated configurations, run the kernel, and name the outputs.

``simulate(configs)`` runs a list of :class:`~iicontrol.quadrotor.config.QuadrotorConfig`
as one batch (one code path for B >= 1) and returns one
:class:`~iicontrol.sim.result.Result` per element. Elements of a batch must share
``sim.duration``, ``sim.dt``, ``sim.integrator``, ``sim.control`` and
``sim.save_every``; everything else may differ.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..sim.blocks import Param, Quantity
from ..sim.result import Result
from ..sim.status import ExitStatus
from ..sim.tableau import get_tableau
from .actuation import ACTUATION
from .config import QuadrotorConfig
from .controllers.registry import controller_row
from .differentiator import DIFFERENTIATOR
from .layout import (
    ATT,
    COLUMN_BLOCK,
    COLUMNS,
    LOG_SIZE,
    METRIC_SIZE,
    OPT_SIZE,
    PARAM_SIZE,
    POS,
    RATE,
    STATE_SIZE,
    VEL,
    C,
    M,
    O,
    P,
)
from .limits import RUN
from .model import PLANT, AttitudeModel, quaternion_from_euler
from .observers import OBSERVER, ObserverKind, luenberger_gains
from .params import NOMINAL, PLANT_PARAM_NAMES
from .position import OUTER
from .quantities import column_quantities
from .references import ATTITUDE_REFERENCE, REFERENCE, AttitudeReferenceKind, ReferenceKind
from .sensor import SENSOR
from .uncertainty import DISTURBANCE, UNCERTAINTY, DisturbanceKind, UncertaintyKind
from .wind import WIND, WindKind, wind_record

_EMPTY_TABLE = np.zeros((1, 10))
#: Largest time-series buffer one batch may allocate, bytes.
MAX_TIMESERIES_BYTES = 4 * 2**30


def _put(prm: np.ndarray, record: Sequence[Param], base: int, values: Mapping[str, Any] | object) -> None:
    """Write a parameter record's values (a mapping, or an object with those attributes) at ``base``."""
    offset = base
    for p in record:
        value = values[p.name] if isinstance(values, Mapping) else getattr(values, p.name)
        if p.choices:
            value = float(p.choices.index(value))
        prm[offset : offset + p.size] = value
        offset += p.size


def _choice(kinds, name: str) -> int:
    return int(kinds[name.upper().replace("-", "_")])


def reference_start(cfg: QuadrotorConfig) -> list[float]:
    """Return where the configuration's own ``[reference]`` is at t = 0, m: ``c + (R, 0, 0)`` or set-point ``p``."""
    ref = cfg.reference
    if ref.kind == "setpoint":
        return [float(v) for v in ref.position]
    return [ref.center[0] + ref.radius, float(ref.center[1]), float(ref.center[2])]


def initial_position(cfg: QuadrotorConfig, table: np.ndarray | None = None) -> list[float]:
    """Return the plant's initial position η1(0), m.

    Without a user trajectory it is ``[initial] position``. With one (``table``, the rows of
    :func:`~iicontrol.quadrotor.references.tabulate_trajectory`), the vehicle starts at the
    trajectory's position at t = 0, unless the configuration sets an initial position off its
    own reference (an ``[initial] position`` other than :func:`reference_start`, such as
    ch5-offset's 0.5 m offset), which is kept as given.

    Args:
        cfg: Validated configuration.
        table: Tabulated user trajectory, shape (rows, 10), row 0 at t = 0; None for the built-in reference.

    """
    ini = cfg.initial
    if table is None:
        return [float(v) for v in ini.position]
    own = "position" in ini.model_fields_set and [float(v) for v in ini.position] != reference_start(cfg)
    return [float(v) for v in (ini.position if own else table[0, 0:3])]


def build_element(cfg: QuadrotorConfig, table: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return ``(x0, prm, opt)`` for one configuration (layout of :mod:`iicontrol.quadrotor.layout`).

    Each block's parameter record is filled from the configuration field of the same name.

    Args:
        cfg: Validated configuration.
        table: Tabulated user trajectory the element follows, if any: it sets the initial
            position (:func:`initial_position`); the caller selects the table reference.

    """
    prm = np.zeros(PARAM_SIZE)
    opt = np.zeros(OPT_SIZE, dtype=np.int64)
    true = cfg.plant.params()
    nominal = true._replace(**cfg.inner.nominal).validated()
    omega_sign = 1.0 if cfg.plant.omega_sign == "thesis" else -1.0
    _put(prm, PLANT.params, P.plant, true._asdict() | {"omega_sign": omega_sign})
    _put(prm, NOMINAL.params, P.nominal, nominal._asdict())
    inn = cfg.inner
    row = controller_row(inn.controller)
    _put(prm, row.gains, P.controller, inn)
    _put(prm, DIFFERENTIATOR.params, P.differentiator, inn)
    _put(prm, ATTITUDE_REFERENCE.params, P.attitude_reference, inn)
    _put(prm, ACTUATION.params, P.actuation, inn)
    _put(prm, OUTER.params, P.outer, cfg.outer)
    obs = cfg.observer
    k_t_obs = nominal.k_t if obs.k_t is None else obs.k_t
    l1, l2 = luenberger_gains(obs.poles[0], obs.poles[1], k_t_obs / nominal.m)
    _put(prm, OBSERVER.params, P.observer, {"lambda_": obs.lambda_, "l1": l1, "l2": l2, "k_t": k_t_obs})
    _put(prm, SENSOR.params, P.sensor, cfg.sensor)
    _put(prm, REFERENCE.params, P.reference, cfg.reference)
    lu = UNCERTAINTY.param_offsets()
    idx = {n: i for i, n in enumerate(PLANT_PARAM_NAMES)}
    for name, unc in cfg.uncertainty.items():
        j = idx[name]
        opt[O.uncertainty_kind + j] = _choice(UncertaintyKind, unc.kind)
        base = P.uncertainty + j
        prm[base + lu.amplitude] = unc.amplitude
        prm[base + lu.frequency] = unc.frequency
        prm[base + lu.phase] = unc.phase
        prm[base + lu.relative] = 1.0 if unc.relative else 0.0
        prm[base + lu.interval] = unc.interval
        prm[base + lu.tau] = unc.tau
    dist = cfg.disturbance
    offset = dist.offset if dist.kind == "constant" else [0.0, 0.0, 0.0]
    _put(prm, DISTURBANCE.params, P.disturbance, {"bound": dist.bound, "hold": dist.hold, "offset": offset})
    _put(prm, WIND.params, P.wind, wind_record(cfg.wind))
    lim = cfg.limits
    run = {
        "duration": cfg.sim.duration, "limit_theta": math.radians(lim.theta_deg),
        "limit_position_error": lim.position_error, "limit_rotor_force": lim.rotor_force,
    }  # fmt: skip
    _put(prm, RUN.params, P.run, run)
    opt[O.controller] = row.code
    opt[O.observer] = _choice(ObserverKind, obs.kind)
    opt[O.reference] = _choice(ReferenceKind, cfg.reference.kind)
    opt[O.attitude_reference] = _choice(AttitudeReferenceKind, inn.attitude_reference)
    opt[O.attitude_model] = _choice(AttitudeModel, cfg.plant.attitude)
    opt[O.disturbance] = _choice(DisturbanceKind, dist.kind)
    opt[O.wind] = _choice(WindKind, cfg.wind.kind)
    opt[O.seed] = cfg.sim.seed
    x0 = np.zeros(STATE_SIZE)
    ini = cfg.initial
    x0[POS : POS + 3] = initial_position(cfg, table)
    x0[VEL : VEL + 3] = ini.velocity
    if cfg.plant.attitude == "quaternion":
        x0[ATT : ATT + 4] = quaternion_from_euler(*ini.attitude)
    else:
        x0[ATT : ATT + 3] = ini.attitude
    x0[RATE : RATE + 3] = ini.body_rates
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
    built = [build_element(c, table) for c in configs]
    X0 = np.stack([b[0] for b in built])
    PRM = np.stack([b[1] for b in built])
    OPT = np.stack([b[2] for b in built])
    n_steps = int(round(first.duration / first.dt))
    if abs(n_steps * first.dt - first.duration) > 1e-9 * max(1.0, first.duration):
        raise ConfigError(f"sim.dt: duration {first.duration} is not a whole number of steps of {first.dt}")
    keep = first.keep_timeseries if keep_timeseries is None else keep_timeseries
    if keep is None:  # large batches keep metrics only unless asked (docs/model.md, Run directories)
        keep = len(configs) <= 100
    n_save = n_steps // first.save_every + 1 if keep else 0
    need = len(configs) * n_save * LOG_SIZE * 8
    if need > MAX_TIMESERIES_BYTES:
        raise ConfigError(
            f"sim.save_every: keeping {n_save} rows x {len(configs)} elements needs {need / 2**30:.1f} GiB "
            f"(limit {MAX_TIMESERIES_BYTES / 2**30:.0f} GiB); raise sim.save_every or set sim.keep_timeseries = false"
        )
    TS = np.zeros((len(configs), n_save, LOG_SIZE))
    MET = np.zeros((len(configs), METRIC_SIZE))
    tab = get_tableau(first.integrator)
    if table is not None:
        OPT[:, O.reference] = ReferenceKind.TABLE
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
            X0, PRM, OPT, ref_table, 0.5 * first.dt, first.dt, n_steps, tab.a, tab.b, tab.c,
            first.control == "sampled", first.save_every, TS, MET,
        )  # fmt: skip
    finally:
        numba.set_parallel_chunksize(old_chunk)
    return BatchOutput(TS, MET, time.perf_counter() - start)


#: The metrics of one element (docs/model.md, Quadrotor metrics); absent where not applicable.
METRICS: tuple[Quantity, ...] = (
    Quantity("status", "-", "ok, or diverged (docs/model.md, Exit status)"),
    Quantity("diverged_at", "s", "time of divergence (None when ok)"),
    Quantity("diverged_reason", "-", "exit-status message (None when ok)"),
    Quantity("t_end", "s", "time of the last step point"),
    Quantity("pos_err_rms", "m", "RMS position error |η1d − η1| over [0, t_end]"),
    Quantity("att_err_rms", "rad", "RMS attitude error |η2d − η2| over [0, t_end]"),
    Quantity("pos_err_rms_after_10", "m", "RMS position error over [10 s, t_end]"),
    Quantity("pos_err_max_20_30", "m", "largest position error over [20 s, 30 s]"),
    Quantity("pos_err_max", "m", "largest position error"),
    Quantity("att_err_max", "rad", "largest attitude error"),
    Quantity("pos_err_max_last_10", "m", "largest position error over the last 10 s"),
    Quantity("att_err_max_last_10", "rad", "largest attitude error over the last 10 s"),
    Quantity("effort_tau", "N^2 m^2 s", "∫ |τ|² dt"),
    Quantity("effort_thrust", "N^2 s", "∫ u_T² dt"),
    Quantity("tv_tau", "N m", "total variation of the applied torque"),
    Quantity("rotor_force_min", "N", "smallest commanded rotor force"),
    Quantity("rotor_force_max", "N", "largest commanded rotor force"),
    Quantity("clipped_steps", "-", "step points with a clipped rotor force"),
    Quantity("vel_est_err_mean", "m/s", "mean velocity-estimate error per axis over t >= 5 s (with an observer)"),
    Quantity("vel_est_err_std", "m/s", "standard deviation of the velocity-estimate error per axis"),
    Quantity("vel_est_err_rms", "m/s", "RMS velocity-estimate error per axis"),
    Quantity("stable", "-", "ok and the position error stays below 0.5 m over the last 10 s"),
)


def metrics_from_row(met: np.ndarray, cfg: QuadrotorConfig) -> dict:
    """Metrics of one element from its in-loop accumulators (:data:`METRICS`; absent where not applicable)."""
    code = ExitStatus(int(met[M.status]))
    t_end = float(met[M.t_end])
    out: dict = {
        "status": "ok" if code == ExitStatus.OK else "diverged",
        "diverged_at": None if code == ExitStatus.OK else float(met[M.diverged_at]),
        "diverged_reason": code.message,
        "t_end": t_end,
    }
    if t_end > 0:
        out["pos_err_rms"] = math.sqrt(met[M.pos_err_sq_int] / t_end)
        out["att_err_rms"] = math.sqrt(met[M.att_err_sq_int] / t_end)
    if t_end > 10.0:
        out["pos_err_rms_after_10"] = math.sqrt(met[M.pos_err_sq_int_after_10] / (t_end - 10.0))
    if met[M.pos_err_max_20_30] >= 0 and code == ExitStatus.OK and cfg.sim.duration >= 30.0 - 1e-9:
        out["pos_err_max_20_30"] = float(met[M.pos_err_max_20_30])
    for name in ("pos_err_max", "att_err_max", "pos_err_max_last_10", "att_err_max_last_10", "effort_tau",
                 "effort_thrust", "tv_tau", "rotor_force_min", "rotor_force_max"):  # fmt: skip
        out[name] = float(met[getattr(M, name)])
    out["clipped_steps"] = int(met[M.clipped_steps])
    if cfg.observer.kind != "none" and met[M.vel_n] > 1:
        mean = [float(met[M.vel_mean_x + a]) for a in range(3)]
        var = [float(met[M.vel_m2_x + a] / met[M.vel_n]) for a in range(3)]
        out["vel_est_err_mean"] = mean
        out["vel_est_err_std"] = [math.sqrt(v) for v in var]
        out["vel_est_err_rms"] = [math.sqrt(mu * mu + v) for mu, v in zip(mean, var, strict=True)]
    out["stable"] = bool(code == ExitStatus.OK and met[M.pos_err_max_last_10] < 0.5)
    return out


def columns_from_rows(rows: np.ndarray, cfg: QuadrotorConfig) -> dict[str, np.ndarray]:
    """Named time-series columns of one element (controller slots renamed, unused ones dropped).

    Observer and sensor columns appear with an observer, disturbance columns with a
    disturbance, wind columns with a wind, true-parameter columns for the uncertain
    parameters; ``u3_prime`` (the outer block's log, kept for the divergence rule) does not appear.
    """
    row = controller_row(cfg.inner.controller)
    shown_block = {
        "observer": cfg.observer.kind != "none",
        "sensor": cfg.observer.kind != "none",
        "disturbance": cfg.disturbance.kind != "none",
        "wind": cfg.wind.kind != "none",
        "outer": False,
    }
    uncertain = {f"{n}_true" for n, u in cfg.uncertainty.items() if u.kind != "none"}
    cols: dict[str, np.ndarray] = {}
    for i, name in enumerate(COLUMNS):
        block = COLUMN_BLOCK[name]
        if block == "controller":
            if name == "ctrl0":
                for s, slot in enumerate(row.log_names):
                    cols[slot] = rows[:, C.ctrl0 + s].copy()
            continue
        if not shown_block.get(block, True) or (block == "uncertainty" and name not in uncertain):
            continue
        cols[name] = rows[:, i].copy()
    for new, source in row.true_columns:  # e.g. the per-axis drag estimates all estimate the plant's k_r
        cols[new] = rows[:, getattr(C, source)].copy()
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
        rows = int(out.metrics[b, M.rows])
        cols = columns_from_rows(out.timeseries[b, :rows], cfg) if out.timeseries.shape[1] else {}
        metrics = metrics_from_row(out.metrics[b], cfg)
        quantities = column_quantities(cfg.inner.controller) | {q.name: q for q in METRICS}
        results.append(
            Result(name=names[b], config=cfg.to_dict(), columns=cols, metrics=metrics, quantities=quantities)
        )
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
