"""Figures of single runs: a run directory's ``figures/``, and any columns of any runs overlaid.

A :class:`~iicontrol.sim.result.Result` writes data only; whoever writes a run directory draws
its figures with :func:`draw_run_figures`. :func:`plot_results` overlays chosen columns of runs
from anywhere (``Result.plot``, ``iicontrol plot``) and returns the figure.

This package draws anything with ``name``, ``config``, ``columns`` and ``metrics`` and imports
nothing of the simulators, so that :meth:`iicontrol.sim.result.Result.plot` can call it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, did_you_mean
from ._common import MIN_ABSOLUTE_SPAN, decimate, ensure_min_span, styles_for
from .quadrotor import adaptive_estimate_columns
from .sets import draw_figures

RUN_FIGURES = ("path_3d", "euler_angles", "control_inputs")
"""Figures every quadrotor run gets (when it has the columns)."""


def plot_run(result: Any, figures_dir: str | Path) -> list[Path]:
    """Draw the single-run figures of ``result`` into ``figures_dir``.

    Draws ``path_3d``, ``euler_angles`` and ``control_inputs``, plus
    ``estimation_error`` when the run has observer velocity estimates
    (``v*_hat``) and ``parameter_estimates`` when it has adaptive estimates
    (other ``*_hat`` columns). Figures whose columns are missing (for example a
    drilling run) are skipped. The title is the run's variant name.

    Args:
        result: A :class:`~iicontrol.sim.result.Result`.
        figures_dir: Output directory, created if missing.

    Returns:
        The PNG and SVG paths written.

    """
    return draw_figures({result.name: result}, figures_dir, result.name, run_figure_stems(result))


def run_figure_stems(result: Any) -> list[str]:
    """Stems of the figures :func:`plot_run` draws for ``result`` (before skipping missing columns)."""
    stems = list(RUN_FIGURES)
    if any(f"{axis}_hat" in result.columns for axis in ("vx", "vy", "vz")):
        stems.append("estimation_error")
    if adaptive_estimate_columns({result.name: result}):
        stems.append("parameter_estimates")
    return stems


def draw_run_figures(result: Any, figures_dir: str | Path) -> list[Path]:
    """Draw a run's own figures into ``figures_dir``: :func:`plot_run`, or the drilling set for a drilling run.

    Args:
        result: A :class:`~iicontrol.sim.result.Result` of either plant.
        figures_dir: Output directory, created if missing.

    Returns:
        The PNG and SVG paths written.

    """
    if result.config.get("scenario", {}).get("plant") == "drilling":
        from .drilling import plot_drilling_run

        return plot_drilling_run(result, figures_dir)
    return plot_run(result, figures_dir)


DEFAULT_QUANTITIES = {"t": ("x", "y", "z"), "s": ("H", "H_err", "F_pad")}
"""Columns :func:`plot_results` draws when none are named: by the run's independent variable."""


def _independent(run: Any) -> str:
    for name in ("t", "s"):
        if name in run.columns:
            return name
    name = getattr(run, "name", "run")
    raise ConfigError(f"{name}: has neither a time column t nor a distance column s to plot over")


def _unit(quantity: Any) -> str:
    unit = getattr(quantity, "unit", "") or ""
    return "" if unit in ("", "-") else unit


def plot_results(
    runs: Any,
    quantities: Sequence[str] | None = None,
    *,
    described: Mapping[str, Any] | None = None,
    figsize: tuple[float, float] | None = None,
) -> Any:
    """Overlay columns of several runs, one panel per column over time (or drilled distance).

    Args:
        runs: A run (:class:`~iicontrol.sim.result.Result`), a sequence of runs (labelled by their
            names) or a mapping label -> run. Each run is drawn in its controller's colour and its
            own line style; a column's reference ``<name>_ref`` is drawn dashed, once.
        quantities: Column names (None: ``x y z`` for a quadrotor, ``H H_err F_pad`` for drilling).
        described: Name -> quantity with ``unit`` and ``description`` for the axis labels (default:
            the runs' own ``quantities``).
        figsize: Figure size, inches (default: 8 wide, 2.4 per panel).

    Returns:
        A :class:`matplotlib.figure.Figure` (Agg canvas; ``fig.savefig(path)`` writes it).

    Raises:
        ConfigError: For no runs, a column no run has, or runs over different variables (t and s).

    """
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from ._common import _RC

    if hasattr(runs, "columns"):
        runs = {runs.name: runs}
    elif not isinstance(runs, Mapping):
        runs = {run.name: run for run in runs}
    if not runs:
        raise ConfigError("plot: no runs to plot")
    axes_of = {_independent(run) for run in runs.values()}
    if len(axes_of) > 1:
        raise ConfigError("plot: the runs mix quadrotor (time t) and drilling (distance s) runs; plot them apart")
    x_name = axes_of.pop()
    chosen = list(quantities) if quantities else list(DEFAULT_QUANTITIES[x_name])
    available = sorted({c for run in runs.values() for c in run.columns})
    for name in chosen:
        if not any(name in run.columns for run in runs.values()):
            hint = did_you_mean(name, available)
            raise ConfigError(f"--quantity: no run has a column {name!r}{hint}; columns: {', '.join(available)}")
    if described is None:
        described = {}
        for run in runs.values():
            described = {**dict(getattr(run, "quantities", None) or {}), **described}
    styles = styles_for(runs)
    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=figsize or (8.0, 1.0 + 2.4 * len(chosen)), layout="constrained")
        FigureCanvasAgg(fig)
        axes = fig.subplots(len(chosen), 1, sharex=True, squeeze=False)[:, 0]
        for ax, name in zip(axes, chosen, strict=True):
            reference_drawn = False
            for label, run in runs.items():
                if name not in run.columns:
                    continue
                x = np.asarray(run.columns[x_name], dtype=float)
                ax.plot(*decimate(x, np.asarray(run.columns[name], dtype=float)), label=label, **styles[label])
                ref = f"{name}_ref"
                if not reference_drawn and ref in run.columns:
                    ax.plot(*decimate(x, np.asarray(run.columns[ref], dtype=float)), color="black", linestyle="--",
                            linewidth=1.0, label="reference")  # fmt: skip
                    reference_drawn = True
            quantity = described.get(name)
            unit = _unit(quantity)
            ax.set_ylabel(f"{name} [{unit}]" if unit else name)
            if getattr(quantity, "description", ""):
                ax.set_title(quantity.description, fontsize="small", loc="left")
            ensure_min_span(ax, floor=MIN_ABSOLUTE_SPAN)
        x_unit = _unit(described.get(x_name)) or ("s" if x_name == "t" else "m")
        axes[-1].set_xlabel(f"{'time' if x_name == 't' else 'distance drilled'} {x_name} [{x_unit}]")
        axes[0].legend(loc="best")
    return fig
