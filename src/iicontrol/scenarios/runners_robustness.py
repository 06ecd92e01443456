"""Chapter 5 robustness runners: ``uncertain``, ``stability_map``, ``robustness_bound``, ``k_sensitivity``.

``uncertain`` (``ch5-uncertain-below``, ``ch5-uncertain-above``)
    Finds ``A*`` (SPEC 6.16) by bisection to 1 % (:func:`~iicontrol.analysis.stability.find_a_star`),
    then runs every variant at ``A = amplitude_factor · A*`` with time series and writes the
    variant directories and the ``chapter5_uncertain`` figures (SPEC 6.14). ``A_star`` is
    recorded in every ``metrics.json``, in ``summary.json`` (with the whole search) and in the
    figure titles. If backstepping is stable for every ``A ≤ a_max``, the variants run at
    ``fallback_amplitude`` and the output says so.
``stability_map`` (``ch5-stability-map``)
    Amplitude (log-spaced) × frequency multiplier for every variant (controller), one batch
    element per point: ``DIR/table.parquet``, one heat map per controller and the boundaries.
``robustness_bound`` (``ch5-robustness-bound``)
    Theorem 5.2 as corrected (SPEC §1) beside the simulated ``limsup ‖e‖`` of the I&I loop:
    ``DIR/table.parquet``, ``DIR/figures/bound_vs_simulation``.
``k_sensitivity`` (``ch5-k-sensitivity``)
    ``ch5-nominal`` metrics with the assumed thrust coefficient ``k`` (SPEC 6.1) scaled.

Settings live in the scenario's ``[extra]`` table (addressable with ``--set extra.<key>=...``);
bad values raise :class:`~iicontrol.errors.ConfigError` naming ``extra.<key>``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..io import ensure_writable_parent, staged_output, write_json
from .registry import RunRequest, register_runner
from .runners import ScenarioOutcome, progress_bar, simulate_configs, summarise, write_variant_outputs


# --------------------------------------------------------------------------- settings
def _float(
    extra: dict[str, Any],
    key: str,
    default: float,
    *,
    lo: float | None = None,
    hi: float | None = None,
    lo_open: bool = False,
) -> float:
    value = extra.get(key, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"extra.{key}: must be a finite number (got {value!r})")
    value = float(value)
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise ConfigError(f"extra.{key}: must be {'>' if lo_open else '>='} {lo:g} (got {value!r})")
    if hi is not None and value > hi:
        raise ConfigError(f"extra.{key}: must be <= {hi:g} (got {value!r})")
    return value


def _int(extra: dict[str, Any], key: str, default: int, *, lo: int) -> int:
    value = extra.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise ConfigError(f"extra.{key}: must be an integer >= {lo} (got {value!r})")
    return value


def _floats(
    extra: dict[str, Any], key: str, default: list[float], *, lo: float, lo_open: bool
) -> list[float]:
    values = extra.get(key, default)
    if not isinstance(values, list) or not values:
        raise ConfigError(f"extra.{key}: must be a non-empty list of numbers (got {values!r})")
    return [_float({key: v}, key, 0.0, lo=lo, lo_open=lo_open) for v in values]


def _configs(request: RunRequest) -> dict[str, Any]:
    configs = {v: request.scenario.validate(v, request.overrides) for v in request.variants}
    if request.out is not None:
        ensure_writable_parent(Path(request.out))
    return configs


def _same_on_axes(values: list[float], name: str) -> float:
    if max(values) - min(values) > 1e-12 * max(1.0, abs(max(values))):
        raise ConfigError(
            f"inner.{name}: Theorem 5.2 is evaluated per axis with one gain; "
            f"give the same {name} on every axis"
        )
    return float(values[0])


# --------------------------------------------------------------------------- ch5-uncertain-below/above
@register_runner("uncertain")
def run_uncertain(request: RunRequest) -> ScenarioOutcome:
    """Find ``A*`` by bisection, then run every variant at ``amplitude_factor · A*`` (SPEC 5, 6.16)."""
    from ..analysis.stability import find_a_star, uncertainty_overrides, vary

    scn = request.scenario
    configs = _configs(request)
    first = next(iter(configs.values()))
    extra = dict(first.extra)
    factor = _float(extra, "amplitude_factor", 1.0, lo=0.0, lo_open=True)
    a_min = _float(extra, "a_min", 0.01, lo=0.0, lo_open=True)
    a_max = _float(extra, "a_max", 50.0, lo=a_min, lo_open=True)
    rel_tol = _float(extra, "rel_tol", 0.01, lo=0.0, lo_open=True, hi=0.5)
    fallback = _float(extra, "fallback_amplitude", a_max, lo=0.0)
    coarse = _int(extra, "coarse", 16, lo=2)
    per_round = _int(extra, "per_round", 3, lo=1)
    controller = str(extra.get("a_star_controller", "backstepping"))
    search = None
    a_star = None
    start = time.perf_counter()
    with progress_bar(request.progress, scn.name, 2) as prog:
        task = prog.add_task(f"{scn.name}: A* search", total=2)
        if "amplitude" in extra:
            amplitude = _float(extra, "amplitude", 0.0, lo=0.0)
            note = f"amplitude given (extra.amplitude = {amplitude:g}): A* search skipped"
        else:
            ref = configs.get(controller) or first
            search = find_a_star(
                ref, controller=controller, a_min=a_min, a_max=a_max, rel_tol=rel_tol, coarse=coarse,
                per_round=per_round,
            )  # fmt: skip
            a_star = search.a_star
            if a_star is None:
                amplitude = fallback
                note = (
                    f"{controller} stayed stable for every A <= {a_max:g}: no A* exists in the range; "
                    f"both variants run at A = {fallback:g} instead"
                )
            else:
                amplitude = factor * a_star
                note = (
                    f"A* = {a_star:.5g} (bracket [{search.a_stable:.5g}, {a_star:.5g}], {controller}, "
                    f"seed {ref.sim.seed}); variants run at A = {factor:g} A* = {amplitude:.5g}"
                )
                if search.non_monotone:
                    note += "; stability is not monotone in A (a larger tested A was stable again)"
        prog.advance(task)
        prog.update(task, description=f"{scn.name}: simulate at A = {amplitude:.4g}")
        runs = {v: vary(cfg, uncertainty_overrides(cfg, amplitude)) for v, cfg in configs.items()}
        results = simulate_configs(request, runs)
        prog.advance(task)
    for res in results.values():
        res.metrics.update({"A_star": a_star, "amplitude": amplitude, "amplitude_factor": factor})
    extra_summary: dict[str, Any] = {
        "A_star": a_star,
        "amplitude": amplitude,
        "amplitude_factor": factor,
        "a_star_controller": controller,
        "note": note,
        "stable": {v: bool(r.metrics["stable"]) for v, r in results.items()},
        "wall_seconds": time.perf_counter() - start,
    }
    if search is not None:
        extra_summary["a_star_search"] = search.to_dict()
    summary = summarise(scn.name, results, extra_summary)
    if a_star is not None:
        a_text = f"A* = {a_star:.4g}"
    else:
        a_text = f"no A* for A <= {a_max:g}" if search is not None else "A* not searched"
    title = f"{scn.name} (A = {amplitude:.4g}, {a_text})"
    write_variant_outputs(request, results, summary, title)
    return ScenarioOutcome(scn.name, results=results, summary=summary, out=request.out)


# --------------------------------------------------------------------------- ch5-stability-map
@register_runner("stability_map")
def run_stability_map(request: RunRequest) -> ScenarioOutcome:
    """Stability over amplitude × frequency multiplier per variant; table and heat maps (SPEC 6.16)."""
    from ..analysis.stability import boundaries, stability_map
    from ..plots import maps

    scn = request.scenario
    configs = _configs(request)
    extra = dict(next(iter(configs.values())).extra)
    a_lo = _float(extra, "amplitude_min", 0.1, lo=0.0, lo_open=True)
    a_hi = _float(extra, "amplitude_max", 50.0, lo=a_lo, lo_open=True)
    n_amp = _int(extra, "n_amplitudes", 30, lo=2)
    mults = _floats(
        extra, "frequency_multipliers", [0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0], lo=0.0, lo_open=True
    )
    amplitudes = np.geomspace(a_lo, a_hi, n_amp).tolist()
    total = len(configs) * len(amplitudes) * len(mults)
    start = time.perf_counter()
    with progress_bar(request.progress, scn.name, total) as prog:
        task = prog.add_task(f"{scn.name}: {total} runs", total=total)
        table = stability_map(
            configs, amplitudes=amplitudes, multipliers=mults, on_chunk=lambda n: prog.advance(task, n)
        )
    wall = time.perf_counter() - start
    bounds = boundaries(table)
    per_variant: dict[str, Any] = {}
    for v in configs:
        own = table[table["controller"] == v]
        at_one = bounds[v].get("1")
        per_variant[v] = {
            "runs": len(own),
            "stable": int(own["stable"].sum()),
            "smallest_unstable_A_at_m1": at_one,
            "smallest_unstable_A_any_m": min((a for a in bounds[v].values() if a is not None), default=None),
        }
    summary = {
        "scenario": scn.name,
        "variants": per_variant,
        "boundaries": bounds,
        "amplitudes": amplitudes,
        "frequency_multipliers": mults,
        "runs": len(table),
        "wall_seconds": wall,
        "note": "boundary = smallest tested amplitude that was not stable at each frequency multiplier "
        "(None: every tested amplitude was stable)",
    }
    if request.out is not None:
        with staged_output(request.out) as tmp:
            table.to_parquet(tmp / "table.parquet", index=False)
            fig = tmp / "figures"
            for v in configs:
                title = f"{scn.name}: {v} (stable = ok and position error < 0.5 m over the last 10 s)"
                maps.stability_heatmap(table, v, fig / f"stability_{v}", title)
            maps.stability_boundaries(table, fig / "boundaries", f"{scn.name}: stability boundaries")
            write_json(tmp / "summary.json", summary)
    return ScenarioOutcome(scn.name, tables={"stability_map": table}, summary=summary, out=request.out)


# --------------------------------------------------------------------------- ch5-robustness-bound
def _disturbance_bound(cfg) -> float:
    dist = cfg.disturbance
    if dist.kind == "uniform":
        return float(max(dist.bound))
    if dist.kind == "constant":
        return float(max(abs(v) for v in dist.offset))
    return 0.0


@register_runner("robustness_bound")
def run_robustness_bound(request: RunRequest) -> ScenarioOutcome:
    """Theorem 5.2 (corrected) beside the simulated ``limsup ‖e‖`` (SPEC §1, thesis §5.3.1)."""
    import pandas as pd

    from ..analysis.robustness import bound_report, simulated_error_bound
    from ..analysis.stability import find_a_star, uncertainty_overrides, vary
    from ..quadrotor.simulate import simulate

    scn = request.scenario
    configs = _configs(request)
    variant, cfg = next(iter(configs.items()))
    extra = dict(cfg.extra)
    amplitudes = _floats(extra, "amplitudes", [0.0, 0.01, 0.1, 1.0], lo=0.0, lo_open=False)
    theta = _float(extra, "theta", 0.5, lo=0.0, lo_open=True, hi=1.0)
    q_weight = extra.get("Q", 1.0)
    mu = _same_on_axes(cfg.inner.mu, "mu")
    gamma = _same_on_axes(cfg.inner.gamma, "gamma")
    nominal = cfg.plant.params()._replace(**cfg.inner.nominal)
    zeta = _disturbance_bound(cfg)
    start = time.perf_counter()
    with progress_bar(request.progress, scn.name, 2) as prog:
        task = prog.add_task(f"{scn.name}: {len(amplitudes)} runs", total=2)
        runs = [vary(cfg, {**uncertainty_overrides(cfg, a), "sim.keep_timeseries": True}) for a in amplitudes]
        results = simulate(runs, [f"{variant}@A={a:g}" for a in amplitudes])
        prog.advance(task)
        prog.update(task, description=f"{scn.name}: stability threshold of {cfg.inner.controller}")
        tolerated = find_a_star(cfg, controller=cfg.inner.controller, rel_tol=0.01)
        prog.advance(task)
    nominal_report = bound_report(mu, gamma, Q=q_weight, theta=theta, disturbance_bound=zeta, params=nominal)
    cert = nominal_report.certified_amplitude
    rows = []
    for a, res in zip(amplitudes, results, strict=True):
        sim = simulated_error_bound(res.columns, nominal)
        rep = bound_report(
            mu,
            gamma,
            Q=q_weight,
            amplitude=a,
            omega_max=sim["omega_abs_max"],
            nu2d_max=sim["nu2d_max"],
            theta=theta,
            disturbance_bound=zeta,
            params=nominal,
        )
        rows.append(
            {
                "amplitude": a,
                "alpha_norm": rep.alpha_norm,
                "alpha_norm_realised": sim["alpha_norm_max"],
                "delta1_admissible": rep.delta1_admissible,
                "certified": rep.certified,
                "delta2": rep.delta2,
                "delta2_realised": sim["delta2_realised"],
                "lambda_M": rep.lambda_M,
                "kappa": rep.kappa,
                "b": rep.b,
                "b_thesis": rep.b_thesis,
                "limsup_e": sim["limsup_e"],
                "max_e": sim["max_e"],
                "omega_abs_max": sim["omega_abs_max"],
                "nu2d_max": sim["nu2d_max"],
                "status": res.status,
                "stable": bool(res.metrics["stable"]),
                "diverged_at": res.metrics["diverged_at"],
                "b_over_limsup_e": rep.b / sim["limsup_e"]
                if rep.b is not None and sim["limsup_e"] > 0
                else None,
            }
        )
    table = pd.DataFrame(rows)
    for c in ("alpha_norm", "kappa", "b", "b_thesis", "diverged_at", "b_over_limsup_e"):
        table[c] = table[c].astype(float)
    theorem = nominal_report.to_dict()
    summary = {
        "scenario": scn.name,
        "theorem": theorem,
        "certified_amplitude": nominal_report.certified_amplitude,
        "tolerated_amplitude": tolerated.a_star,
        "tolerated_search": tolerated.to_dict(),
        "rows": rows,
        "variants": {  # SPEC 6.14: run name -> its key numbers
            f"A={r['amplitude']:g}": {q: r[q] for q in ("status", "certified", "alpha_norm", "b", "limsup_e")}
            for r in rows
        },
        "note": (
            f"Theorem 5.2 (corrected) certifies relative amplitudes A < {cert:.4g} "
            f"(delta1 < {nominal_report.delta1_admissible:.4g} 1/s); "
            f"the simulated {cfg.inner.controller} loop "
            + (
                f"first loses stability at A = {tolerated.a_star:.4g}"
                if tolerated.a_star is not None
                else f"stays stable up to A = {tolerated.a_max:g}"
            )
        ),
        "wall_seconds": time.perf_counter() - start,
    }
    if request.out is not None:
        with staged_output(request.out) as tmp:
            table.to_parquet(tmp / "table.parquet", index=False)
            _plot_bound(table, summary, tmp / "figures" / "bound_vs_simulation", f"{scn.name}: Theorem 5.2")
            write_json(tmp / "summary.json", summary)
    return ScenarioOutcome(scn.name, tables={"bound": table}, summary=summary, out=request.out)


def _plot_bound(table, summary: dict[str, Any], path_stem: Path, title: str) -> list[Path]:
    """Corrected bound b, printed b and simulated limsup ‖e‖ against the amplitude (log-log)."""
    from ..plots._common import colour, figure, save_figure

    rows = table[table["amplitude"] > 0]
    with figure(figsize=(8.0, 5.5)) as fig:
        ax = fig.add_subplot()
        ax.plot(
            rows["amplitude"], rows["limsup_e"], marker="o", color=colour(0), label="simulated limsup ||e||"
        )
        cert = rows[rows["certified"]]
        ax.plot(cert["amplitude"], cert["b"], marker="s", color=colour(1), label="bound b (5.58, corrected)")
        ax.plot(
            cert["amplitude"],
            cert["b_thesis"],
            marker="^",
            linestyle=":",
            color=colour(3),
            label="b as printed (5.58, wrong)",
        )
        ax.axvline(
            summary["certified_amplitude"], color=colour(1), linestyle="--", label="largest certified A"
        )
        if summary["tolerated_amplitude"] is not None:
            ax.axvline(
                summary["tolerated_amplitude"],
                color=colour(0),
                linestyle="--",
                label="smallest A not stable (simulation)",
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("relative amplitude A of k_r(t), I_R(t) [-]")
        ax.set_ylabel("||e|| = ||(e1, e2)|| [rad, rad/s]")
        ax.legend(loc="best")
        fig.suptitle(title)
        return save_figure(fig, path_stem)


# --------------------------------------------------------------------------- ch5-k-sensitivity
K_METRICS = (
    "status",
    "pos_err_max_20_30",
    "pos_err_rms",
    "att_err_rms",
    "effort_tau",
    "tv_tau",
    "rotor_force_min",
    "rotor_force_max",
    "clipped_steps",
)


@register_runner("k_sensitivity")
def run_k_sensitivity(request: RunRequest) -> ScenarioOutcome:
    """Metrics with the plant's thrust coefficient k scaled (SPEC 6.1), consistent or mismatched."""
    import pandas as pd

    from ..analysis.stability import vary
    from ..quadrotor.simulate import metrics_from_row, run_kernel

    scn = request.scenario
    configs = _configs(request)
    extra = dict(next(iter(configs.values())).extra)
    factors = _floats(extra, "k_factors", [0.5, 1.0, 2.0], lo=0.0, lo_open=True)
    assumptions = extra.get("assumptions", ["consistent", "mismatched"])
    if (
        not isinstance(assumptions, list)
        or not assumptions
        or any(a not in ("consistent", "mismatched") for a in assumptions)
    ):
        raise ConfigError(
            f"extra.assumptions: a non-empty list of consistent, mismatched (got {assumptions!r})"
        )
    runs, meta = [], []
    for v, cfg in configs.items():
        k0 = cfg.inner.nominal.get("k", cfg.plant.k)
        for f in factors:
            for assumption in assumptions:
                if f == 1.0 and assumption == "mismatched" and "consistent" in assumptions:
                    continue  # identical to the consistent baseline
                ov: dict[str, Any] = {"plant.k": cfg.plant.k * f, "sim.keep_timeseries": False}
                ov["inner.nominal.k"] = k0 if assumption == "mismatched" else k0 * f
                run = vary(cfg, ov)
                runs.append(run)
                p = run.plant.params()
                meta.append(
                    {
                        "variant": v,
                        "controller": run.inner.controller,
                        "k_factor": f,
                        "k": p.k,
                        "assumption": assumption if f != 1.0 else "baseline",
                        "d_y": p.d_y,
                        "hover_rotor_speed": math.sqrt(p.m * p.g / (4.0 * p.k)),
                    }
                )
    start = time.perf_counter()
    with progress_bar(request.progress, scn.name, 1) as prog:
        task = prog.add_task(f"{scn.name}: {len(runs)} runs", total=1)
        out = run_kernel(runs, keep_timeseries=False)
        prog.advance(task)
    rows = []
    for m, cfg, row in zip(meta, runs, out.metrics, strict=True):
        met = metrics_from_row(row, cfg)
        rows.append({**m, **{k: met.get(k) for k in K_METRICS}})
    table = pd.DataFrame(rows)
    table["pos_err_max_20_30"] = table["pos_err_max_20_30"].astype(float)
    base = table[table["assumption"] == "baseline"].set_index("variant")["pos_err_max_20_30"]
    table["pos_err_max_20_30_change"] = table["pos_err_max_20_30"] / table["variant"].map(base) - 1.0
    records = table.to_dict("records")
    labels = [f"{r['variant']} {r['assumption']} {r['k_factor']:g}k" for r in records]
    quantities = (
        "status",
        "pos_err_max_20_30",
        "pos_err_max_20_30_change",
        "rotor_force_max",
        "hover_rotor_speed",
    )
    variants = {lab: {q: r[q] for q in quantities} for lab, r in zip(labels, records, strict=True)}
    summary = {
        "scenario": scn.name,
        "variants": variants,
        "rows": records,
        "max_abs_change_pos_err_max_20_30": (
            float(np.abs(table["pos_err_max_20_30_change"]).max())
            if table["pos_err_max_20_30"].notna().any()
            else None
        ),
        "wall_seconds": time.perf_counter() - start,
    }
    if request.out is not None:
        with staged_output(request.out) as tmp:
            table.to_parquet(tmp / "table.parquet", index=False)
            _plot_k(table, tmp / "figures" / "k_sensitivity", f"{scn.name}: assumed thrust coefficient k")
            write_json(tmp / "summary.json", summary)
    return ScenarioOutcome(scn.name, tables={"k_sensitivity": table}, summary=summary, out=request.out)


