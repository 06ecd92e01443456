"""Figure types of the quadrotor scenarios (thesis chapters 5, 6 and 7).

Every function takes ``runs`` (variant name -> :class:`~iicontrol.sim.result.Result`),
``path_stem`` (target path without extension) and ``title``, draws all variants
on one figure (legend by variant name), writes ``<path_stem>.png`` and
``<path_stem>.svg`` atomically, and returns the paths written. Runs that lack
the columns a figure needs are left out of it; when no run has them the figure
is skipped and the function returns ``[]``.

Units are SI; angles are stored in radians and plotted in degrees. A diverged
run (``metrics["status"] == "diverged"``) gets a dashed vertical line at
``diverged_at`` on time plots and a cross at its last point on 3D and planar
paths, labelled ``"<variant>: diverged (<reason>) at t = ... s"``.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ._common import (
    REFERENCE_STYLE,
    TIME_LABEL,
    colours_for,
    decimate,
    diverged,
    divergence_label,
    figure,
    finish_time_axes,
    has,
    last_finite,
    mark_divergence_time,
    paired,
    reference_run,
    save_figure,
)

Runs = Mapping[str, Any]

POSITION = ("x", "y", "z")
POSITION_REF = ("x_ref", "y_ref", "z_ref")
EULER = (("phi", r"roll $\phi$ [deg]"), ("theta", r"pitch $\theta$ [deg]"), ("psi", r"yaw $\psi$ [deg]"))
INPUTS = (
    ("thrust", r"thrust $u_T$ [N]"),
    ("tau_p", r"$\tau_p$ [N m]"),
    ("tau_q", r"$\tau_q$ [N m]"),
    ("tau_r", r"$\tau_r$ [N m]"),
)
VELOCITY = (
    ("vx", r"$\hat v_x - v_x$ [m/s]"),
    ("vy", r"$\hat v_y - v_y$ [m/s]"),
    ("vz", r"$\hat v_z - v_z$ [m/s]"),
)
ROTOR_FORCES = ("f1", "f2", "f3", "f4")
OBSERVER_ESTIMATES = frozenset({"vx_hat", "vy_hat", "vz_hat", "x_hat", "y_hat", "z_hat"})
_AXIS_LABEL = {"x": "x [m]", "y": "y [m]", "z": "z [m]"}


def _line(ax: Any, t: np.ndarray, v: np.ndarray, **style: Any) -> None:
    ax.plot(*decimate(t, v), **style)


def _with(runs: Runs, *names: str) -> dict[str, Any]:
    return {name: run for name, run in runs.items() if has(run, *names)}


def _mark_path_end(ax: Any, name: str, run: Any, colour: str, *coords: np.ndarray) -> None:
    if not diverged(run):
        return
    point = last_finite(*coords)
    if point is None:
        return
    ax.plot(
        *([v] for v in point),
        linestyle="none",
        marker="X",
        markersize=9,
        markeredgecolor="black",
        color=colour,
        label=divergence_label(name, run),
    )


def path_3d(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """3D position path of each variant with the reference path (thesis Figs 5.2-5.3, 5.10, 6.2, 7.3).

    Needs columns ``x y z``; draws the reference ``x_ref y_ref z_ref`` when present.
    """
    drawn = _with(runs, *POSITION)
    if not drawn:
        return []
    colours = colours_for(runs)
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)

    with figure(figsize=(7.5, 6.5)) as fig:
        ax = fig.add_subplot(projection="3d")
        ref = reference_run(runs, *POSITION_REF)
        if ref is not None:
            ax.plot(*paired(ref, *POSITION_REF), label="reference", **REFERENCE_STYLE)
        for name, run in drawn.items():
            xyz = paired(run, *POSITION)
            ax.plot(*xyz, color=colours[name], linewidth=1.4, label=name)
            _mark_path_end(ax, name, run, colours[name], *xyz)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.legend(loc="upper left")
        fig.suptitle(title)
        return save_figure(fig, path_stem)


def _planar(runs: Runs, path_stem: Path, title: str, a: str, b: str, *, equal: bool) -> list[Path]:
    drawn = _with(runs, a, b)
    if not drawn:
        return []
    colours = colours_for(runs)
    with figure(figsize=(7.0, 6.0)) as fig:
        ax = fig.add_subplot()
        ref = reference_run(runs, f"{a}_ref", f"{b}_ref")
        if ref is not None:
            ax.plot(*paired(ref, f"{a}_ref", f"{b}_ref"), label="reference", **REFERENCE_STYLE)
        for name, run in drawn.items():
            pa, pb = paired(run, a, b)
            ax.plot(pa, pb, color=colours[name], linewidth=1.4, label=name)
            _mark_path_end(ax, name, run, colours[name], pa, pb)
        ax.set_xlabel(_AXIS_LABEL[a])
        ax.set_ylabel(_AXIS_LABEL[b])
        if equal:
            ax.set_aspect("equal", adjustable="datalim")
        ax.legend(loc="best")
        fig.suptitle(title)
        return save_figure(fig, path_stem)


def path_xy(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Path in the horizontal x-y plane with the reference (thesis Figs 5.6-5.7, 7.4, 7.9)."""
    return _planar(runs, path_stem, title, "x", "y", equal=True)


