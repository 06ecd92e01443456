"""Runner ``adaptive`` of ``ch7-adaptive``: I&I adaptive vs L1 adaptive attitude control (thesis 7.3).

Runs the scenario's variants (same step size and the same random parameter and
disturbance realisation for all), then adds to each variant's ``metrics.json``:

* ``estimates_final``: the estimates the control law uses, at the final time, by
  documented name (:data:`ESTIMATE_NAMES`):

  - ``ii-adaptive`` (thesis chapter 7, I&I adaptive law): ``k_r_p``, ``k_r_q``, ``k_r_r`` = ``θ̂_kr,a + β_kr,a``
    (N·m·s, per-axis rotational drag) and ``d_p``, ``d_q``, ``d_r`` = ``θ̂_d,a + β_d,a``
    (rad/s², per-axis bias);
  - ``l1-adaptive`` (thesis chapter 7, L1 adaptive law): ``theta_p``, ``theta_q``, ``theta_r`` (1/s, the
    state-proportional estimate θ̂) and ``sigma_p``, ``sigma_q``, ``sigma_r`` (rad/s², σ̂);

* ``true_final``: the true value where one exists: ``k_r_{p,q,r}`` (the plant's k_r(t)
  at the final time) for ``ii-adaptive``. The bias ``d_a`` lumps the disturbance,
  the uncompensated ΔI_R term and drag variation, and L1's θ, σ are not unique, so
  they have no true value and are absent;
* ``estimate_err_rms_after_10``: RMS over ``t >= 10 s`` of estimate − true (``ii-adaptive``);
* ``tau_max``: peak ``|τ_i|`` over the run and axes, N·m (thesis 7.3: "5 N·m" in the
  non-zero-initial-condition transient);
* L1 variants: ``l1_condition`` = ``‖G‖_L1 · L`` (thesis (7.21)-(7.22)) from
  :func:`iicontrol.quadrotor.l1_condition.l1_condition_for` with the variant's ``a``,
  ``k``, nominal inertias, the k_r and I_R intervals its uncertainty allows, and the
  documented rate set ``‖ν2‖∞ <= adaptive.l1_rate_bound``, ``|Ω| <= adaptive.l1_omega_max``;
  ``l1_check`` holds the details and whether the run stayed inside that set;
  ``pred_err_max`` is the largest predictor error ``|x̂ − x|`` (rad/s).

``summary.json["claims"]`` measures the thesis's "L1 gives the smoother control
signal" (total variation ``tv_tau``) at the thesis-style tuning, at equal
attitude-error bandwidth (``l1-adaptive-matched``) and from the offset start, plus a
metrics-only sweep of the L1 adaptation gain Γ (``adaptive.l1_gamma_sweep``):
``verdict_at_shipped_tuning`` covers the variants, ``verdict`` all comparisons.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..quadrotor.l1_condition import l1_condition_for
from ..scenarios.runner_options import AdaptiveSection
from .common import (
    RunRequest,
    ScenarioOutcome,
    simulate_configs,
    summarise,
    validate_variants,
    write_variant_outputs,
)

#: Documented names of ``estimates_final`` per controller -> the time-series column each is read from.
ESTIMATE_NAMES: dict[str, dict[str, str]] = {
    "ii-adaptive": {
        "k_r_p": "k_r_p_hat", "k_r_q": "k_r_q_hat", "k_r_r": "k_r_r_hat",
        "d_p": "d_p_hat", "d_q": "d_q_hat", "d_r": "d_r_hat",
    },
    "l1-adaptive": {
        "theta_p": "theta_p_hat", "theta_q": "theta_q_hat", "theta_r": "theta_r_hat",
        "sigma_p": "sigma_p_hat", "sigma_q": "sigma_q_hat", "sigma_r": "sigma_r_hat",
    },
}  # fmt: skip

#: Estimates with a true value: estimate name -> ``*_true`` column.
TRUE_NAMES: dict[str, dict[str, str]] = {
    "ii-adaptive": {"k_r_p": "k_r_p_true", "k_r_q": "k_r_q_true", "k_r_r": "k_r_r_true"},
}

#: Smoothness comparisons of the claim: (I&I variant, L1 variant, label).
SMOOTHNESS_PAIRS = (
    ("ii-adaptive", "l1-adaptive", "thesis-style tuning"),
    ("ii-adaptive", "l1-adaptive-matched", "equal attitude-error poles (-8, -20)"),
    ("ii-adaptive-offset", "l1-adaptive-offset", "non-zero initial conditions (0.5 m, 0.2 rad)"),
)
CLAIM_TEXT = "L1 adaptive control gives a smoother control signal than I&I adaptive control (thesis 7.3, 7.4)"


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values**2))) if values.size else math.nan


def adaptive_metrics(result, cfg, opts: AdaptiveSection | None = None) -> dict[str, Any]:
    """Compute the chapter 7 metrics of one run (module docstring); needs the run's time series.

    Args:
        result: The run's :class:`~iicontrol.sim.result.Result`.
        cfg: Its validated configuration.
        opts: The ``[adaptive]`` settings (the rate set of the L1 condition; default settings when None).

    """
    ctrl = cfg.inner.controller
    cols = result.columns
    out: dict[str, Any] = {}
    if "tau_p" in cols and len(cols["tau_p"]):
        out["tau_max"] = float(max(np.nanmax(np.abs(cols[c])) for c in ("tau_p", "tau_q", "tau_r")))
    names = ESTIMATE_NAMES.get(ctrl)
    if names and all(c in cols and len(cols[c]) for c in names.values()):
        out["estimates_final"] = {n: float(cols[c][-1]) for n, c in names.items()}
        truth = TRUE_NAMES.get(ctrl, {})
        if truth and all(c in cols for c in truth.values()):
            out["true_final"] = {n: float(cols[c][-1]) for n, c in truth.items()}
            late = cols["t"] >= 10.0 - 1e-9
            out["estimate_err_rms_after_10"] = {
                n: _rms(cols[names[n]][late] - cols[c][late]) for n, c in truth.items()
            }
    if ctrl == "l1-adaptive":
        opts = opts if opts is not None else AdaptiveSection()
        cond = l1_condition_for(cfg, rho=opts.l1_rate_bound, omega_max=opts.l1_omega_max)
        out["l1_condition"] = cond["product"]
        check = {
            k: cond[k]
            for k in ("norm", "norms", "bandwidths", "L", "rho", "Omega_max", "a", "k", "satisfied")
        }
        check.update(k_r_interval=cond["k_r_interval"], I_R_interval=cond["I_R_interval"])
        if all(c in cols for c in ("p", "q", "r", "Omega")) and len(cols["p"]):
            rate_max = float(max(np.nanmax(np.abs(cols[c])) for c in ("p", "q", "r")))
            omega_seen = float(np.nanmax(np.abs(cols["Omega"])))
            check.update(
                rate_max_observed=rate_max,
                Omega_max_observed=omega_seen,
                within_rate_set=bool(rate_max <= cond["rho"] and omega_seen <= cond["Omega_max"]),
            )
        out["l1_check"] = check
        if all(f"pred_err_{a}" in cols for a in "pqr") and len(cols["pred_err_p"]):
            out["pred_err_max"] = float(max(np.nanmax(np.abs(cols[f"pred_err_{a}"])) for a in "pqr"))
    return out


def gamma_sensitivity(
    request: RunRequest, results: dict[str, Any], opts: AdaptiveSection
) -> list[dict[str, Any]]:
    """``tv_tau`` of ``l1-adaptive`` over the adaptation gains ``adaptive.l1_gamma_sweep`` (metrics-only batch).

    A large Γ puts the fast content of σ̂ into the control (filtered only by C(s)), so
    the smoothness comparison depends on Γ; each row says whether L1 is still smoother
    than ``ii-adaptive``. Empty when either variant was not run.
    """
    if "l1-adaptive" not in results or "ii-adaptive" not in results:
        return []
    from ..quadrotor.simulate import metrics_from_row, run_kernel

    scn = request.scenario
    gammas = list(opts.l1_gamma_sweep)
    if not gammas:
        return []
    cfgs = [scn.validate("l1-adaptive", {**request.overrides, "inner.Gamma": float(g)}) for g in gammas]
    out = run_kernel(cfgs, keep_timeseries=False)
    tv_ii = results["ii-adaptive"].metrics["tv_tau"]
    rows = []
    for g, cfg, met in zip(gammas, cfgs, out.metrics, strict=True):
        m = metrics_from_row(met, cfg)
        rows.append(
            {
                "Gamma": float(g),
                "status": m["status"],
                "tv_tau": m["tv_tau"],
                "effort_tau": m["effort_tau"],
                "att_err_rms": m.get("att_err_rms"),
                "pos_err_max_20_30": m.get("pos_err_max_20_30"),
                "smoother_than_ii_adaptive": bool(m["status"] == "ok" and m["tv_tau"] < tv_ii),
            }
        )
    return rows


def smoothness_claim(
    results: dict[str, Any], sensitivity: list[dict[str, Any]] | None = None
) -> dict[str, Any] | None:
    """Build the ``claims`` entry for "L1 is smoother" from ``tv_tau`` of the variant pairs run."""
    comparisons = []
    for ii_name, l1_name, label in SMOOTHNESS_PAIRS:
        if ii_name not in results or l1_name not in results:
            continue
        a, b = results[ii_name].metrics, results[l1_name].metrics
        if a.get("status") != "ok" or b.get("status") != "ok":
            comparisons.append({"comparison": label, "ii": ii_name, "l1": l1_name, "holds": None})
            continue
        comparisons.append(
            {
                "comparison": label,
                "ii": ii_name,
                "l1": l1_name,
                "tv_tau_ii": a["tv_tau"],
                "tv_tau_l1": b["tv_tau"],
                "tv_ratio_ii_over_l1": a["tv_tau"] / b["tv_tau"] if b["tv_tau"] > 0 else math.inf,
                "effort_tau_ii": a["effort_tau"],
                "effort_tau_l1": b["effort_tau"],
                "claimed": {"run": l1_name, "value": b["tv_tau"]},
                "versus": {"run": ii_name, "value": a["tv_tau"]},
                "holds": bool(b["tv_tau"] < a["tv_tau"]),
            }
        )
    decided = [c["holds"] for c in comparisons if c["holds"] is not None]
    if not decided:
        return None
    verdict = "confirmed" if all(decided) else "refuted" if not any(decided) else "depends on tuning"
    entry = {
        "id": "ch7-l1-smoother",
        "claim": CLAIM_TEXT,
        "thesis": "7.3-7.4, Figs 7.6, 7.11",
        "metric": "tv_tau",
        "better": "lower",
        "measure": "total variation of the applied torque tv_tau = sum ||tau(t_n+1) - tau(t_n)|| (N m)",
        "comparisons": comparisons,
        "verdict": verdict,
    }
    entry["verdict_at_shipped_tuning"] = verdict
    if sensitivity:
        entry["sensitivity_Gamma"] = sensitivity
        shipped = sensitivity_gamma_shipped(results)
        tv_ii = results["ii-adaptive"].metrics["tv_tau"]
        for r in sensitivity:
            if r["Gamma"] != shipped:
                comparisons.append(
                    {
                        "comparison": f"L1 adaptation gain Gamma = {r['Gamma']:g} (metrics-only run)",
                        "claimed": {"run": f"l1-adaptive, Gamma = {r['Gamma']:g}", "value": r["tv_tau"]},
                        "versus": {"run": "ii-adaptive", "value": tv_ii},
                        "holds": r["smoother_than_ii_adaptive"],
                    }
                )
        flips = [r["Gamma"] for r in sensitivity if not r["smoother_than_ii_adaptive"]]
        holds = [r["Gamma"] for r in sensitivity if r["smoother_than_ii_adaptive"]]
        if flips and verdict == "confirmed":
            entry["verdict"] = "depends on tuning"
        elif holds and verdict == "refuted":
            entry["verdict"] = "depends on tuning"
        entry["note"] = (
            f"L1's torque is rougher than I&I adaptive's at Gamma = {flips} (shipped Gamma = "
            f"{shipped:g}): a large adaptation gain passes the fast content of "
            "sigma_hat through C(s) into the torque."
            if flips
            else "L1 stays smoother over the whole Gamma sweep."
        )
    return entry


def sensitivity_gamma_shipped(results: dict[str, Any]) -> float:
    """Return the adaptation gain Γ of the ``l1-adaptive`` run (NaN when absent)."""
    res = results.get("l1-adaptive")
    return float(res.config["inner"]["Gamma"]) if res is not None else math.nan


def run_adaptive(request: RunRequest) -> ScenarioOutcome:
    """Run ``ch7-adaptive``: every requested variant with figures, chapter 7 metrics and the claim."""
    scn = request.scenario
    start = time.perf_counter()
    opts = request.options()
    configs = validate_variants(request)
    dts = {cfg.sim.dt for cfg in configs.values()}
    if len(dts) > 1:
        raise ConfigError(f"sim.dt: every variant of {scn.name} must use the same step, got {sorted(dts)}")
    results = simulate_configs(request, configs)
    for name, res in results.items():
        res.metrics.update(adaptive_metrics(res, configs[name], opts))
    extra: dict[str, Any] = {"dt": dts.pop()}
    claim = smoothness_claim(results, gamma_sensitivity(request, results, opts))
    if claim is not None:
        extra["claims"] = [claim]
    for name, res in results.items():
        for key in ("tau_max", "estimates_final", "true_final", "pred_err_max"):
            if key in res.metrics:
                extra.setdefault("adaptive", {}).setdefault(name, {})[key] = res.metrics[key]
    extra["compute_seconds"] = time.perf_counter() - start
    summary = summarise(scn.name, results, extra)
    write_variant_outputs(request, results, summary, scn.name)
    return ScenarioOutcome(scn.name, results=results, summary=summary, out=request.out)


# --------------------------------------------------------------------------- iicontrol l1-check
def _positive_option(name: str, value: float | None) -> float | None:
    if value is None:
        return None
    if not (value > 0 and value < float("inf")):
        raise ConfigError(f"{name}: must be a finite number > 0, got {value!r}")
    return float(value)


def l1_check(
    scenario: str = "ch7-adaptive",
    *,
    variant: str | None = None,
    overrides: dict[str, Any] | None = None,
    rho: float | None = None,
    omega_max: float | None = None,
) -> dict[str, dict[str, Any]]:
    """Evaluate the L1 design condition for every ``l1-adaptive`` variant of ``scenario``.

    Quadrotor: ``‖G‖_L1 L < 1`` of thesis (7.21)-(7.22) over ``‖ν2‖∞ <= ρ``, ``|Ω| <= Ω_max``;
    drilling: ``max_ω ‖G_ω‖_L1 Σθmax,i < 1`` of thesis (8.29) over the range of the true ω = θ4.

    Args:
        scenario: Scenario name or TOML path (quadrotor or drilling).
        variant: Only this variant.
        overrides: Dotted-key overrides (``{"inner.k": 4}``).
        rho: Quadrotor rate bound ρ, rad/s (default ``adaptive.l1_rate_bound``, else 3).
        omega_max: Quadrotor bound on ``|Ω|``, rad/s (default ``adaptive.l1_omega_max``, else 400).

    Returns:
        Variant name -> result dict (``product``, ``satisfied`` and the details of
        :func:`~iicontrol.quadrotor.l1_condition.quadrotor_l1_condition` or
        :func:`~iicontrol.drilling.l1_condition.drilling_l1_condition`).

    Raises:
        ConfigError: On bad input or when no variant uses ``l1-adaptive``.

    """
    from ..scenarios.registry import load_scenario

    rho = _positive_option("--rho", rho)
    omega_max = _positive_option("--omega-max", omega_max)
    scn = load_scenario(scenario)
    settings = scn.options(overrides) if scn.runner == "adaptive" else AdaptiveSection()
    names = [variant] if variant is not None else scn.variant_names()
    out: dict[str, dict[str, Any]] = {}
    for name in names:
        cfg = scn.validate(name, overrides or {})
        if cfg.inner.controller != "l1-adaptive":
            continue
        if scn.plant == "drilling":
            from ..drilling.l1_condition import drilling_l1_condition

            inner = cfg.inner
            res = drilling_l1_condition(a_m=inner.a_m, k=inner.k, cf_formula=cfg.plant.cf_formula)
            out[name] = {"plant": "drilling", **res}
        else:
            cond = l1_condition_for(
                cfg,
                rho=settings.l1_rate_bound if rho is None else rho,
                omega_max=settings.l1_omega_max if omega_max is None else omega_max,
            )
            out[name] = {"plant": "quadrotor", **cond}
    if not out:
        if variant is not None:
            which = f"variant {variant!r} of {scn.name} does not use"
        else:
            which = f"no variant of {scn.name} uses"
        raise ConfigError(
            f"l1-check: {which} inner.controller = 'l1-adaptive' (try ch7-adaptive or a ch8-l1-* scenario)"
        )
    return out