def _plot_k(table, path_stem: Path, title: str) -> list[Path]:
    """Maximum position error over t in [20, 30] s against k / k_default, per controller and assumption."""
    from ..plots._common import colour, figure, save_figure

    with figure(figsize=(7.5, 5.0)) as fig:
        ax = fig.add_subplot()
        for i, variant in enumerate(dict.fromkeys(table["variant"])):
            own = table[table["variant"] == variant]
            baseline = own[own["assumption"] == "baseline"]
            for assumption, style in (("consistent", "-"), ("mismatched", "--")):
                rows = _concat(own[own["assumption"] == assumption], baseline).sort_values("k_factor")
                if len(rows) > len(baseline):
                    ax.plot(
                        rows["k_factor"],
                        rows["pos_err_max_20_30"],
                        marker="o",
                        linestyle=style,
                        color=colour(i),
                        label=f"{variant}, {assumption}",
                    )
        ax.set_xscale("log", base=2)
        ax.set_xlabel("plant thrust coefficient k / 3.13e-5 [-]")
        ax.set_ylabel("max position error, t in [20, 30] s [m]")
        ax.legend(loc="best")
        fig.suptitle(title)
        return save_figure(fig, path_stem)


def _concat(a, b):
    """Concatenate two frames (pandas imported lazily)."""
    import pandas as pd

    return pd.concat([a, b], ignore_index=True)
