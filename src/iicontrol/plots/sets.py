"""Thesis figure sets: the figures each quadrotor scenario writes into ``DIR/figures/``.

Each set function draws all variants of a scenario on shared figures (legend by
variant name), writes each figure as PNG and SVG under a fixed file stem in
``figures_dir`` (created if missing), and returns the paths written. A figure
whose columns no run has is skipped. Figure titles are ``"<title>: <figure>"`` followed by
the thesis figures they reproduce (:mod:`iicontrol.plots.captions`).

============================  ===============================================================
set                           file stems
============================  ===============================================================
``chapter5_comparison``       path_3d, path_xy, euler_angles, control_inputs, position_error,
                              rotor_forces (thesis Figs 5.2-5.9)
``chapter5_uncertain``        path_3d, path_yz, euler_angles, control_inputs (Figs 5.10-5.19;
                              divergence marked)
``chapter6_observers``        path_3d, estimation_error, euler_angles (Figs 6.2-6.7)
``chapter7_adaptive``         path_3d, path_xy, euler_angles, control_inputs,
                              parameter_estimates (Figs 7.3-7.12)
``drilling_comparison``       H, H_err, Psi, F_pad, estimates (chapter 8, Figs 8.2-8.8)
============================  ===============================================================

:data:`COMPARISON_SETS` binds the names a scenario may give in ``[scenario] figures``
(:data:`iicontrol.scenarios.runner_options.FIGURE_SETS`) to these functions.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from . import quadrotor as q
from ._parallel import FigureJob, draw_jobs
from .captions import caption

FigureFunction = Callable[[Mapping[str, Any], Path, str], list[Path]]

FIGURE_TITLES: dict[str, str] = {
    "path_3d": "3D path",
    "path_xy": "x-y path",
    "path_yz": "y-z path",
    "euler_angles": "Euler angles",
    "control_inputs": "control inputs",
    "position_error": "position error",
    "estimation_error": "velocity estimation error",
    "parameter_estimates": "parameter estimates",
    "rotor_forces": "rotor forces",
}
"""Figure stem -> the text appended to the caller's title."""

FIGURES: dict[str, FigureFunction] = {
    "path_3d": q.path_3d,
    "path_xy": q.path_xy,
    "path_yz": q.path_yz,
    "euler_angles": q.euler_angles,
    "control_inputs": q.control_inputs,
    "position_error": q.position_error,
    "estimation_error": q.estimation_error,
    "parameter_estimates": q.parameter_estimates,
    "rotor_forces": q.rotor_forces,
}
"""Figure stem -> the function that draws it."""

SETS: dict[str, tuple[str, ...]] = {
    "chapter5_comparison": (
        "path_3d",
        "path_xy",
        "euler_angles",
        "control_inputs",
        "position_error",
        "rotor_forces",
    ),
    "chapter5_uncertain": ("path_3d", "path_yz", "euler_angles", "control_inputs"),
    "chapter6_observers": ("path_3d", "estimation_error", "euler_angles"),
    "chapter7_adaptive": ("path_3d", "path_xy", "euler_angles", "control_inputs", "parameter_estimates"),
}
"""Set name -> the figure stems it writes, in order."""

FIGURE_WEIGHTS: dict[str, float] = {
    "control_inputs": 4.0,
    "rotor_forces": 4.0,
    "parameter_estimates": 4.0,
    "euler_angles": 3.0,
    "estimation_error": 3.0,
    "path_3d": 2.0,
}
"""Relative drawing cost of a figure (others: 1), so that the dearest are started first over the cores."""


def draw_figures(
    runs: Mapping[str, Any], figures_dir: str | Path, title: str, stems: Sequence[str]
) -> list[Path]:
    """Draw the figures ``stems`` (keys of :data:`FIGURES`) of ``runs`` into ``figures_dir``.

    The figures are drawn over the cores (:func:`~iicontrol.plots._parallel.draw_jobs`); the files
    are the same as when drawn one after another.

    Args:
        runs: Variant name -> run (``.columns``, ``.metrics``).
        figures_dir: Output directory, created if missing.
        title: Common title; each figure's title is ``"<title>: <figure>"``, followed by the thesis
            figure it reproduces (:func:`~iicontrol.plots.captions.caption`).
        stems: Figure stems to draw.

    Returns:
        The PNG and SVG paths written, in the order of ``stems``.

    Raises:
        KeyError: If a stem is not a known figure.

    """
    return [path for paths in draw_jobs(figure_jobs(runs, figures_dir, title, stems)) for path in paths]


