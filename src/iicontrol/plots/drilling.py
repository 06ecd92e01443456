"""Figures of the drilling scenarios (thesis Figs 8.2-8.8), PNG + SVG.

Each figure type is one function of a mapping ``variant name -> run`` (a
:class:`~iicontrol.sim.result.Result` or a :class:`~iicontrol.plots.rundir.Run`):
H against H_ref, the tracking error H − H_ref, Ψ against Ψ_ref, F_pad, and the parameter
estimates against their true values. The horizontal axis is the drilled distance s (the
thesis's m); units are written as in every other figure (``[m]``, ``[rad]``, ``[N]``). Each
controller has its colour and each variant a line style (:mod:`iicontrol.plots._common`);
titles name the scenario, the variants and the thesis figure.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ._common import decimate, ensure_min_span, figure, save_figure, styles_for
from .captions import caption

DISTANCE_LABEL = "distance drilled s [m]"

ESTIMATE_LABELS: dict[str, tuple[str, str, float]] = {
    "theta0": (r"$\theta_0$", "1/m", 1e-3),
    "theta1": (r"$\theta_1$", "1/m", 1e-3),
    "theta2": (r"$\theta_2$", "1/m", 1e-3),
    "theta3": (r"$\theta_3$", "1/m", 1e-3),
    "theta4": (r"$\theta_4$", "-", 1e-3),
    "sigma": (r"$\sigma$", "-", 1e-3),
    "omega": (r"$\omega$", "-", 1e-3),
}
"""Estimated parameter -> (symbol, unit, smallest y range of its panel in that unit).

