"""Figure types of the quadrotor scenarios (thesis chapters 5, 6 and 7).

Every function takes ``runs`` (variant name -> :class:`~iicontrol.sim.result.Result`),
``path_stem`` (target path without extension) and ``title``, draws all variants
on one figure (legend by variant name), writes ``<path_stem>.png`` and
``<path_stem>.svg`` atomically, and returns the paths written. Runs that lack
the columns a figure needs are left out of it; when no run has them the figure
is skipped and the function returns ``[]``.

Units are SI, written ``[unit]``; angles are stored in radians and plotted in degrees. Each
variant is drawn in its controller's colour and its own line style
(:func:`~iicontrol.plots._common.styles_for`). Time-series figures of long runs get a narrow
second panel beside each panel with the first 1.5 s, where the transients are. A diverged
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
    TRANSIENT_WINDOW_S,
    decimate,
    diverged,
    divergence_label,
    divergence_time,
    ensure_min_span,
    figure,
    finish_time_axes,
    has,
    last_finite,
    mark_divergence_time,
    paired,
    reference_run,
    save_figure,
    styles_for,
    time_grid,
    transient_end,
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


def _line(ax: Any, t: np.ndarray, v: np.ndarray, until: float | None = None, **style: Any) -> None:
    """Draw ``v(t)`` thinned for drawing; only ``t <= until`` when ``until`` is given (transient panel)."""
    if until is not None:
        keep = t <= until
        t, v = t[keep], v[keep]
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
    styles = styles_for(runs)
    from mpl_toolkits.mplot3d import Axes3D  # noqa: F401  (registers the 3d projection)

    with figure(figsize=(7.5, 6.5)) as fig:
        ax = fig.add_subplot(projection="3d")
        ref = reference_run(runs, *POSITION_REF)
        if ref is not None:
            ax.plot(*paired(ref, *POSITION_REF), label="reference", **REFERENCE_STYLE)
        for name, run in drawn.items():
            xyz = paired(run, *POSITION)
            ax.plot(*xyz, label=name, **styles[name])
            _mark_path_end(ax, name, run, styles[name]["color"], *xyz)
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
    styles = styles_for(runs)
    with figure(figsize=(7.0, 6.0)) as fig:
        ax = fig.add_subplot()
        ref = reference_run(runs, f"{a}_ref", f"{b}_ref")
        if ref is not None:
            ax.plot(*paired(ref, f"{a}_ref", f"{b}_ref"), label="reference", **REFERENCE_STYLE)
        for name, run in drawn.items():
            pa, pb = paired(run, a, b)
            ax.plot(pa, pb, label=name, **styles[name])
            _mark_path_end(ax, name, run, styles[name]["color"], pa, pb)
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
    """Draw one time-series panel per ``(key, ylabel)`` with ``draw(ax, key, name, run, style, until)``.

    Styles come from the position of each variant in ``runs``; the ``drawn`` runs are drawn.
    When the runs are long (:func:`~iicontrol.plots._common.transient_end`), each panel gets a
    narrow second panel beside it with the first :data:`~iicontrol.plots._common.TRANSIENT_WINDOW_S`
    seconds (``until`` is that end time there, None in the full panel).
    """
    styles = styles_for(runs)
    until = transient_end(drawn)
    width = 10.5 if until is not None else 8.0
    with figure(figsize=(width, 1.2 + height * len(panels))) as fig:
        full, zoom = time_grid(fig, len(panels), transient=until is not None)
        for row, (key, ylabel) in enumerate(panels):
            for ax, limit in ((full[row], None), *(((zoom[row], until),) if zoom else ())):
                for name, run in drawn.items():
                    draw(ax, key, name, run, styles[name], limit)
                if extra is not None:
                    extra(ax, key)
            full[row].set_ylabel(ylabel)
        colours = {name: style["color"] for name, style in styles.items()}
        mark_divergence_time(full, drawn, colours)
        if zoom:
            mark_divergence_time(zoom, {n: r for n, r in drawn.items() if (divergence_time(r) or np.inf) <= until},
                                 colours, label=False)  # fmt: skip
            t0 = until - TRANSIENT_WINDOW_S
            from matplotlib.ticker import MaxNLocator

            for ax in zoom:
                ax.set_xlim(t0, until)
                ax.xaxis.set_major_locator(MaxNLocator(3))
                ax.yaxis.set_major_locator(MaxNLocator(4))
            zoom[0].set_title(f"first {TRANSIENT_WINDOW_S:g} s")
            zoom[-1].set_xlabel(TIME_LABEL)
        for ax in full + zoom:
            ensure_min_span(ax)
        finish_time_axes(full, fig, title)
        return save_figure(fig, path_stem)


def euler_angles(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Roll, pitch and yaw of each variant and its attitude reference ``*_ref`` (dotted), in degrees.

    Three stacked panels (thesis Figs 5.4-5.5, 5.14-5.15, 6.6-6.7, 7.5, 7.10).
    Needs ``t`` and at least one of ``phi theta psi``.
    """
    panels = [(key, label) for key, label in EULER if any(has(r, "t", key) for r in runs.values())]
    if not panels:
        return []

    def draw(ax: Any, key: str, name: str, run: Any, style: dict[str, Any], until: float | None) -> None:
        label = name if until is None else None
        if has(run, "t", key):
            t, v = paired(run, "t", key)
            _line(ax, t, np.rad2deg(v), until, label=label, **style)
        if has(run, "t", f"{key}_ref"):
            t, v = paired(run, "t", f"{key}_ref")
            ref = {"color": style["color"], "linestyle": ":", "linewidth": 1.1, "alpha": 0.9}
            _line(ax, t, np.rad2deg(v), until, label=f"{name}: reference" if label else None, **ref)

    return _stacked(runs, _with(runs, "t"), path_stem, title, panels, draw)


