"""Figures of a tuning (``iicontrol tune``, docs/tuning.md): convergence and the Pareto front.

The history table has one row per evaluated candidate with columns ``evaluation``, the tuned
keys, the objective metrics, ``feasible`` and ``best_so_far`` (single-objective score). Each
function writes ``<path_stem>.png`` and ``<path_stem>.svg`` and returns the paths.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ._common import colour, figure, save_figure


def convergence(history: Any, objective: str, path_stem: Path, title: str,
                default: float | None = None) -> list[Path]:  # fmt: skip
    """Every feasible candidate's objective and the best so far against the evaluation number (log scale)."""
    h = history
    ok = h["feasible"].to_numpy(bool)
    y = h[objective].to_numpy(float)
    n = h["evaluation"].to_numpy(int) + 1
    best = np.where(ok, y, np.inf)
    best = np.minimum.accumulate(best)
    with figure(figsize=(8.0, 4.5)) as fig:
        ax = fig.subplots()
        ax.scatter(n[ok], y[ok], s=10, color=colour(0), alpha=0.5, label="feasible candidate")
        if (~ok).any():
            ax.scatter(n[~ok], np.full((~ok).sum(), np.nanmax(y[ok]) if ok.any() else 1.0), s=10, marker="x",
                       color="#999999", label="infeasible (diverged or constraint)")  # fmt: skip
        finite = np.isfinite(best)
        ax.step(n[finite], best[finite], where="post", color=colour(1), lw=2, label="best so far")
        if default is not None and np.isfinite(default):
            ax.axhline(default, color="k", ls="--", lw=1, label="scenario's gains")
        ax.set_yscale("log")
        ax.set_xlabel("evaluation")
        ax.set_ylabel(objective)
        ax.set_title(title)
        ax.legend(loc="upper right", fontsize=8)
        return save_figure(fig, path_stem)


def pareto(history: Any, objectives: Sequence[str], front: Any, chosen: Mapping[str, float], path_stem: Path,
           title: str, default: Mapping[str, float] | None = None) -> list[Path]:  # fmt: skip
    """Feasible candidates of a two-objective tuning, the Pareto front and the chosen (knee) point."""
    a, b = objectives
    ok = history["feasible"].to_numpy(bool)
    with figure(figsize=(6.5, 5.0)) as fig:
        ax = fig.subplots()
        ax.scatter(history[a][ok], history[b][ok], s=10, color="#bbbbbb", label="feasible candidate")
        f = front.sort_values(a)
        ax.plot(f[a], f[b], "o-", color=colour(0), ms=4, label="Pareto front")
        ax.plot([chosen[a]], [chosen[b]], "*", color=colour(1), ms=14, label="chosen (knee)")
        if default is not None and all(default.get(k) is not None for k in (a, b)):
            ax.plot([default[a]], [default[b]], "s", color="k", ms=7, label="scenario's gains")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(a)
        ax.set_ylabel(b)
        ax.set_title(title)
        ax.legend(fontsize=8)
        return save_figure(fig, path_stem)
