"""Chapter 5 robustness runners: ``uncertain``, ``stability_map``, ``robustness_bound``, ``k_sensitivity``.

``uncertain`` (``ch5-uncertain-below``, ``ch5-uncertain-above``)
    Finds ``A*`` (the smallest relative amplitude at which backstepping is not stable, thesis
    5.4.2) by bisection to 1 % (:func:`~iicontrol.analysis.stability.find_a_star`), then runs
    every variant at ``A = amplitude_factor · A*`` with time series and writes the variant
    directories and the ``chapter5_uncertain`` figures. ``A_star`` is recorded in every
    ``metrics.json``, in ``summary.json`` (with the whole search) and in the figure titles. If
    backstepping is stable for every ``A ≤ a_max``, the variants run at ``fallback_amplitude``
    and the output says so.
``stability_map`` (``ch5-stability-map``)
    Amplitude (log-spaced) × frequency multiplier for every variant (controller), one batch
    element per point: ``DIR/table.parquet``, one heat map per controller and the boundaries.
``robustness_bound`` (``ch5-robustness-bound``)
    Theorem 5.2 as corrected (docs/errata.md, chapter 5) beside the simulated ``limsup ‖e‖``
    of the I&I loop: ``DIR/table.parquet``, ``DIR/figures/bound_vs_simulation``.
``k_sensitivity`` (``ch5-k-sensitivity``)
    ``ch5-nominal`` metrics with the assumed thrust coefficient ``k`` scaled.

Settings live in the table named after the runner (``[uncertain]``, ``[stability_map]``, ...,
:mod:`iicontrol.scenarios.runner_options`; ``--set uncertain.a_max=20``), checked when the
scenario is loaded.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..io import staged_output, write_json
from .common import (
    RunRequest,
    ScenarioOutcome,
    progress_bar,
    simulate_configs,
    summarise,
    validate_variants,
    write_variant_outputs,
)


def _same_on_axes(values: list[float], name: str) -> float:
    if max(values) - min(values) > 1e-12 * max(1.0, abs(max(values))):
        raise ConfigError(
            f"inner.{name}: Theorem 5.2 is evaluated per axis with one gain; "
            f"give the same {name} on every axis"
        )
    return float(values[0])


# --------------------------------------------------------------------------- ch5-uncertain-below/above
def run_uncertain(request: RunRequest) -> ScenarioOutcome:
    """Find ``A*`` by bisection, then run every variant at ``amplitude_factor · A*`` (thesis 5.4.2)."""
    from ..analysis.stability import find_a_star, uncertainty_overrides, vary

    scn = request.scenario
    opts = request.options()
    configs = validate_variants(request)
    first = next(iter(configs.values()))
    factor, a_max, controller = opts.amplitude_factor, opts.a_max, opts.a_star_controller
    fallback = opts.fallback
    search = None
    a_star = None
    start = time.perf_counter()
    with progress_bar(request.progress, scn.name, 2) as prog:
        task = prog.add_task(f"{scn.name}: A* search", total=2)
        if opts.amplitude is not None:
            amplitude = opts.amplitude
            note = f"amplitude given (uncertain.amplitude = {amplitude:g}): A* search skipped"
        else:
            ref = configs.get(controller) or first
            search = find_a_star(
                ref, controller=controller, a_min=opts.a_min, a_max=a_max, rel_tol=opts.rel_tol,
                coarse=opts.coarse, per_round=opts.per_round,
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
def run_stability_map(request: RunRequest) -> ScenarioOutcome:
    """Stability over amplitude × frequency multiplier per variant; table and heat maps (thesis 5.4.2)."""
    from ..analysis.stability import boundaries, map_counts, stability_map
    from ..plots import maps

    scn = request.scenario
    opts = request.options()
    configs = validate_variants(request)
    mults = list(opts.frequency_multipliers)
    amplitudes = np.geomspace(opts.amplitude_min, opts.amplitude_max, opts.n_amplitudes).tolist()
    total = len(configs) * len(amplitudes) * len(mults)
    start = time.perf_counter()
    with progress_bar(request.progress, scn.name, total) as prog:
        task = prog.add_task(f"{scn.name}: {total} runs", total=total)
        table = stability_map(
            configs, amplitudes=amplitudes, multipliers=mults, on_chunk=lambda n: prog.advance(task, n)
        )
    wall = time.perf_counter() - start
    bounds = boundaries(table)
    counts = map_counts(table)
    per_variant: dict[str, Any] = {v: counts[v] for v in configs}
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
        with staged_output(request.out, force=request.force) as tmp:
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


def run_robustness_bound(request: RunRequest) -> ScenarioOutcome:
    """Theorem 5.2 (corrected, thesis 5.3.1) beside the simulated ``limsup ‖e‖``."""
    import pandas as pd

    from ..analysis.robustness import bound_report, simulated_error_bound
    from ..analysis.stability import find_a_star, uncertainty_overrides, vary
    from ..plots import maps
    from ..quadrotor.simulate import simulate

    scn = request.scenario
    opts = request.options()
    configs = validate_variants(request)
    variant, cfg = next(iter(configs.items()))
    amplitudes = list(opts.amplitudes)
    theta = opts.theta
    q_weight = opts.Q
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
        "variants": {  # run name -> its key numbers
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
        with staged_output(request.out, force=request.force) as tmp:
            table.to_parquet(tmp / "table.parquet", index=False)
            maps.bound_vs_simulation(
                table, summary["certified_amplitude"], summary["tolerated_amplitude"],
                tmp / "figures" / "bound_vs_simulation", f"{scn.name}: Theorem 5.2",
            )  # fmt: skip
            write_json(tmp / "summary.json", summary)
    return ScenarioOutcome(scn.name, tables={"bound": table}, summary=summary, out=request.out)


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


def run_k_sensitivity(request: RunRequest) -> ScenarioOutcome:
    """Metrics with the plant's thrust coefficient k scaled (the thesis gives no k), consistent or mismatched."""
    import pandas as pd

    from ..analysis.stability import vary
    from ..plots import maps
    from ..quadrotor.simulate import metrics_from_row, run_kernel

    scn = request.scenario
    opts = request.options()
    configs = validate_variants(request)
    factors = list(opts.k_factors)
    assumptions = list(opts.assumptions)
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
        with staged_output(request.out, force=request.force) as tmp:
            table.to_parquet(tmp / "table.parquet", index=False)
            maps.k_sensitivity(table, tmp / "figures" / "k_sensitivity", f"{scn.name}: assumed thrust coefficient k")
            write_json(tmp / "summary.json", summary)
    return ScenarioOutcome(scn.name, tables={"k_sensitivity": table}, summary=summary, out=request.out)