def _plain_draw(ax: Any, key: str, name: str, run: Any, style: dict[str, Any], until: float | None) -> None:
    """Draw column ``key`` of ``run`` (the ``draw`` of :func:`_stacked` for plain columns)."""
    if has(run, "t", key):
        t, v = paired(run, "t", key)
        _line(ax, t, v, until, label=name if until is None else None, **style)


def control_inputs(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Thrust and the three body torques, four stacked panels (thesis Figs 5.8-5.9, 5.16-5.17, 7.6, 7.11)."""
    panels = [(key, label) for key, label in INPUTS if any(has(r, "t", key) for r in runs.values())]
    if not panels:
        return []
    return _stacked(runs, _with(runs, "t"), path_stem, title, panels, _plain_draw)


def position_error(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Norm of the position error ``||(x, y, z)_ref - (x, y, z)||`` over time, log y-axis.

    Needs ``t x y z x_ref y_ref z_ref``; samples with zero error are left out of the log plot.
    """
    drawn = _with(runs, "t", *POSITION, *POSITION_REF)
    if not drawn:
        return []

    def draw(ax: Any, key: str, name: str, run: Any, style: dict[str, Any], until: float | None) -> None:
        values = position_error_values(run)
        if values is not None:
            t, err = values
            _line(ax, t, np.where(err > 0, err, np.nan), until, label=name if until is None else None, **style)

    def extra(ax: Any, key: str) -> None:
        ax.set_yscale("log")

    panel = [("err", r"position error $\|\eta_{1d} - \eta_1\|$ [m]")]
    return _stacked(runs, drawn, path_stem, title, panel, draw, height=3.8, extra=extra)


def estimation_error(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Velocity estimation error ``v*_hat - v*`` per axis, three panels (thesis Figs 6.4-6.5).

    Needs ``t`` and, for at least one axis, both ``v*`` and ``v*_hat``.
    """
    panels = [
        (key, label) for key, label in VELOCITY if any(has(r, "t", key, f"{key}_hat") for r in runs.values())
    ]
    if not panels:
        return []

    def draw(ax: Any, key: str, name: str, run: Any, style: dict[str, Any], until: float | None) -> None:
        if has(run, "t", key, f"{key}_hat"):
            t, v, v_hat = paired(run, "t", key, f"{key}_hat")
            _line(ax, t, v_hat - v, until, label=name if until is None else None, alpha=0.85, **style)

    return _stacked(runs, _with(runs, "t"), path_stem, title, panels, draw)


ESTIMATE_FAMILIES: dict[str, tuple[str, str, str]] = {
    "k_r": (r"$\hat k_{{r,{a}}}$", "N m s/rad", "drag coefficient estimate θ̂_kr + β (7.13)"),
    "d": (r"$\hat d_{{{a}}}$", "rad/s²", "disturbance estimate θ̂_d + β (7.13)"),
    "theta": (r"$\hat\theta_{{{a}}}$", "-", "L1 estimate θ̂ (7.24)"),
    "sigma": (r"$\hat\sigma_{{{a}}}$", "rad/s²", "L1 estimate σ̂ (7.24)"),
}
"""Adaptive estimate ``<family>_<axis>_hat`` -> (symbol with ``{a}`` for the axis, unit, description)."""

ESTIMATE_STATES = ("theta_kr_", "theta_d_")
"""Prefixes of the I&I adaptive law's internal states θ̂ of (7.9), left out: its estimates are θ̂ + β."""


def adaptive_estimate_columns(runs: Runs) -> list[str]:
    """Names of the adaptive estimate columns (``*_hat`` other than observer estimates and law states), sorted."""
    found = {
        c
        for run in runs.values()
        for c in run.columns
        if c.endswith("_hat") and c not in OBSERVER_ESTIMATES and not c.startswith(ESTIMATE_STATES)
        and has(run, "t", c)
    }  # fmt: skip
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


def estimate_label(column: str) -> str:
    """Axis label of an adaptive estimate column: its symbol and unit, e.g. ``k̂_r,p [N m s/rad]``."""
    match = re.fullmatch(r"(.+)_([pqr])_hat", column)
    if match and match.group(1) in ESTIMATE_FAMILIES:
        symbol, unit, _ = ESTIMATE_FAMILIES[match.group(1)]
        return f"{symbol.format(a=match.group(2))} [{unit}]"
    return column.removesuffix("_hat")


def parameter_estimates(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Every adaptive estimate ``*_hat`` over time with its true value ``*_true`` (thesis Figs 7.7, 7.12).

    One row per estimate (``k̂_r``, ``d̂``, ``θ̂``, ``σ̂``), one column per body axis p, q, r; each
    variant that has the column is drawn in its style, the matching true value (see
    :func:`true_column_for`) dotted, once when the variants share it. One legend below the grid.
    """
    styles = styles_for(runs)
    runs = _with(runs, "t")
    estimates = adaptive_estimate_columns(runs)
    if not estimates:
        return []
    ncols = min(3, len(estimates))
    nrows = -(-len(estimates) // ncols)
    with figure(figsize=(4.2 * ncols + 0.8, 1.6 + 2.3 * nrows)) as fig:
        grid = fig.subplots(nrows, ncols, squeeze=False, sharex=True)
        axes = list(grid.ravel())
        for ax in axes[len(estimates) :]:
            ax.set_visible(False)
        axes = axes[: len(estimates)]
        handles: dict[str, Any] = {}
        for i, (ax, column) in enumerate(zip(axes, estimates, strict=True)):
            truths: list[np.ndarray] = []
            for name, run in runs.items():
                if not has(run, column):
                    continue
                t, v = paired(run, "t", column)
                _line(ax, t, v, label=f"{name}: estimate", **styles[name])
                true = true_column_for(column, run.columns)
                if true is None or not has(run, "t", true):
                    continue
                t, v = paired(run, "t", true)
                if any(np.array_equal(v, seen, equal_nan=True) for seen in truths):
                    continue  # the same true value as another variant's: drawn once
                label = "true value" if not truths else f"{name}: true value"
                style = {"color": "black"} if not truths else {"color": styles[name]["color"]}
                _line(ax, t, v, linestyle=":", linewidth=1.1, label=label, **style)
                truths.append(v)
            ax.set_ylabel(estimate_label(column))
            ensure_min_span(ax)
            if i + ncols >= len(estimates):
                ax.set_xlabel(TIME_LABEL)
            for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
                handles.setdefault(label, handle)
        mark_divergence_time(axes, runs, {name: style["color"] for name, style in styles.items()})
        fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncols=min(3, len(handles)))
        fig.suptitle(title)
        return save_figure(fig, path_stem)


def rotor_forces(runs: Runs, path_stem: Path, title: str) -> list[Path]:
    """Commanded and applied rotor forces, one panel per rotor.

    The columns ``f1..f4`` are the forces the inverse mixer (4.15) commands, before clipping;
    they can be negative. The rotors apply ``max(f_i, 0)`` (docs/model.md, Rotor mixer): the
    commanded force is drawn thin and faded, the applied one in the run's style, with the 0 N line.
    """
    panels = [
        (key, f"rotor force $f_{key[1:]}$ [N]") for key in ROTOR_FORCES if any(has(r, "t", key) for r in runs.values())
    ]
    if not panels:
        return []

    def draw(ax: Any, key: str, name: str, run: Any, style: dict[str, Any], until: float | None) -> None:
        if not has(run, "t", key):
            return
        t, v = paired(run, "t", key)
        first = until is None and key == panels[0][0]
        commanded = {**style, "linewidth": 0.9, "alpha": 0.55}
        _line(ax, t, v, until, label=f"{name}: commanded (before clipping)" if first else None, **commanded)
        _line(ax, t, np.maximum(v, 0.0), until, label=f"{name}: applied" if first else None, **style)

    def extra(ax: Any, key: str) -> None:
        ax.axhline(0.0, color="black", linestyle=":", linewidth=1.0)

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
    "estimate_label",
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