The smallest range keeps an estimate that stays at its true value up to round-off (1e-13 in
``ch8-l1-nominal``) a flat line.
"""

STEMS = ("H", "H_err", "Psi", "F_pad", "estimates")
"""Figure stems of :func:`plot_drilling_comparison`, in order."""


def _status(run: Any) -> tuple[str, float | None]:
    return str(run.metrics.get("status", "ok")), run.metrics.get("diverged_at")


def _mark_divergence(ax: Any, run: Any, colour: str) -> None:
    status, at = _status(run)
    if status != "ok" and at is not None and np.isfinite(float(at)):
        ax.axvline(float(at), color=colour, linestyle=(0, (4, 3)), linewidth=1.0)


def _column(run: Any, name: str) -> np.ndarray:
    return np.asarray(run.columns[name], dtype=float)


def _scenario(runs: Mapping[str, Any]) -> str | None:
    for run in runs.values():
        name = ((getattr(run, "config", None) or {}).get("scenario") or {}).get("name")
        if name:
            return str(name)
    return None


def _signal_figure(
    runs: Mapping[str, Any], figures_dir: Path, stem: str, title: str, column: str, ylabel: str,
    reference: tuple[str, str] | None = None,
) -> list[Path]:  # fmt: skip
    styles = styles_for(runs)
    with figure(figsize=(8.0, 4.5)) as fig:
        ax = fig.add_subplot()
        if reference is not None:
            ref_column, ref_label = reference
            first = next(iter(runs.values()))
            reference_line = decimate(_column(first, "s"), _column(first, ref_column))
            ax.plot(*reference_line, color="black", linestyle="--", linewidth=1.2, label=ref_label)
        for name, run in runs.items():
            ax.plot(*decimate(_column(run, "s"), _column(run, column)), label=name, **styles[name])
            _mark_divergence(ax, run, styles[name]["color"])
        ax.set_xlabel(DISTANCE_LABEL)
        ax.set_ylabel(ylabel)
        ensure_min_span(ax)
        ax.legend(loc="best")
        fig.suptitle(title)
        return save_figure(fig, figures_dir / stem)


def _estimates_figure(runs: Mapping[str, Any], figures_dir: Path, title: str) -> list[Path]:
    estimates = [e for e in ESTIMATE_LABELS if any(f"{e}_hat" in r.columns for r in runs.values())]
    estimates += sorted(
        {c[:-4] for r in runs.values() for c in r.columns if c.endswith("_hat") and c != "x_hat"} - set(estimates)
    )
    if not estimates:
        return []
    styles = styles_for(runs)
    with figure(figsize=(8.0, 1.9 * len(estimates) + 1.2)) as fig:
        axes = fig.subplots(len(estimates), 1, sharex=True, squeeze=False)[:, 0]
        for ax, e in zip(axes, estimates, strict=True):
            symbol, unit, floor = ESTIMATE_LABELS.get(e, (e, "", 0.0))
            true_drawn = False
            for name, run in runs.items():
                if f"{e}_hat" not in run.columns:
                    continue
                ax.plot(*decimate(_column(run, "s"), _column(run, f"{e}_hat")), label=f"{name}: estimate",
                        **styles[name])  # fmt: skip
                if not true_drawn and e in run.columns:
                    ax.plot(*decimate(_column(run, "s"), _column(run, e)), color="black", linestyle=":", linewidth=1.1,
                            label="true value")  # fmt: skip
                    true_drawn = True
            ax.set_ylabel(f"{symbol} [{unit}]" if unit else symbol)
            ensure_min_span(ax, floor=max(floor, 1e-12))
            ax.legend(loc="best", fontsize="x-small")
        axes[-1].set_xlabel(DISTANCE_LABEL)
        fig.suptitle(title)
        return save_figure(fig, figures_dir / "estimates")


def plot_drilling_comparison(runs: Mapping[str, Any], figures_dir: Path | str, title: str) -> list[Path]:
    """Write the comparison figures of one drilling scenario (all variants overlaid).

    Args:
        runs: Variant name -> run with columns ``s H H_ref Psi Psi_ref F_pad H_err`` and the estimates.
        figures_dir: Output directory (created if missing).
        title: Scenario title (the name, optionally with a description).

    Returns:
        The files written (``H``, ``H_err``, ``Psi``, ``F_pad``, ``estimates``; PNG and SVG each).

    """
    figures_dir = Path(figures_dir)
    figures_dir.mkdir(parents=True, exist_ok=True)
    scenario = _scenario(runs)
    tag = f"{title} ({', '.join(runs)})"

    def heading(stem: str, what: str) -> str:
        return caption(scenario, stem, f"{tag}: {what}", list(runs))

    written = _signal_figure(runs, figures_dir, "H", heading("H", "H and H_ref"), "H",
                             "lateral displacement H [m]", ("H_ref", r"$H_{ref}$"))  # fmt: skip
    written += _signal_figure(runs, figures_dir, "H_err", heading("H_err", "tracking error"), "H_err",
                              r"tracking error $H - H_{ref}$ [m]")  # fmt: skip
    written += _signal_figure(runs, figures_dir, "Psi", heading("Psi", "Ψ and Ψ_ref"), "Psi",
                              r"propagation angle $\Psi$ [rad]", ("Psi_ref", r"$\Psi_{ref}$"))  # fmt: skip
    written += _signal_figure(runs, figures_dir, "F_pad", heading("F_pad", "control input"), "F_pad",
                              r"pad force $F_{pad}$ [N]")  # fmt: skip
    written += _estimates_figure(runs, figures_dir, heading("estimates", "parameter estimates"))
    return written


def plot_drilling_run(result: Any, figures_dir: Path | str, title: str | None = None) -> list[Path]:
    """Write one run's own figures (the comparison set with a single variant)."""
    name = title or f"{result.config.get('scenario', {}).get('name', 'drilling')} / {result.name}"
    return plot_drilling_comparison({result.name: result}, figures_dir, name)


def parameter_trace_figure(result: Any, figures_dir: Path | str) -> list[Path]:
    """K_anis(s), WOB(s) and C_f(s) of a run (the random processes of cases 2 and 3)."""
    with figure(figsize=(8.0, 6.0)) as fig:
        axes = fig.subplots(3, 1, sharex=True)
        s = _column(result, "s")
        for ax, values, label in (
            (axes[0], _column(result, "K_anis"), r"$K_{anis}$ [-]"),
            (axes[1], _column(result, "WOB") / 1e3, "WOB [kN]"),
            (axes[2], _column(result, "C_f"), r"$C_f$ [-]"),
        ):
            ax.plot(*decimate(s, values), linewidth=1.0)
            ax.set_ylabel(label)
            ensure_min_span(ax)
        axes[2].set_xlabel(DISTANCE_LABEL)
        fig.suptitle(f"{result.config.get('scenario', {}).get('name', '')} / {result.name}: true parameters")
        return save_figure(fig, Path(figures_dir) / "parameters")