def path_yz(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Path in the vertical y-z plane with the reference (thesis Figs 5.12-5.13)."""
    return _planar(runs, path_stem, title, "y", "z", equal=False)


def _stacked(
    runs: Runs,
    drawn: Runs,
    path_stem: Path,
    title: str,
    panels: list[tuple[str, str]],
    draw: Any,
    *,
    height: float = 2.3,
    extra: Any = None,
) -> list[Path]:
    """Draw one time-series panel per ``(key, ylabel)`` with ``draw(ax, key, name, run, colour)``.

    Colours come from the position of each variant in ``runs``; the ``drawn`` runs are drawn.
    """
    colours = colours_for(runs)
    with figure(len(panels), 1, figsize=(8.0, 1.2 + height * len(panels))) as fig:
        axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
        for ax, (key, ylabel) in zip(axes, panels, strict=True):
            for name, run in drawn.items():
                draw(ax, key, name, run, colours[name])
            ax.set_ylabel(ylabel)
            if extra is not None:
                extra(ax, key)
        mark_divergence_time(axes, drawn, colours)
        finish_time_axes(axes, fig, title)
        return save_figure(fig, path_stem)


def euler_angles(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Roll, pitch and yaw of each variant (solid) and its reference ``*_ref`` (dashed), in degrees.

    Three stacked panels (thesis Figs 5.4-5.5, 5.14-5.15, 6.6-6.7, 7.5, 7.10).
    Needs ``t`` and at least one of ``phi theta psi``.
    """
    panels = [(key, label) for key, label in EULER if any(has(r, "t", key) for r in runs.values())]
    if not panels:
        return []

    def draw(ax: Any, key: str, name: str, run: Any, colour: str) -> None:
        if has(run, "t", key):
            t, v = paired(run, "t", key)
            _line(ax, t, np.rad2deg(v), color=colour, linewidth=1.3, label=name)
        if has(run, "t", f"{key}_ref"):
            t, v = paired(run, "t", f"{key}_ref")
            style = {"color": colour, "linestyle": "--", "linewidth": 1.0}
            _line(ax, t, np.rad2deg(v), label=f"{name} (reference)", **style)

    return _stacked(runs, _with(runs, "t"), path_stem, title, panels, draw)


def control_inputs(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Thrust and the three body torques, four stacked panels (thesis Figs 5.8-5.9, 5.16-5.17, 7.6, 7.11)."""
    panels = [(key, label) for key, label in INPUTS if any(has(r, "t", key) for r in runs.values())]
    if not panels:
        return []

    def draw(ax: Any, key: str, name: str, run: Any, colour: str) -> None:
        if has(run, "t", key):
            t, v = paired(run, "t", key)
            _line(ax, t, v, color=colour, linewidth=1.0, label=name)

    return _stacked(runs, _with(runs, "t"), path_stem, title, panels, draw)


def position_error(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Norm of the position error ``||(x, y, z)_ref - (x, y, z)||`` over time, log y-axis.

    Needs ``t x y z x_ref y_ref z_ref``; samples with zero error are left out of the log plot.
    """
    drawn = _with(runs, "t", *POSITION, *POSITION_REF)
    if not drawn:
        return []

    def draw(ax: Any, key: str, name: str, run: Any, colour: str) -> None:
        values = position_error_values(run)
        if values is not None:
            t, err = values
            _line(ax, t, np.where(err > 0, err, np.nan), color=colour, linewidth=1.2, label=name)

    def extra(ax: Any, key: str) -> None:
        ax.set_yscale("log")

    return _stacked(
        runs, drawn, path_stem, title, [("err", "position error norm [m]")], draw, height=3.8, extra=extra
    )


def estimation_error(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Velocity estimation error ``v*_hat - v*`` per axis, three panels (thesis Figs 6.4-6.5).

    Needs ``t`` and, for at least one axis, both ``v*`` and ``v*_hat``.
    """
    panels = [
        (key, label) for key, label in VELOCITY if any(has(r, "t", key, f"{key}_hat") for r in runs.values())
    ]
    if not panels:
        return []

    def draw(ax: Any, key: str, name: str, run: Any, colour: str) -> None:
        if has(run, "t", key, f"{key}_hat"):
            t, v, v_hat = paired(run, "t", key, f"{key}_hat")
            _line(ax, t, v_hat - v, color=colour, linewidth=0.8, alpha=0.85, label=name)

    return _stacked(runs, _with(runs, "t"), path_stem, title, panels, draw)


def adaptive_estimate_columns(runs: Runs) -> list[str]:
    """Names of the adaptive estimate columns (``*_hat`` other than observer estimates), sorted."""
    found = {
        c
        for run in runs.values()
        for c in run.columns
        if c.endswith("_hat") and c not in OBSERVER_ESTIMATES and has(run, "t", c)
    }
    return sorted(found)


def true_column_for(estimate: str, columns: Mapping[str, Any]) -> str | None:
    """Return the ``*_true`` column that matches estimate column ``estimate``, or None.

    ``<name>_hat`` matches ``<name>_true``; failing that, trailing ``_<part>``
    qualifiers are dropped one at a time, so ``k_r_p_hat`` matches ``k_r_true``.
    """
    base = re.sub(r"_hat$", "", estimate)
    while base:
        candidate = f"{base}_true"
        if candidate in columns:
            return candidate
        if "_" not in base:
            return None
        base = base.rsplit("_", 1)[0]
    return None


def _estimate_label(column: str) -> str:
    return column.removesuffix("_hat").replace("_", " ")


def parameter_estimates(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Every adaptive estimate ``*_hat`` over time with its true value ``*_true`` (thesis Figs 7.7, 7.12).

    One panel per estimate column (a grid of up to three columns); each variant
    that has the column is drawn solid in its colour, the matching true value
    (see :func:`true_column_for`) dashed in the same colour.
    """
    colours = colours_for(runs)
    runs = _with(runs, "t")
    estimates = adaptive_estimate_columns(runs)
    if not estimates:
        return []
    ncols = min(3, len(estimates))
    nrows = -(-len(estimates) // ncols)
    with figure(figsize=(4.2 * ncols + 0.8, 1.0 + 2.4 * nrows)) as fig:
        grid = fig.subplots(nrows, ncols, squeeze=False)
        axes = list(grid.ravel())
        for ax in axes[len(estimates) :]:
            ax.set_visible(False)
        axes = axes[: len(estimates)]
        for i, (ax, column) in enumerate(zip(axes, estimates, strict=True)):
            for name, run in runs.items():
                if not has(run, column):
                    continue
                t, v = paired(run, "t", column)
                _line(ax, t, v, color=colours[name], linewidth=1.1, label=f"{name}: estimate")
                true = true_column_for(column, run.columns)
                if true is not None and has(run, "t", true):
                    t, v = paired(run, "t", true)
                    _line(ax, t, v, color=colours[name], linestyle="--", linewidth=1.0, label=f"{name}: true")
            ax.set_title(_estimate_label(column))
            ax.set_ylabel("value [SI]")
            if i + ncols >= len(estimates):
                ax.set_xlabel(TIME_LABEL)
        mark_divergence_time(axes, runs, colours)
        for ax in axes:
            ax.legend(loc="best")
        fig.suptitle(title)
        return save_figure(fig, path_stem)


def rotor_forces(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Rotor forces ``f1..f4``, one panel per rotor, with the 0 N line below which the plant clips."""
    panels = [
        (key, f"$f_{key[1:]}$ [N]") for key in ROTOR_FORCES if any(has(r, "t", key) for r in runs.values())
    ]
    if not panels:
        return []

    def draw(ax: Any, key: str, name: str, run: Any, colour: str) -> None:
        if has(run, "t", key):
            t, v = paired(run, "t", key)
            _line(ax, t, v, color=colour, linewidth=1.0, label=name)

    first = panels[0][0]

    def extra(ax: Any, key: str) -> None:
        ax.axhline(
            0.0, color="black", linestyle=":", linewidth=1.2, label="clip (0 N)" if key == first else None
        )

    return _stacked(runs, _with(runs, "t"), path_stem, title, panels, draw, height=1.9, extra=extra)


def position_error_values(run: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """``(t, ||p_ref - p||)`` of a run (s, m), or None when a column is missing."""
    names = ("t", *POSITION, *POSITION_REF)
    if not has(run, *names):
        return None
    t, x, y, z, xr, yr, zr = paired(run, *names)
    return t, np.sqrt((xr - x) ** 2 + (yr - y) ** 2 + (zr - z) ** 2)


__all__ = [
    "adaptive_estimate_columns",
    "control_inputs",
    "estimation_error",
    "euler_angles",
    "parameter_estimates",
    "path_3d",
    "path_xy",
    "path_yz",
    "position_error",
    "position_error_values",
    "rotor_forces",
    "true_column_for",
]
