"""Figures of the drilling scenarios (thesis Figs. 8.2-8.8), matplotlib Agg, PNG + SVG.

Each figure type is one function of a mapping ``variant name -> Result``:
H vs H_ref, tracking error H − H_ref, Ψ vs Ψ_ref, F_pad, and the parameter
estimates against their true values. Axes are labelled in SI units (distance
drilled s in m, H in m, Ψ in rad, F_pad in N); titles carry scenario and variant.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from ..sim.result import Result

_ESTIMATE_LABELS = {
    "theta0": r"$\theta_0$ (1/m)",
    "theta1": r"$\theta_1$ (1/m)",
    "theta2": r"$\theta_2$ (1/m)",
    "theta3": r"$\theta_3$ (1/m)",
    "theta4": r"$\theta_4$ (–)",
    "sigma": r"$\sigma$ (1/m · m)",
    "omega": r"$\omega$ (–)",
}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, figures_dir: Path, stem: str) -> list[Path]:
    figures_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "svg"):
        path = figures_dir / f"{stem}.{ext}"
        fig.savefig(path, dpi=120, bbox_inches="tight")
        paths.append(path)
    _pyplot().close(fig)
    return paths


def _mark_divergence(ax, res: Result) -> None:
    if res.status != "ok" and res.diverged_at is not None:
        ax.axvline(res.diverged_at, color="red", ls=":", lw=1)


def plot_drilling_comparison(
    results: Mapping[str, Result], figures_dir: Path | str, title: str
) -> list[Path]:
    """Write the comparison figures of one scenario (all variants overlaid).

    Args:
        results: Variant name -> :class:`Result` of :func:`~iicontrol.drilling.simulate.simulate_drilling`.
        figures_dir: Output directory (created).
        title: Scenario title (the name, optionally with a description).

    Returns:
        The files written (``H``, ``H_err``, ``Psi``, ``F_pad``, ``estimates``; PNG and SVG each).

    """
    plt = _pyplot()
    figures_dir = Path(figures_dir)
    written: list[Path] = []
    names = list(results)
    tag = f"{title} ({', '.join(names)})"

    fig, ax = plt.subplots(figsize=(8, 4.5))
    first = results[names[0]]
    ax.plot(first["s"], first["H_ref"], "k--", lw=1.2, label=r"$H_{ref}$")
    for nm, res in results.items():
        ax.plot(res["s"], res["H"], lw=1, label=f"H, {nm}")
        _mark_divergence(ax, res)
    ax.set(xlabel="distance drilled s (m)", ylabel="lateral displacement H (m)", title=f"{tag}: H vs H_ref")
    ax.legend()
    ax.grid(alpha=0.3)
    written += _save(fig, figures_dir, "H")

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for nm, res in results.items():
        ax.plot(res["s"], res["H_err"], lw=1, label=nm)
        _mark_divergence(ax, res)
    ax.set(xlabel="distance drilled s (m)", ylabel=r"tracking error $H - H_{ref}$ (m)",
           title=f"{tag}: tracking error")
    ax.legend()
    ax.grid(alpha=0.3)
    written += _save(fig, figures_dir, "H_err")

    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(first["s"], first["Psi_ref"], "k--", lw=1.2, label=r"$\Psi_{ref}$")
    for nm, res in results.items():
        ax.plot(res["s"], res["Psi"], lw=1, label=rf"$\Psi$, {nm}")
    ax.set(xlabel="distance drilled s (m)", ylabel=r"propagation angle $\Psi$ (rad)",
           title=f"{tag}: Psi vs Psi_ref")
    ax.legend()
    ax.grid(alpha=0.3)
    written += _save(fig, figures_dir, "Psi")

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for nm, res in results.items():
        ax.plot(res["s"], res["F_pad"], lw=1, label=nm)
    ax.set(xlabel="distance drilled s (m)", ylabel=r"pad force $F_{pad}$ (N)", title=f"{tag}: control input")
    ax.legend()
    ax.grid(alpha=0.3)
    written += _save(fig, figures_dir, "F_pad")

    est = sorted(
        {c[:-4] for res in results.values() for c in res.columns if c.endswith("_hat") and c != "x_hat"}
    )
    if est:
        fig, axes = plt.subplots(len(est), 1, figsize=(8, 1.9 * len(est) + 0.8), sharex=True, squeeze=False)
        for ax, e in zip(axes[:, 0], est, strict=True):
            true_drawn = False
            for nm, res in results.items():
                if f"{e}_hat" not in res.columns:
                    continue
                ax.plot(res["s"], res[f"{e}_hat"], lw=1, label=f"estimate, {nm}")
                if not true_drawn and e in res.columns:
                    ax.plot(res["s"], res[e], "k--", lw=1, label="true")
                    true_drawn = True
            ax.set_ylabel(_ESTIMATE_LABELS.get(e, e))
            ax.grid(alpha=0.3)
        axes[0, 0].legend(fontsize=7)
        axes[0, 0].set_title(f"{tag}: parameter estimates")
        axes[-1, 0].set_xlabel("distance drilled s (m)")
        written += _save(fig, figures_dir, "estimates")
    return written


def plot_drilling_run(result: Result, figures_dir: Path | str, title: str | None = None) -> list[Path]:
    """Write one run's own figures (the comparison set with a single variant)."""
    name = title or f"{result.config.get('scenario', {}).get('name', 'drilling')} / {result.name}"
    return plot_drilling_comparison({result.name: result}, figures_dir, name)


def parameter_trace_figure(result: Result, figures_dir: Path | str) -> list[Path]:
    """K_anis(s), WOB(s) and C_f(s) of a run (the random processes of cases 2 and 3)."""
    plt = _pyplot()
    fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    s = result["s"]
    axes[0].plot(s, result["K_anis"], lw=1)
    axes[0].set_ylabel(r"$K_{anis}$ (–)")
    axes[1].plot(s, np.asarray(result["WOB"]) / 1e3, lw=1)
    axes[1].set_ylabel("WOB (kN)")
    axes[2].plot(s, result["C_f"], lw=1)
    axes[2].set_ylabel(r"$C_f$ (–)")
    axes[2].set_xlabel("distance drilled s (m)")
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title(f"{result.config.get('scenario', {}).get('name', '')} / {result.name}: true parameters")
    return _save(fig, Path(figures_dir), "parameters")
