"""Figures of a single run, written into its run directory's ``figures/``.

A :class:`~iicontrol.sim.result.Result` writes data only; whoever writes a run directory draws
its figures with :func:`draw_run_figures`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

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
