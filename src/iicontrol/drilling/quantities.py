"""Every column and metric of a drilling run, with its unit, description and thesis reference.

The independent variable is the drilled distance ``s`` (m; the thesis's ``m``), so
divergence points, windows and integrals are in metres, not seconds (docs/model.md,
Drilling plant and Drilling metrics). The estimate columns depend on the controller: the
I&I adaptive law estimates θ1 … θ4 of (8.3)-(8.4), the L1 law θ0, θ1, θ2, σ, ω of (8.20)
(docs/model.md, Drilling controllers), so the same name can mean two different parameters;
:func:`column_quantities` gives one controller's meaning, or both joined.
"""

from __future__ import annotations

import re

from ..sim.blocks import Quantity

_FIGS = "Figs 8.2-8.8"

#: Columns every drilling run writes (kernel column order).
COMMON_COLUMNS: tuple[Quantity, ...] = (
    Quantity("s", "m", "drilled distance (the thesis's m), the independent variable", "(8.1)"),
    Quantity("H", "m", "lateral displacement of the borehole", f"(8.1); {_FIGS}"),
    Quantity("H_ref", "m", "reference displacement", f"(8.6); {_FIGS}"),
    Quantity("Psi", "rad", "borehole propagation angle Ψ = dH/ds", "(8.1)"),
    Quantity("Psi_ref", "rad", "reference propagation angle Ψ_ref = dH_ref/ds", "(8.6)"),
    Quantity("F_pad", "N", "pad force (the control input, saturated at |F_pad| <= 1e7 N)", f"(8.1), (8.33); {_FIGS}"),
    Quantity("H_err", "m", "tracking error H − H_ref", _FIGS),
    Quantity("H_b", "m", "delayed displacement H(s − b)", "(8.1)"),
    Quantity("H_d", "m", "delayed displacement H(s − d)", "(8.1)"),
    Quantity("K_anis", "-", "true rock anisotropy coefficient", "(8.1), (8.31)"),
    Quantity("WOB", "N", "true weight on bit", "(8.1), (8.31)"),
    Quantity("C_f", "-", "flex coefficient C_f under the reading plant.cf_formula (docs/model.md)", "(8.1)"),
)  # fmt: skip

_II = (
    ("theta1", "1/m", "θ1 = C_f (1/b − 1/d)"),
    ("theta2", "1/m", "θ2 = −(1 + C_f)/b"),
    ("theta3", "1/m", "θ3 = C_f/d"),
    ("theta4", "-", "θ4 = WOB_n K_anis,n/(WOB K_anis), the input-gain ratio"),
)
_L1 = (
    ("theta0", "1/m", "θ0 = A0 + a_m"),
    ("theta1", "1/m", "θ1 = A1 = −(1 + C_f)/b"),
    ("theta2", "1/m", "θ2 = A2 = C_f/d"),
    ("sigma", "-", "σ = (1 + C_f) V/b, the input disturbance"),
    ("omega", "-", "ω = θ4, the input-gain ratio"),
)


def _estimates(entries: tuple[tuple[str, str, str], ...], ref: str, figures: str) -> tuple[Quantity, ...]:
    hats = tuple(Quantity(f"{n}_hat", u, f"estimate of {d}", f"{ref}; {figures}") for n, u, d in entries)
    return hats + tuple(Quantity(n, u, f"true {d}", ref) for n, u, d in entries)


#: Columns of each controller beyond :data:`COMMON_COLUMNS`: estimates (θ̂ + β for I&I) and their true values.
CONTROLLER_COLUMNS: dict[str, tuple[Quantity, ...]] = {
    "ii-adaptive": _estimates(_II, "(8.3)-(8.4), (8.12)", "Figs 8.2-8.4"),
    "l1-adaptive": (
        *_estimates(_L1, "(8.20), (8.24)", "Figs 8.5-8.8"),
        Quantity("x_hat", "m", "state predictor x̂ of the displacement", "(8.23)"),
    ),
    "known-parameters": (),
    "open-loop": (),
}

#: The metrics of a drilling run (docs/model.md, Drilling metrics); absent where not applicable.
METRICS: tuple[Quantity, ...] = (
    Quantity("status", "-", "ok, or diverged (docs/model.md, Exit status)"),
    Quantity("diverged_at", "m", "drilled distance at which the run diverged (None when ok)"),
    Quantity("diverged_reason", "-", "exit-status message (None when ok)"),
    Quantity("H_err_max_150_200", "m", "largest |H − H_ref| over s in [150, 200] m (sim.metrics_window)", "8.4"),
    Quantity("H_err_max", "m", "largest |H − H_ref| over the run"),
    Quantity("H_err_rms", "m", "RMS of H − H_ref over the run"),
    Quantity("effort_F_pad", "N^2 m", "control energy ∫ F_pad² ds", "8.4-8.5"),
    Quantity("F_pad_max", "N", "largest |F_pad|", "8.4-8.5"),
    Quantity("tv_F_pad", "N", "total variation Σ |ΔF_pad| (smoothness)"),
    Quantity("s_end", "m", "last step point reached"),
    Quantity("l1_condition", "-", "L1 design condition product ‖G‖_L1 L of (8.29) (must be < 1)", "(8.29), (8.35)"),
    Quantity("l1_condition_satisfied", "-", "whether the L1 design condition holds", "(8.29)"),
    Quantity("estimates_final", "see the *_hat columns", "final estimates by name (θ̂ + β for I&I)"),
    Quantity("true_final", "see the estimate columns", "true parameter values at the end of the run"),
)

_WINDOW = re.compile(r"^H_err_max_(?P<lo>[0-9.e+-]+)_(?P<hi>[0-9.e+-]+)$")


def window_metric(name: str) -> Quantity | None:
    """Return the quantity of a window-maximum metric ``H_err_max_<lo>_<hi>`` for any ``sim.metrics_window``."""
    match = _WINDOW.match(name)
    if match is None:
        return None
    lo, hi = match.group("lo"), match.group("hi")
    return Quantity(name, "m", f"largest |H − H_ref| over s in [{lo}, {hi}] m (sim.metrics_window)", "8.4")


def column_quantities(controller: str | None = None) -> dict[str, Quantity]:
    """Return the quantities of the columns a drilling run can write, by column name.

    Args:
        controller: An ``inner.controller`` name: its columns only. None: every controller's,
            with the descriptions of a name two controllers use joined (their units agree).

    Returns:
        Column name -> :class:`~iicontrol.sim.blocks.Quantity`, in column order.

    Raises:
        KeyError: For an unknown controller name.
        ValueError: If two controllers give one column different units.

    """
    table = {q.name: q for q in COMMON_COLUMNS}
    owners: dict[str, list[tuple[str, Quantity]]] = {}
    for name in list(CONTROLLER_COLUMNS) if controller is None else [controller]:
        for q in CONTROLLER_COLUMNS[name]:
            owners.setdefault(q.name, []).append((name, q))
    for column, entries in owners.items():
        first = entries[0][1]
        if any(q.unit != first.unit for _, q in entries):
            raise ValueError(f"column {column!r}: the controllers {[n for n, _ in entries]} give it different units")
        if len({q.description for _, q in entries}) == 1:
            table[column] = first
        else:
            table[column] = first._replace(
                description="; ".join(f"{n}: {q.description}" for n, q in entries),
                thesis_ref="; ".join(f"{n}: {q.thesis_ref}" for n, q in entries),
            )
    return table


def metric_quantities() -> dict[str, Quantity]:
    """Return :data:`METRICS` by name."""
    return {q.name: q for q in METRICS}
