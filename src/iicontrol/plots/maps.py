"""Figures of table-valued scenarios: chapter 5 stability map, bound and k sensitivity; chapter 6 trade-off.

A stability-map table (``ch5-stability-map``, thesis 5.4.2) has one row per run
with columns ``controller``, ``amplitude`` (relative amplitude ``A`` of
``k_r(t)`` and ``I_R(t)``), ``frequency_multiplier`` (on both default
frequencies), ``stable`` (bool) and ``diverged_at`` (s or NaN). Several rows at
one grid point (several seeds) are averaged into the fraction of stable runs.
Amplitudes that are not positive cannot sit on the log axis and are left out.

A trade-off table (``ch6-observers`` at matched error-decay rates) has columns
``observer``, ``decay_time`` (s) and ``vel_err_std`` (m/s; a per-axis sequence is
averaged over the axes).

The Theorem 5.2 figure (``ch5-robustness-bound``) and the thrust-coefficient figure
(``ch5-k-sensitivity``) draw those scenarios' ``table.parquet``.

Each function writes ``<path_stem>.png`` and ``<path_stem>.svg`` and returns the
paths, or ``[]`` when the table lacks the columns or rows to draw.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ._common import colour, controller_colour, figure, save_figure

STABLE_COLOUR = "#4daf4a"
UNSTABLE_COLOUR = "#e41a1c"
MAP_COLUMNS = ("controller", "amplitude", "frequency_multiplier", "stable")
AMPLITUDE_LABEL = "relative amplitude A [-]"
FREQUENCY_LABEL = "frequency multiplier [-]"


def _map_rows(table: Any) -> Any | None:
    if table is None or any(c not in table.columns for c in MAP_COLUMNS):
        return None
    rows = table.loc[:, list(MAP_COLUMNS)].copy()
    rows["amplitude"] = rows["amplitude"].astype(float)
    rows["frequency_multiplier"] = rows["frequency_multiplier"].astype(float)
    rows["stable"] = rows["stable"].astype(bool)
    rows = rows[np.isfinite(rows["amplitude"]) & (rows["amplitude"] > 0)]
    rows = rows[np.isfinite(rows["frequency_multiplier"])]
    return rows if len(rows) else None


def _edges(centres: np.ndarray, *, log: bool) -> np.ndarray:
    """Cell edges around sorted, distinct ``centres`` (geometric midpoints when ``log``)."""
    v = np.log(centres) if log else centres.astype(float)
    if v.size == 1:
        half = 0.25 if log else 0.5 * (abs(v[0]) or 1.0)
        e = np.array([v[0] - half, v[0] + half])
    else:
        mid = 0.5 * (v[1:] + v[:-1])
        e = np.concatenate([[v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]])
    return np.exp(e) if log else e


def boundary(rows: Any) -> Any:
    """Smallest unstable amplitude per frequency multiplier of one controller's rows.

    Args:
        rows: Stability-map rows (``amplitude``, ``frequency_multiplier``, ``stable``).

    Returns:
        A :class:`pandas.Series` indexed by frequency multiplier (sorted); NaN
        where no tested amplitude was unstable.

    """
    multipliers = np.sort(rows["frequency_multiplier"].unique())
    unstable = rows[~rows["stable"].astype(bool)]
    smallest = unstable.groupby("frequency_multiplier")["amplitude"].min()
    return smallest.reindex(multipliers)


def stability_heatmap(table: Any, controller: str, path_stem: Path, title: str) -> list[Path]:
    """Stability region of one controller over amplitude (log x) x frequency multiplier (y).

    Cells are green where the runs were stable and red where not (with several
    seeds per point, shaded by the fraction of stable runs); grey cells were not
    run. Black crosses mark the boundary, the smallest unstable amplitude at each
    frequency multiplier.

    Args:
        table: Stability-map table (see the module docstring).
        controller: Value of the ``controller`` column to draw.
        path_stem: Target path without extension.
        title: Figure title.

    Returns:
        The PNG and SVG paths written, or ``[]`` if the table has no rows for ``controller``.

    """
    rows = _map_rows(table)
    if rows is None:
        return []
    rows = rows[rows["controller"] == controller]
    if not len(rows):
        return []
    from matplotlib.colors import LinearSegmentedColormap
    from matplotlib.patches import Patch

    frac = rows.groupby(["frequency_multiplier", "amplitude"])["stable"].mean().unstack("amplitude")
    frac = frac.sort_index().sort_index(axis=1)
    amps = frac.columns.to_numpy(dtype=float)
    mults = frac.index.to_numpy(dtype=float)
    values = np.ma.masked_invalid(frac.to_numpy(dtype=float))
    cmap = LinearSegmentedColormap.from_list(
        "stability", [UNSTABLE_COLOUR, "#ffffbf", STABLE_COLOUR]
    ).with_extremes(bad="#d9d9d9")
    binary = bool(np.all(np.isin(values.compressed(), (0.0, 1.0))))
    with figure(figsize=(8.0, 5.5)) as fig:
        ax = fig.add_subplot()
        mesh = ax.pcolormesh(
            _edges(amps, log=True),
            _edges(mults, log=False),
            values,
            cmap=cmap,
            vmin=0.0,
            vmax=1.0,
            edgecolors="white",
            linewidth=0.3,
        )
        ax.set_xscale("log")
        ax.grid(False)
        edge = boundary(rows).dropna()
        handles = [Patch(color=STABLE_COLOUR, label="stable"), Patch(color=UNSTABLE_COLOUR, label="unstable")]
        if len(edge):
            (line,) = ax.plot(
                edge.to_numpy(),
                edge.index.to_numpy(),
                linestyle="none",
                marker="x",
                color="black",
                label="smallest unstable amplitude",
            )
            handles.append(line)
        if binary:
            ax.legend(handles=handles, loc="best")
        else:
            fig.colorbar(mesh, ax=ax, label="fraction of runs stable [-]")
            if len(handles) > 2:
                ax.legend(handles=handles[2:], loc="best")
        ax.set_xlabel(AMPLITUDE_LABEL)
        ax.set_ylabel(FREQUENCY_LABEL)
        fig.suptitle(title)
        return save_figure(fig, path_stem)


def stability_boundaries(table: Any, path_stem: Path, title: str) -> list[Path]:
    """Stability boundary of every controller in the table, overlaid.

    The boundary at a frequency multiplier is the smallest amplitude at which
    the controller was unstable; where every tested amplitude was stable, a
    hollow right-pointing triangle at the largest tested amplitude says so.

    Args:
        table: Stability-map table (see the module docstring).
        path_stem: Target path without extension.
        title: Figure title.

    Returns:
        The PNG and SVG paths written, or ``[]`` if the table has no usable rows.

    """
    rows = _map_rows(table)
    if rows is None:
        return []
    with figure(figsize=(8.0, 5.5)) as fig:
        ax = fig.add_subplot()
        for controller in dict.fromkeys(rows["controller"]):
            own = rows[rows["controller"] == controller]
            edge = boundary(own)
            c = controller_colour(str(controller))
            if edge.notna().any():
                ax.plot(edge.to_numpy(), edge.index.to_numpy(), marker="o", color=c, label=str(controller))
            never = edge[edge.isna()].index.to_numpy()
            if never.size:
                largest = float(own["amplitude"].max())
                ax.plot(
                    np.full(never.size, largest),
                    never,
                    linestyle="none",
                    marker=">",
                    markerfacecolor="none",
                    markersize=9,
                    color=c,
                    label=f"{controller}: stable up to A = {largest:.3g}",
                )
        ax.set_xscale("log")
        ax.set_xlabel(f"smallest unstable {AMPLITUDE_LABEL}")
        ax.set_ylabel(FREQUENCY_LABEL)
        ax.legend(loc="best")
        fig.suptitle(title)
        return save_figure(fig, path_stem)


def _scalar(value: Any) -> float:
    arr = np.asarray(value, dtype=float)
    return float(arr.mean()) if arr.size else float("nan")


def tradeoff(table: Any, path_stem: Path, title: str) -> list[Path]:
    """Velocity estimation error std against error-decay time, one line per observer (log axes).

    The chapter 6 trade-off: a faster observer (short decay time) passes more
    measurement noise into its estimate.

    Args:
        table: Table with columns ``observer``, ``decay_time`` (s), ``vel_err_std`` (m/s).
        path_stem: Target path without extension.
        title: Figure title.

    Returns:
        The PNG and SVG paths written, or ``[]`` if the table lacks the columns or positive values.

    """
    needed = ("observer", "decay_time", "vel_err_std")
    if table is None or any(c not in table.columns for c in needed):
        return []
    frame = table.loc[:, list(needed)].copy()
    frame["decay_time"] = frame["decay_time"].astype(float)
    frame["vel_err_std"] = [_scalar(v) for v in frame["vel_err_std"]]
    frame = frame[(frame["decay_time"] > 0) & (frame["vel_err_std"] > 0)]
    if not len(frame):
        return []
    with figure(figsize=(7.5, 5.5)) as fig:
        ax = fig.add_subplot()
        for i, observer in enumerate(dict.fromkeys(frame["observer"])):
            own = frame[frame["observer"] == observer].sort_values("decay_time")
            ax.plot(own["decay_time"], own["vel_err_std"], marker="o", color=colour(i), label=str(observer))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("estimation error decay time [s]")
        ax.set_ylabel("velocity estimation error std [m/s]")
        ax.legend(loc="best")
        fig.suptitle(title)
        return save_figure(fig, path_stem)


def bound_vs_simulation(
    table: Any, certified_amplitude: float, tolerated_amplitude: float | None, path_stem: Path, title: str
) -> list[Path]:
    """Corrected bound b, printed b and simulated limsup ‖e‖ against the amplitude (log-log, ``ch5-robustness-bound``).

    Args:
        table: One row per amplitude: ``amplitude``, ``limsup_e``, ``certified``, ``b``, ``b_thesis``.
        certified_amplitude: Largest amplitude Theorem 5.2 (corrected) certifies.
        tolerated_amplitude: Smallest simulated amplitude that was not stable (None: none).
        path_stem: Output path without suffix.
        title: Figure title.

    """
    rows = table[table["amplitude"] > 0]
    with figure(figsize=(8.0, 5.5)) as fig:
        ax = fig.add_subplot()
        ax.plot(
            rows["amplitude"], rows["limsup_e"], marker="o", color=colour(0), label="simulated limsup ||e||"
        )
        cert = rows[rows["certified"]]
        ax.plot(cert["amplitude"], cert["b"], marker="s", color=colour(1), label="bound b (5.58, corrected)")
        ax.plot(
            cert["amplitude"],
            cert["b_thesis"],
            marker="^",
            linestyle=":",
            color=colour(3),
            label="b as printed (5.58, wrong)",
        )
        ax.axvline(certified_amplitude, color=colour(1), linestyle="--", label="largest certified A")
        if tolerated_amplitude is not None:
            ax.axvline(
                tolerated_amplitude,
                color=colour(0),
                linestyle="--",
                label="smallest A not stable (simulation)",
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("relative amplitude A of k_r(t), I_R(t) [-]")
        ax.set_ylabel("||e|| = ||(e1, e2)|| [rad, rad/s]")
        ax.legend(loc="best")
        fig.suptitle(title)
        return save_figure(fig, path_stem)


def k_sensitivity(table: Any, path_stem: Path, title: str) -> list[Path]:
    """Maximum position error over t in [20, 30] s against k / k_default, per controller and assumption.

    Args:
        table: ``ch5-k-sensitivity`` rows: ``variant``, ``assumption`` (``baseline``, ``consistent``,
            ``mismatched``), ``k_factor``, ``pos_err_max_20_30`` (m).
        path_stem: Output path without suffix.
        title: Figure title.

    """
    import pandas as pd

    with figure(figsize=(7.5, 5.0)) as fig:
        ax = fig.add_subplot()
        for variant in dict.fromkeys(table["variant"]):
            own = table[table["variant"] == variant]
            baseline = own[own["assumption"] == "baseline"]
            for assumption, style in (("consistent", "-"), ("mismatched", "--")):
                rows = pd.concat([own[own["assumption"] == assumption], baseline], ignore_index=True).sort_values(
                    "k_factor"
                )
                if len(rows) > len(baseline):
                    ax.plot(
                        rows["k_factor"],
                        rows["pos_err_max_20_30"],
                        marker="o",
                        linestyle=style,
                        color=controller_colour(str(variant)),
                        label=f"{variant}, {assumption}",
                    )
        ax.set_xscale("log", base=2)
        ax.set_xlabel("plant thrust coefficient k / 3.13e-5 [-]")
        ax.set_ylabel("max position error, t in [20, 30] s [m]")
        ax.legend(loc="best")
        fig.suptitle(title)
        return save_figure(fig, path_stem)
