"""Shared plumbing for the figure modules: figures, colours, divergence marks, atomic saving.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas, never
through ``pyplot``: nothing global (backend, figure registry) changes, so the
functions are safe to call from library code and from several threads, and no
figure is left open. Matplotlib is imported only inside functions, so importing
:mod:`iicontrol.plots` stays cheap.

Output is deterministic: the SVG id salt is fixed (``svg.hashsalt``) and no date
is written into the SVG metadata, so the same data give byte-identical files.

Styles: every controller has one colour in every figure (:func:`controller_colour`, keyed by
the run's controller and observer), and the runs drawn on one figure get distinct line styles
(solid, dashed, dash-dot, dotted; the first one wider), so a curve that lies on another one
stays visible. Numbers on the axes are written without an offset (``axes.formatter.useoffset``
off) and a y range is never narrower than :data:`MIN_RELATIVE_SPAN` of its largest magnitude
(:func:`ensure_min_span`), so round-off noise is not blown up to fill a panel.
"""

from __future__ import annotations

import contextlib
import math
import zlib
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..io import atomic_write_path

PNG_DPI = 120
"""Resolution of the PNG files, dots per inch."""

_RC = {
    "svg.hashsalt": "iicontrol",
    "svg.fonttype": "path",
    "path.simplify": True,
    "path.simplify_threshold": 0.2,
    "agg.path.chunksize": 20000,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "legend.fontsize": "small",
    "axes.titlesize": "medium",
    "axes.formatter.useoffset": False,
    "figure.autolayout": False,
    "figure.constrained_layout.use": False,
}

_COLOURS = (
    "#1f77b4",
    "#d62728",
    "#2ca02c",
    "#ff7f0e",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#17becf",
    "#7f7f7f",
    "#bcbd22",
)

CONTROLLER_COLOURS: dict[str, str] = {
    "ii": "#1f77b4",
    "backstepping": "#d62728",
    "ii-adaptive": "#2ca02c",
    "l1-adaptive": "#ff7f0e",
    "ii-literal": "#9467bd",
    "euler-pid": "#8c564b",
    "ideal": "#7f7f7f",
    "ii + ii observer": "#17becf",
    "ii + luenberger observer": "#e377c2",
}
"""Colour of each controller (with its observer, where one is used), the same in every figure."""

LINESTYLES: tuple[Any, ...] = ("-", (0, (5, 2)), (0, (6, 2, 1.5, 2)), (0, (1.5, 1.5)), (0, (10, 3)))
"""Line style of the first, second, ... run drawn on one figure (cycled)."""

FIRST_LINEWIDTH = 2.2
"""Width of the first run's (solid) line; the others are drawn narrower on top of it."""
LINEWIDTH = 1.3

REFERENCE_STYLE: dict[str, Any] = {"color": "black", "linestyle": "--", "linewidth": 1.2}
"""Line style of a reference (desired) signal drawn on its own (paths)."""

TIME_LABEL = "time t [s]"

TRANSIENT_WINDOW_S = 1.5
"""Length of the zoomed transient panel beside a time-series panel, s (from the first sample)."""
TRANSIENT_MIN_RATIO = 8.0
"""The transient panel is drawn when the run is at least this many windows long."""

MIN_RELATIVE_SPAN = 1e-3
"""Smallest y range of a linear panel, relative to the largest magnitude drawn on it."""
MIN_ABSOLUTE_SPAN = 1e-9
"""Smallest y range of a linear panel, in the panel's unit (values that are all round-off near 0)."""


def colour(index: int) -> str:
    """Colour of the ``index``-th entry of a table-valued figure (cycled)."""
    return _COLOURS[index % len(_COLOURS)]


def method_of(run: Any) -> str:
    """Return the controller a run used, with its observer: ``"ii"``, ``"ii + luenberger observer"``.

    Read from the run's resolved configuration (``inner.controller``, ``observer.kind``); a run
    without one (a hand-made :class:`~iicontrol.sim.result.Result`) is known by its name.
    """
    config = getattr(run, "config", None) or {}
    controller = (config.get("inner") or {}).get("controller")
    if not controller:
        return str(getattr(run, "name", ""))
    observer = (config.get("observer") or {}).get("kind", "none")
    return str(controller) if observer in (None, "none") else f"{controller} + {observer} observer"


def controller_colour(method: str) -> str:
    """Colour of a controller (a key of :data:`CONTROLLER_COLOURS`, else a fixed pick from the palette).

    The pick for an unlisted name depends on the name only, so it is the same in every figure.
    """
    known = CONTROLLER_COLOURS.get(method)
    if known is not None:
        return known
    return _COLOURS[zlib.crc32(method.encode()) % len(_COLOURS)]


