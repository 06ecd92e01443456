"""Every time-series column of a quadrotor run, with its unit, description and thesis reference.

Built from the block declarations (:data:`iicontrol.quadrotor.layout.LOG_QUANTITIES` and each
controller row's log slots, :mod:`iicontrol.quadrotor.controllers.registry`); nothing here
restates a unit. The controller slots ``ctrl0 … ctrl11`` of the log row appear under the names
the selected controller gives them, and the internal column ``u3_prime`` (kept for the
divergence rule) is not written, so neither is listed. Each entry's ``thesis_ref`` carries the
equation it comes from and, where the column reproduces one, the thesis figures it is drawn in
(:data:`THESIS_FIGURES`). The metrics are declared beside the code that computes them
(:data:`iicontrol.quadrotor.simulate.METRICS`).
"""

from __future__ import annotations

from ..sim.blocks import Quantity
from .controllers.registry import LOG_SLOTS, ROWS, controller_row
from .layout import LOG_QUANTITIES

_PATH = "Figs 5.2-5.3, 5.6-5.7, 5.10-5.13, 5.18-5.19, 6.2-6.3, 7.3-7.4, 7.8-7.9"
_ANGLES = "Figs 5.4-5.5, 5.14-5.15, 6.6-6.7, 7.5, 7.10"
_INPUTS = "Figs 5.8-5.9, 5.16-5.17, 7.6, 7.11"

#: Column -> the thesis figures that plot it.
THESIS_FIGURES: dict[str, str] = {
    **{name: _PATH for name in ("x", "y", "z", "x_ref", "y_ref", "z_ref")},
    **{name: _ANGLES for name in ("phi", "theta", "psi", "phi_ref", "theta_ref", "psi_ref")},
    **{name: _INPUTS for name in ("thrust", "tau_p", "tau_q", "tau_r")},
    **{f"v{axis}_hat": "Figs 6.4-6.5 (as v̂ − v)" for axis in "xyz"},
    **{f"{name}_{axis}_hat": "Fig. 7.7" for name in ("k_r", "d") for axis in "pqr"},
    **{f"{name}_{axis}_hat": "Fig. 7.12" for name in ("theta", "sigma") for axis in "pqr"},
}

#: Columns of the log row that no run writes (the controller slots are renamed, u3_prime is internal).
_NOT_WRITTEN = frozenset({"u3_prime"} | {f"ctrl{i}" for i in range(LOG_SLOTS)})


def _with_figures(q: Quantity) -> Quantity:
    figures = THESIS_FIGURES.get(q.name)
    if not figures:
        return q
    return q._replace(thesis_ref=f"{q.thesis_ref}; {figures}" if q.thesis_ref else figures)


def _true_column(new: str, source: Quantity) -> Quantity:
    return source._replace(name=new, description=f"{source.description} (beside its estimate)")


def column_quantities(controller: str | None = None) -> dict[str, Quantity]:
    """Return the quantities of the columns a run can write, by column name.

    Args:
        controller: An ``inner.controller`` name: that controller's log slots only. None: the
            slots of every controller (the names are distinct across controllers).

    Returns:
        Column name -> :class:`~iicontrol.sim.blocks.Quantity`, ``t`` first, in log-row order.

    Raises:
        ValueError: If two controllers declare the same slot name with different units.

    """
    rows = ROWS if controller is None else (controller_row(controller),)
    table = {q.name: _with_figures(q) for q in LOG_QUANTITIES if q.name not in _NOT_WRITTEN}
    for row in rows:
        for q in row.logs:
            known = table.get(q.name)
            if known is not None and known.unit != q.unit:
                raise ValueError(f"column {q.name!r}: unit {q.unit!r} of {row.name} differs from {known.unit!r}")
            table.setdefault(q.name, _with_figures(q))
        for new, source in row.true_columns:
            table.setdefault(new, _true_column(new, table[source]))
    return table
