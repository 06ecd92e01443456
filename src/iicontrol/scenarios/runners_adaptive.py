"""Runner ``adaptive`` of ``ch7-adaptive``: I&I adaptive vs L1 adaptive attitude control (thesis 7.3).

Runs the scenario's variants (same step size and the same random parameter and
disturbance realisation for all), then adds to each variant's ``metrics.json``:

* ``estimates_final``: the estimates the control law uses, at the final time, by
  documented name (:data:`ESTIMATE_NAMES`):

  - ``ii-adaptive`` (SPEC 3.8): ``k_r_p``, ``k_r_q``, ``k_r_r`` = ``θ̂_kr,a + β_kr,a``
    (N·m·s, per-axis rotational drag) and ``d_p``, ``d_q``, ``d_r`` = ``θ̂_d,a + β_d,a``
    (rad/s², per-axis bias);
  - ``l1-adaptive`` (SPEC 3.9): ``theta_p``, ``theta_q``, ``theta_r`` (1/s, the
    state-proportional estimate θ̂) and ``sigma_p``, ``sigma_q``, ``sigma_r`` (rad/s², σ̂);

* ``true_final``: the true value where one exists: ``k_r_{p,q,r}`` (the plant's k_r(t)
  at the final time) for ``ii-adaptive``. The bias ``d_a`` lumps the disturbance,
  the uncompensated ΔI_R term and drag variation, and L1's θ, σ are not unique, so
  they have no true value and are absent;
* ``estimate_err_rms_after_10``: RMS over ``t >= 10 s`` of estimate − true (``ii-adaptive``);
* ``tau_max``: peak ``|τ_i|`` over the run and axes, N·m (thesis 7.3: "5 N·m" in the
  non-zero-initial-condition transient);
* L1 variants: ``l1_condition`` = ``‖G‖_L1 · L`` (SPEC 3.9, F16) from
  :func:`iicontrol.adaptive.l1_norm.quadrotor_l1_condition` with the variant's ``a``,
  ``k``, nominal inertias, the k_r and I_R intervals its uncertainty allows, and the
  documented rate set ``‖ν2‖∞ <= extra.l1_rate_bound``, ``|Ω| <= extra.l1_omega_max``;
  ``l1_check`` holds the details and whether the run stayed inside that set;
  ``pred_err_max`` is the largest predictor error ``|x̂ − x|`` (rad/s).

``summary.json["claims"]`` measures the thesis's "L1 gives the smoother control
signal" (total variation ``tv_tau``, SPEC 6.9) at the thesis-style tuning, at equal
attitude-error bandwidth (``l1-adaptive-matched``) and from the offset start, plus a
metrics-only sweep of the L1 adaptation gain Γ (``extra.l1_gamma_sweep``):
``verdict_at_shipped_tuning`` covers the variants, ``verdict`` all comparisons.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError
from ..io import ensure_writable_parent
from .registry import RunRequest, register_runner
from .runners import ScenarioOutcome, simulate_configs, summarise, write_variant_outputs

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
GAUSS_CLIP = 3.0  # |w| <= 3 in the bounded Gaussian process (SPEC section 2, scenarios/signals.py)


def _extra_positive(cfg, key: str, default: float) -> float:
    value = cfg.extra.get(key, default)
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, float))
        or not (value > 0 and math.isfinite(value))
    ):
        raise ConfigError(f"extra.{key}: must be a finite number > 0, got {value!r}")
    return float(value)


def parameter_interval(cfg, name: str) -> tuple[float, float]:
    """Range ``[lo, hi]`` the true plant parameter ``name`` can take under ``cfg``'s uncertainty.

    sine: ``p0 (1 ± A)`` (relative) or ``p0 ± A``; gauss: amplitude times the clip
    bound 3 (the process is a convex combination of clipped samples); offset: the
    shifted value; none: ``p0``. Negative lower ends are clipped to 0.
    """
    p0 = float(getattr(cfg.plant, name))
    unc = cfg.uncertainty.get(name)
    if unc is None or unc.kind == "none":
        return p0, p0
    if unc.kind == "sine":
        dev = abs(unc.amplitude)
    elif unc.kind == "gauss":
        dev = GAUSS_CLIP * abs(unc.amplitude)
    else:
        v = p0 * (1.0 + unc.amplitude) if unc.relative else p0 + unc.amplitude
        return max(v, 0.0), max(v, 0.0)
    span = p0 * dev if unc.relative else dev
    return max(p0 - span, 0.0), p0 + span


def l1_condition_for(cfg, *, rho: float | None = None, omega_max: float | None = None) -> dict[str, Any]:
    """Evaluate the quadrotor L1 design condition ``‖G‖_L1 L < 1`` for the gains of ``cfg`` (SPEC 3.9, F16).

    Args:
        cfg: Validated quadrotor configuration (any controller; the L1 gains are read).
        rho: Rate bound ρ (rad/s); default ``extra.l1_rate_bound`` or 3.
        omega_max: Bound on ``|Ω|`` (rad/s); default ``extra.l1_omega_max`` or 400.

    Returns:
        The dict of :func:`~iicontrol.adaptive.l1_norm.quadrotor_l1_condition` for the
        axis pole ``a`` that gives the largest product (all equal in the shipped scenario),
        plus ``a``, ``k``, ``k_r_interval`` and ``I_R_interval``.

    """
    from ..adaptive.l1_norm import quadrotor_l1_condition

    rho = _extra_positive(cfg, "l1_rate_bound", 3.0) if rho is None else rho
    omega_max = _extra_positive(cfg, "l1_omega_max", 400.0) if omega_max is None else omega_max
    nominal = cfg.plant.params()._replace(**cfg.inner.nominal)
    inertia = (nominal.I_x, nominal.I_y, nominal.I_z)
    k_r = parameter_interval(cfg, "k_r")
    i_r = parameter_interval(cfg, "I_R")
    best: dict[str, Any] | None = None
    for a in sorted(set(cfg.inner.a)):
        cond = quadrotor_l1_condition(
            a=a, k=cfg.inner.k, inertia=inertia, k_r=k_r, I_R=i_r, rho=rho, Omega_max=omega_max
        )
        if best is None or cond["product"] > best["product"]:
            best = {**cond, "a": a}
    assert best is not None  # inner.a always has three entries
    return {**best, "k": cfg.inner.k, "k_r_interval": list(k_r), "I_R_interval": list(i_r)}


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(values**2))) if values.size else math.nan


def adaptive_metrics(result, cfg) -> dict[str, Any]:
    """Compute the chapter 7 metrics of one run (module docstring); needs the run's time series."""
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
        cond = l1_condition_for(cfg)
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