def styles_for(runs: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Line style of each run of a figure: its controller's colour, a line style by its position.

    Args:
        runs: Variant name -> run, in drawing order.

    Returns:
        Variant name -> ``{"color", "linestyle", "linewidth"}`` (keyword arguments of ``Axes.plot``).

    """
    return {
        name: {
            "color": controller_colour(method_of(run)),
            "linestyle": LINESTYLES[i % len(LINESTYLES)],
            "linewidth": FIRST_LINEWIDTH if i == 0 else LINEWIDTH,
        }
        for i, (name, run) in enumerate(runs.items())
    }


def colours_for(runs: Mapping[str, Any]) -> dict[str, str]:
    """Map each variant name to its controller's colour."""
    return {name: style["color"] for name, style in styles_for(runs).items()}


def ensure_min_span(ax: Any, *, floor: float = MIN_ABSOLUTE_SPAN, relative: float = MIN_RELATIVE_SPAN) -> None:
    """Widen the y range of a linear axis to at least ``max(relative * max|y|, floor)``, about its centre.

    Keeps a constant estimate with round-off noise (1e-13) a flat line instead of a panel of noise.
    """
    if ax.get_yscale() != "linear":
        return
    lo, hi = ax.get_ylim()
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return
    span = max(relative * max(abs(lo), abs(hi)), floor)
    if hi - lo < span:
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - 0.5 * span, mid + 0.5 * span)


def transient_end(runs: Mapping[str, Any], window: float = TRANSIENT_WINDOW_S) -> float | None:
    """End time of the zoomed transient panel, or None when the runs are too short to need one."""
    starts, ends = [], []
    for run in runs.values():
        if has(run, "t"):
            t = col(run, "t")
            t = t[np.isfinite(t)]
            if t.size:
                starts.append(t[0])
                ends.append(t[-1])
    if not starts:
        return None
    t0, t1 = min(starts), max(ends)
    return t0 + window if t1 - t0 >= TRANSIENT_MIN_RATIO * window else None


def time_grid(fig: Any, nrows: int, *, transient: bool) -> tuple[list[Any], list[Any]]:
    """Stacked time-series panels sharing the time axis, with an optional narrow transient column.

    Returns:
        ``(full, zoom)``: the full-length axes (top to bottom) and the transient axes beside them
        (empty when ``transient`` is False).

    """
    if not transient:
        return list(fig.subplots(nrows, 1, sharex=True, squeeze=False)[:, 0]), []
    grid = fig.subplots(nrows, 2, sharex="col", squeeze=False, gridspec_kw={"width_ratios": (3.2, 1.0)})
    return list(grid[:, 0]), list(grid[:, 1])


@contextlib.contextmanager
def figure(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] = (8.0, 5.0)) -> Iterator[Any]:
    """Yield a new Agg-backed :class:`~matplotlib.figure.Figure` under the package's rc settings.

    The figure must be saved (:func:`save_figure`) inside the ``with`` block, so
    that the same settings apply when it is drawn.
    """
    import matplotlib
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    with matplotlib.rc_context(_RC):
        fig = Figure(figsize=figsize, layout="constrained")
        FigureCanvasAgg(fig)
        yield fig  # not cleared afterwards (that resets every axes): no registry holds it, it is garbage once saved


def save_figure(fig: Any, path_stem: Path) -> list[Path]:
    """Save ``fig`` as ``<path_stem>.png`` and ``<path_stem>.svg``, each atomically.

    Each file is written under a temporary name in the target directory and
    renamed into place, so a reader never sees a half-written figure. The
    figure's layout is solved once, at the PNG's resolution (as saving the PNG
    would solve it), and kept for both files; with the layout already solved,
    each file is drawn once (``savefig`` draws a figure that has a layout engine
    twice: once to solve it, once to write it).

    Args:
        fig: The figure to save.
        path_stem: Target path without extension; its directory is created if missing.

    Returns:
        The two paths written, PNG first.

    """
    path_stem = Path(path_stem)
    engine = fig.get_layout_engine()
    if engine is not None:
        screen_dpi = fig.dpi
        fig.dpi = PNG_DPI
        try:
            engine.execute(fig)
        finally:
            fig.dpi = screen_dpi
        fig.set_layout_engine(None)  # None, not "none": a placeholder engine would still make savefig draw twice
    written = []
    for fmt, kwargs in (
        ("png", {"dpi": PNG_DPI, "metadata": {"Software": None}}),
        ("svg", {"metadata": {"Date": None}}),
    ):
        target = path_stem.with_name(f"{path_stem.name}.{fmt}")
        with atomic_write_path(target) as tmp:
            fig.savefig(tmp, format=fmt, **kwargs)
        written.append(target)
    return written


def has(run: Any, *names: str) -> bool:
    """Return whether ``run`` has every column in ``names``, each with at least one sample."""
    cols = run.columns
    return all(n in cols and np.size(cols[n]) > 0 for n in names)


