"""Runner ``observers`` of ``ch6-observers``: I&I vs Luenberger velocity observers, compared fairly.

Thesis section 6.4 compares the corrected I&I reduced-order observer (6.16)-(6.17)
(docs/errata.md, chapter 6) and a Luenberger observer in closed loop with noisy position
measurements and claims that the I&I estimation error has the smaller variance.
This runner

1. runs the scenario's variants (``ii-observer``, ``luenberger``) with time series,
   the thesis figure set ``chapter6_observers`` and the per-axis error table
   (mean, standard deviation and RMS of ``v̂ − η̇1`` over ``t >= 5 s``);
2. repeats the comparison at **matched tuning** (the thesis does not): the Luenberger
   observer's slower pole at the I&I error pole ``−(λ + κ̂)`` (``κ̂ = k_t,obs/m``)
   and its faster pole ``pole_ratio`` (1.5, the thesis's 12/8) times further out, so
   that both estimation errors decay at the same rate;
3. sweeps the I&I gain λ and the Luenberger pole pairs ``(p, pole_ratio·p)`` (metrics
   only, one batch) and draws the trade-off of velocity-error standard deviation
   against the error-decay time ``1/(slowest error-pole magnitude)``;
4. states in ``summary.json["claims"]`` whether the thesis's claim holds at the
   thesis's tuning and at matched tuning.

Every run of a comparison uses the scenario's seed (common random numbers), so all
observers see the same noise realisation. Settings: ``[observers]``
(:class:`~iicontrol.scenarios.runner_options.ObserversSection`).

Output besides the variant folders and ``figures/``: ``table.parquet``
(the error table), ``tradeoff.parquet`` (the sweep) and ``figures/tradeoff.png|svg``.
With ``--variant`` only that variant is run (no comparison, no claims), and so with
``observers.compare = false``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..io import atomic_write_path, staged_output, write_json
from ..scenarios.runner_options import ObserversSection
from .common import (
    RunRequest,
    ScenarioOutcome,
    draw_comparison,
    simulate_configs,
    summarise,
    validate_variants,
    write_run,
)

#: Variant names of the scenario (folder names).
II_VARIANT = "ii-observer"
LUENBERGER_VARIANT = "luenberger"
AXES = ("x", "y", "z")
ERROR_KEYS = ("vel_est_err_mean", "vel_est_err_std", "vel_est_err_rms")
CLAIM_TEXT = (
    "The I&I observer's velocity-estimation error has a smaller variance than the Luenberger observer's "
    "(thesis section 6.4, Figs 6.4-6.5)"
)


def observer_kappa(cfg) -> float:
    """``κ̂ = k_t,obs / m_nom`` (1/s) that the observer of ``cfg`` uses (docs/errata.md, chapter 6)."""
    nominal = cfg.plant.params()._replace(**cfg.inner.nominal)
    k_t = nominal.k_t if cfg.observer.k_t is None else cfg.observer.k_t
    return k_t / nominal.m


def decay_rate(cfg) -> float:
    """Slowest error-decay rate of the observer of ``cfg``, 1/s.

    I&I: ``min_a(λ_a) + κ̂`` (error pole ``−(λ + κ̂)``); Luenberger: ``min(p1, p2)``
    (eigenvalues ``−p1, −p2`` of ``A − LC``).
    """
    if cfg.observer.kind == "ii":
        return min(cfg.observer.lambda_) + observer_kappa(cfg)
    if cfg.observer.kind == "luenberger":
        return min(cfg.observer.poles)
    raise ConfigError(
        f"observer.kind: the observers runner needs 'ii' or 'luenberger', got {cfg.observer.kind!r}"
    )


def _error_stats(metrics: dict[str, Any]) -> dict[str, list[float]]:
    return {k: metrics[k] for k in ERROR_KEYS if k in metrics}


def _mean_std(metrics: dict[str, Any]) -> float:
    std = metrics.get("vel_est_err_std")
    return float(sum(std) / len(std)) if std else math.nan


def sweep_configs(
    scn, request: RunRequest, base_ii, base_lu, opts: ObserversSection
) -> tuple[list[Any], list[dict[str, Any]]]:
    """Build the configurations and row descriptions of the trade-off sweep (λ grid, pole pairs).

    Args:
        scn: The loaded scenario.
        request: The run request (user overrides apply to every sweep element).
        base_ii: Validated ``ii-observer`` configuration.
        base_lu: Validated ``luenberger`` configuration.
        opts: The ``[observers]`` settings.

    Returns:
        ``(configs, rows)``: one validated configuration and one row dict per element.

    """
    ratio = opts.pole_ratio
    lambdas = list(opts.tradeoff_lambda)
    kappa = observer_kappa(base_lu)
    slow = list(opts.tradeoff_slow_poles)
    if not slow:
        slow = [lam + kappa for lam in lambdas] + [min(base_lu.observer.poles)]
    slow = sorted(set(slow))
    configs: list[Any] = []
    rows: list[dict[str, Any]] = []
    for lam in lambdas:
        configs.append(scn.validate(II_VARIANT, {**request.overrides, "observer.lambda": lam}))
        rows.append({"observer": "I&I", "lambda": lam, "p1": math.nan, "p2": math.nan})
    for p in slow:
        configs.append(
            scn.validate(LUENBERGER_VARIANT, {**request.overrides, "observer.poles": [p, ratio * p]})
        )
        rows.append({"observer": "Luenberger", "lambda": math.nan, "p1": p, "p2": ratio * p})
    return configs, rows


def run_sweep(configs: list[Any], rows: list[dict[str, Any]]) -> Any:
    """Run the sweep as one metrics-only batch and return the trade-off table (pandas DataFrame).

    Columns: ``observer``, ``lambda``, ``p1``, ``p2`` (1/s), ``decay_rate`` (1/s),
    ``decay_time`` (s), ``status``, ``vel_err_std`` (m/s, mean over the axes) and the
    per-axis ``vel_est_err_{mean,std,rms}_{x,y,z}`` (m/s).
    """
    import pandas as pd

    from ..quadrotor.simulate import metrics_from_row, run_kernel

    out = run_kernel(configs, keep_timeseries=False)
    table = []
    for cfg, row, met in zip(configs, rows, out.metrics, strict=True):
        m = metrics_from_row(met, cfg)
        rate = decay_rate(cfg)
        entry = {**row, "decay_rate": rate, "decay_time": 1.0 / rate, "status": m["status"]}
        entry["vel_err_std"] = _mean_std(m)
        for key in ERROR_KEYS:
            for axis, value in zip(AXES, m.get(key, [math.nan] * 3), strict=True):
                entry[f"{key}_{axis}"] = value
        entry["pos_err_max_20_30"] = m.get("pos_err_max_20_30", math.nan)
        table.append(entry)
    return pd.DataFrame(table)


def _claim_holds(ii_metrics: dict[str, Any], lu_metrics: dict[str, Any]) -> bool:
    return _mean_std(ii_metrics) < _mean_std(lu_metrics)


def matched_poles(base_ii, ratio: float) -> list[float]:
    """Luenberger poles matched to the I&I observer of ``base_ii``: ``(λ + κ̂, ratio·(λ + κ̂))``."""
    p = decay_rate(base_ii)
    return [p, ratio * p]


def claims_entry(thesis: dict[str, Any], matched: dict[str, Any], tradeoff: Any) -> dict[str, Any]:
    """Build the ``claims`` entry of ``summary.json`` for the chapter 6 variance claim.

    Args:
        thesis: ``{"ii", "luenberger"}`` metrics, ``ii_run``/``luenberger_run`` names, ``lambda``,
            ``luenberger_poles`` and both ``decay_time_*``.
        matched: Same keys at matched tuning.
        tradeoff: The sweep table (for the count of matched decay times at which I&I wins).

    """
    holds_thesis = _claim_holds(thesis["ii"], thesis["luenberger"])
    holds_matched = _claim_holds(matched["ii"], matched["luenberger"])
    measured = [_mean_std(d[k]) for d in (thesis, matched) for k in ("ii", "luenberger")]
    if not all(math.isfinite(v) for v in measured):
        verdict = "not comparable"  # runs too short for the t >= 5 s error statistics
    elif holds_thesis and holds_matched:
        verdict = "confirmed"
    elif not holds_thesis and not holds_matched:
        verdict = "refuted"
    else:
        verdict = "depends on tuning"

    def block(d: dict[str, Any], holds: bool) -> dict[str, Any]:
        return {
            "lambda": d["lambda"],
            "luenberger_poles": d["luenberger_poles"],
            "decay_time_ii": d["decay_time_ii"],
            "decay_time_luenberger": d["decay_time_luenberger"],
            "vel_est_err_std_ii": d["ii"].get("vel_est_err_std"),
            "vel_est_err_std_luenberger": d["luenberger"].get("vel_est_err_std"),
            "std_ratio_ii_over_luenberger": _mean_std(d["ii"]) / _mean_std(d["luenberger"]),
            "claimed": {"run": d["ii_run"], "value": _mean_std(d["ii"])},
            "versus": {"run": d["luenberger_run"], "value": _mean_std(d["luenberger"])},
            "holds": holds,
        }

    ii_rows = tradeoff[tradeoff["observer"] == "I&I"]
    lu_rows = tradeoff[tradeoff["observer"] == "Luenberger"]
    wins = 0
    pairs = 0
    for _, r in ii_rows.iterrows():
        same = lu_rows[(lu_rows["decay_rate"] - r["decay_rate"]).abs() <= 1e-9 * r["decay_rate"]]
        if len(same):
            pairs += 1
            wins += int(r["vel_err_std"] < float(same["vel_err_std"].iloc[0]))
    return {
        "id": "ch6-observer-variance",
        "claim": CLAIM_TEXT,
        "thesis": "6.4, Figs 6.4-6.5",
        "metric": "vel_est_err_std",
        "better": "lower",
        "measure": "velocity-estimation error standard deviation, mean over the axes, t >= 5 s",
        "thesis_tuning": block(thesis, holds_thesis),
        "matched_tuning": block(matched, holds_matched),
        "sweep_matched_decay_times": {"pairs": pairs, "ii_smaller": wins},
        "verdict": verdict,
        "note": (
            "The I&I estimate has direct feedthrough of the measurement (y -> zeta_hat = "
            "lambda s/(s + lambda + kappa)), so its error std is about lambda*sigma whatever the sensor "
            "rate; the Luenberger velocity estimate is strictly proper and its error std scales with the "
            "square root of the sample period (docs/model.md, Velocity observers)."
        ),
    }


def error_table(results: dict[str, Any], tunings: dict[str, str]) -> Any:
    """Per-axis error table (DataFrame): one row per run and axis with mean, std and RMS (m/s)."""
    import pandas as pd

    rows = []
    for name, metrics in results.items():
        for i, axis in enumerate(AXES):
            row = {"run": name, "tuning": tunings.get(name, ""), "axis": axis}
            for key in ERROR_KEYS:
                row[key] = metrics[key][i] if key in metrics else math.nan
            rows.append(row)
    return pd.DataFrame(rows)


def _write_table(path: Path, table: Any) -> None:
    with atomic_write_path(path) as tmp:
        table.to_parquet(tmp, index=False)


def run_observers(request: RunRequest) -> ScenarioOutcome:
    """Run ``ch6-observers``: variants, error table, matched-tuning comparison, trade-off sweep, claims."""
    scn = request.scenario
    start = time.perf_counter()
    opts = request.options()
    configs = validate_variants(request)
    for cfg in configs.values():
        decay_rate(cfg)  # rejects observer.kind = none
    full = II_VARIANT in configs and LUENBERGER_VARIANT in configs and opts.compare
    results = simulate_configs(request, configs)
    tables: dict[str, Any] = {}
    extra: dict[str, Any] = {}
    if full:
        base_ii, base_lu = configs[II_VARIANT], configs[LUENBERGER_VARIANT]
        ratio = opts.pole_ratio
        poles = matched_poles(base_ii, ratio)
        matched_cfg = scn.validate(LUENBERGER_VARIANT, {**request.overrides, "observer.poles": poles})
        sweep_cfgs, rows = sweep_configs(scn, request, base_ii, base_lu, opts)
        tradeoff = run_sweep([matched_cfg, *sweep_cfgs], [{"observer": "matched"}, *rows])
        matched_row = tradeoff.iloc[0]
        tradeoff = tradeoff.iloc[1:].reset_index(drop=True)
        matched_metrics = {
            "status": matched_row["status"],
            **{k: [float(matched_row[f"{k}_{a}"]) for a in AXES] for k in ERROR_KEYS},
        }
        ii_m, lu_m = results[II_VARIANT].metrics, results[LUENBERGER_VARIANT].metrics
        lam = min(base_ii.observer.lambda_)
        thesis = {
            "ii": ii_m, "luenberger": lu_m, "lambda": lam, "luenberger_poles": list(base_lu.observer.poles),
            "ii_run": II_VARIANT, "luenberger_run": LUENBERGER_VARIANT,
            "decay_time_ii": 1.0 / decay_rate(base_ii), "decay_time_luenberger": 1.0 / decay_rate(base_lu),
        }  # fmt: skip
        matched = {
            "ii": ii_m, "luenberger": matched_metrics, "lambda": lam, "luenberger_poles": poles,
            "ii_run": II_VARIANT, "luenberger_run": "luenberger-matched",
            "decay_time_ii": 1.0 / decay_rate(base_ii), "decay_time_luenberger": 1.0 / poles[0],
        }  # fmt: skip
        table = error_table(
            {II_VARIANT: ii_m, LUENBERGER_VARIANT: lu_m, "luenberger-matched": matched_metrics},
            {II_VARIANT: "thesis (= matched)", LUENBERGER_VARIANT: "thesis", "luenberger-matched": "matched"},
        )
        tables = {"errors": table, "tradeoff": tradeoff}
        extra = {
            "error_table": table.to_dict(orient="records"),
            "matched_tuning": {
                "luenberger_poles": poles,
                "pole_ratio": ratio,
                **_error_stats(matched_metrics),
            },
            "tradeoff": tradeoff[
                ["observer", "lambda", "p1", "p2", "decay_time", "vel_err_std", "status"]
            ].to_dict(orient="records"),
            "claims": [claims_entry(thesis, matched, tradeoff)],
        }
    extra["compute_seconds"] = time.perf_counter() - start
    summary = summarise(scn.name, results, extra)
    if request.out is not None:
        from ..plots.maps import tradeoff as tradeoff_figure

        with staged_output(request.out, force=request.force) as tmp:
            for name, res in results.items():
                write_run(res, tmp / name, request.fmt)
            draw_comparison(scn, results, tmp / "figures", scn.name)
            if tables:
                _write_table(tmp / "table.parquet", tables["errors"])
                _write_table(tmp / "tradeoff.parquet", tables["tradeoff"])
                sensor = configs[II_VARIANT].sensor
                title = (
                    f"{scn.name}: velocity-error std vs error-decay time "
                    f"(sigma = {sensor.position_sigma:g} m at {sensor.rate:g} Hz)"
                )
                tradeoff_figure(tables["tradeoff"], tmp / "figures" / "tradeoff", title)
            write_json(tmp / "summary.json", summary)
    return ScenarioOutcome(scn.name, results=results, tables=tables, summary=summary, out=request.out)