def gamma_sensitivity(request: RunRequest, results: dict[str, Any]) -> list[dict[str, Any]]:
    """``tv_tau`` of ``l1-adaptive`` over the adaptation gains ``extra.l1_gamma_sweep`` (metrics-only batch).

    A large Γ puts the fast content of σ̂ into the control (filtered only by C(s)), so
    the smoothness comparison depends on Γ; each row says whether L1 is still smoother
    than ``ii-adaptive``. Empty when either variant was not run.
    """
    if "l1-adaptive" not in results or "ii-adaptive" not in results:
        return []
    from ..quadrotor.simulate import metrics_from_row, run_kernel

    scn = request.scenario
    base = scn.validate("l1-adaptive", request.overrides)
    gammas = base.extra.get("l1_gamma_sweep", [1e3, 1e4, 1e5, 1e6])
    if not isinstance(gammas, list) or any(
        isinstance(g, bool) or not isinstance(g, (int, float)) or not (g > 0 and math.isfinite(g))
        for g in gammas
    ):
        raise ConfigError(f"extra.l1_gamma_sweep: must be a list of finite numbers > 0, got {gammas!r}")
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


@register_runner("adaptive")
def run_adaptive(request: RunRequest) -> ScenarioOutcome:
    """Run ``ch7-adaptive``: every requested variant with figures, chapter 7 metrics and the claim."""
    scn = request.scenario
    start = time.perf_counter()
    configs = {v: scn.validate(v, request.overrides) for v in request.variants}
    dts = {cfg.sim.dt for cfg in configs.values()}
    if len(dts) > 1:
        raise ConfigError(f"sim.dt: every variant of {scn.name} must use the same step, got {sorted(dts)}")
    for name, cfg in configs.items():
        if cfg.inner.controller == "l1-adaptive":
            l1_condition_for(cfg)  # validates extra.l1_rate_bound / l1_omega_max before simulating
        del name
    if request.out is not None:
        ensure_writable_parent(Path(request.out))
    results = simulate_configs(request, configs)
    for name, res in results.items():
        res.metrics.update(adaptive_metrics(res, configs[name]))
    extra: dict[str, Any] = {"dt": dts.pop()}
    claim = smoothness_claim(results, gamma_sensitivity(request, results))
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