def col(run: Any, name: str) -> np.ndarray:
    """Column ``name`` of ``run`` as a float array, non-finite values replaced by NaN (gaps)."""
    values = np.asarray(run.columns[name], dtype=float).ravel()
    return np.where(np.isfinite(values), values, np.nan)


def paired(run: Any, *names: str) -> list[np.ndarray]:
    """Columns ``names`` of ``run`` cut to their common length (runs stopped at divergence)."""
    arrays = [col(run, n) for n in names]
    n = min(a.size for a in arrays)
    return [a[:n] for a in arrays]


MAX_LINE_POINTS = 2000
"""Time series longer than this are thinned (min/max per bucket) before drawing."""


def decimate(
    t: np.ndarray, v: np.ndarray, max_points: int = MAX_LINE_POINTS
) -> tuple[np.ndarray, np.ndarray]:
    """Thin a time series for drawing, keeping each bucket's smallest and largest sample.

    The kept points are actual samples, so peaks and chattering show as in the full
    series; at the figure's resolution the line looks the same and the SVG stays small.

    Args:
        t: Sample times, shape (n,).
        v: Values, shape (n,); NaN marks a gap.
        max_points: Largest number of points to keep.

    Returns:
        ``(t, v)`` restricted to the kept samples (unchanged when ``n <= max_points``).

    """
    n = v.size
    if n <= max_points:
        return t, v
    buckets = max(max_points // 2, 1)
    size = -(-n // buckets)
    padded = np.full(buckets * size, np.nan)
    padded[:n] = v
    blocks = padded.reshape(buckets, size)
    offsets = np.arange(buckets) * size
    lo = np.argmin(np.where(np.isnan(blocks), np.inf, blocks), axis=1) + offsets
    hi = np.argmax(np.where(np.isnan(blocks), -np.inf, blocks), axis=1) + offsets
    keep = np.unique(np.concatenate([[0, n - 1], np.minimum(lo, n - 1), np.minimum(hi, n - 1)]))
    return t[keep], v[keep]


def diverged(run: Any) -> bool:
    """Return whether the run's metrics say it diverged."""
    return str(run.metrics.get("status", "ok")) == "diverged"


def divergence_time(run: Any) -> float | None:
    """Time at which the run diverged, or None (falls back to its last finite time sample)."""
    if not diverged(run):
        return None
    at = run.metrics.get("diverged_at")
    if at is not None and math.isfinite(float(at)):
        return float(at)
    if has(run, "t"):
        t = col(run, "t")
        finite = t[np.isfinite(t)]
        if finite.size:
            return float(finite[-1])
    return None


def divergence_label(name: str, run: Any) -> str:
    """Legend text ``"<name>: diverged (<reason>) at t = <time> s"``."""
    reason = run.metrics.get("diverged_reason")
    at = divergence_time(run)
    text = f"{name}: diverged"
    if reason:
        text += f" ({reason})"
    if at is not None:
        text += f" at t = {at:.3f} s"
    return text


def mark_divergence_time(
    axes: Sequence[Any], runs: Mapping[str, Any], colours: Mapping[str, str], *, label: bool = True
) -> None:
    """Draw a dashed vertical line at each diverged run's divergence time on every axis.

    Only the first axis carries the legend label (none when ``label`` is False), so the legend lists it once.
    """
    for name, run in runs.items():
        at = divergence_time(run)
        if at is None:
            continue
        for i, ax in enumerate(axes):
            ax.axvline(
                at,
                color=colours[name],
                linestyle=(0, (4, 3)),
                linewidth=1.0,
                alpha=0.8,
                label=divergence_label(name, run) if label and i == 0 else None,
            )


def last_finite(*arrays: np.ndarray) -> tuple[float, ...] | None:
    """Return the last sample at which all ``arrays`` are finite, or None."""
    ok = np.logical_and.reduce([np.isfinite(a) for a in arrays])
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return None
    return tuple(float(a[idx[-1]]) for a in arrays)


def reference_run(runs: Mapping[str, Any], *names: str) -> Any | None:
    """Return the run with the longest record of the reference columns ``names`` (None if none).

    Variants of a scenario share their reference; a run that stopped at its
    divergence has a shorter record of it.
    """
    best, best_len = None, -1
    for run in runs.values():
        if has(run, *names):
            n = min(np.size(run.columns[c]) for c in names)
            if n > best_len:
                best, best_len = run, n
    return best


def finish_time_axes(axes: Sequence[Any], fig: Any, title: str) -> None:
    """Label the bottom axis with time, put one legend on the first axis, and set the title."""
    axes[-1].set_xlabel(TIME_LABEL)
    handles, labels = axes[0].get_legend_handles_labels()
    if handles:
        axes[0].legend(loc="best")
    fig.suptitle(title)