def figure_jobs(
    runs: Mapping[str, Any], figures_dir: str | Path, title: str, stems: Sequence[str]
) -> list[FigureJob]:
    """Return the figures :func:`draw_figures` draws, one job per stem (``figures_dir`` is created).

    Raises:
        KeyError: If a stem is not a known figure.

    """
    unknown = [s for s in stems if s not in FIGURES]
    if unknown:
        raise KeyError(f"unknown figure {unknown[0]!r}; figures are: {', '.join(FIGURES)}")
    figures_dir = Path(figures_dir)
    figures_dir.mkdir(parents=True, exist_ok=True)
    scenario = scenario_of(runs)
    jobs = []
    for stem in stems:
        heading = f"{title}: {FIGURE_TITLES[stem]}" if title else FIGURE_TITLES[stem]
        args = (runs, figures_dir / stem, caption(scenario, stem, heading, list(runs)))
        jobs.append(FigureJob(FIGURES[stem], args, FIGURE_WEIGHTS.get(stem, 1.0)))
    return jobs


def scenario_of(runs: Mapping[str, Any]) -> str | None:
    """Scenario name of the runs (``scenario.name`` of the first configuration that has one), or None."""
    for run in runs.values():
        name = ((getattr(run, "config", None) or {}).get("scenario") or {}).get("name")
        if name:
            return str(name)
    return None


def chapter5_comparison(runs: Mapping[str, Any], figures_dir: str | Path, title: str) -> list[Path]:
    """Nominal comparison (``ch5-nominal``, thesis Figs 5.2-5.9).

    Writes ``path_3d``, ``path_xy``, ``euler_angles``, ``control_inputs``,
    ``position_error`` and ``rotor_forces`` (each ``.png`` and ``.svg``).
    """
    return draw_figures(runs, figures_dir, title, SETS["chapter5_comparison"])


def chapter5_uncertain(runs: Mapping[str, Any], figures_dir: str | Path, title: str) -> list[Path]:
    """Uncertain-parameter comparison (``ch5-uncertain-below/above``, thesis Figs 5.10-5.19).

    Writes ``path_3d``, ``path_yz``, ``euler_angles`` and ``control_inputs``;
    a diverged variant is marked at its divergence time and last point.
    """
    return draw_figures(runs, figures_dir, title, SETS["chapter5_uncertain"])


def chapter6_observers(runs: Mapping[str, Any], figures_dir: str | Path, title: str) -> list[Path]:
    """Observer comparison (``ch6-observers``, thesis Figs 6.2-6.7).

    Writes ``path_3d``, ``estimation_error`` and ``euler_angles``.
    """
    return draw_figures(runs, figures_dir, title, SETS["chapter6_observers"])


def chapter7_adaptive(runs: Mapping[str, Any], figures_dir: str | Path, title: str) -> list[Path]:
    """Adaptive comparison (``ch7-adaptive``, thesis Figs 7.3-7.12).

    Writes ``path_3d``, ``path_xy``, ``euler_angles``, ``control_inputs`` and
    ``parameter_estimates``.
    """
    return draw_figures(runs, figures_dir, title, SETS["chapter7_adaptive"])


def drilling_comparison(runs: Mapping[str, Any], figures_dir: str | Path, title: str) -> list[Path]:
    """Drilling comparison (chapter 8, thesis Figs 8.2-8.8): ``H``, ``H_err``, ``Psi``, ``F_pad``, ``estimates``."""
    from .drilling import plot_drilling_comparison

    return plot_drilling_comparison(runs, figures_dir, title)


COMPARISON_SETS: dict[str, FigureFunction] = {
    "chapter5_comparison": chapter5_comparison,
    "chapter5_uncertain": chapter5_uncertain,
    "chapter6_observers": chapter6_observers,
    "chapter7_adaptive": chapter7_adaptive,
    "drilling_comparison": drilling_comparison,
}
"""Comparison figure set name (a scenario's ``[scenario] figures``) -> the function that draws it."""
