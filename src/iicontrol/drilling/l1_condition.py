"""The drilling L1 design condition (thesis (8.29)), with the corrected norm of (8.35) (docs/errata.md, chapter 8).

``max_{ω ∈ [ω_l, ω_u]} ‖G_ω‖_L1 · (θmax,0 + θmax,1 + θmax,2) < 1`` with
``G_ω = −s/((s + a_m)(s + ω k))`` (8.28), (8.30), ``[ω_l, ω_u]`` the range of the
true ω = θ4 over the parameter box and θmax,i the largest |θ_i| over that box.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..adaptive.l1_norm import check_positive, first_order_l1_norm
from ..errors import ConfigError
from .model import theta_box

THESIS_835_VALUE = 9.0181e-17
"""The value the thesis prints for (8.35); docs/errata.md (chapter 8) shows it is implausible."""


def drilling_l1_condition(
    *,
    a_m: float = 2.0,
    k: float = 20.0,
    omega_range: Sequence[float] | None = None,
    theta_max: Sequence[float] | None = None,
    K_anis_range: Sequence[float] = (1.0, 10.0),
    WOB_range: Sequence[float] = (5e4, 8.9e4),
    cf_formula: str = "regularized",
    params: Any = None,
    n_omega: int = 801,
) -> dict[str, Any]:
    """Chapter 8's L1 condition (8.29), evaluated over the parameter box of (8.31).

    ``max_{ω ∈ [ω_l, ω_u]} ‖G_ω‖_L1 · Σ_i θmax,i < 1`` with
    ``G_ω = −s/((s + a_m)(s + ω k))`` (8.28), (8.30).

    Args:
        a_m: Reference-model pole a_m > 0, 1/m.
        k: Filter gain k > 0.
        omega_range: [ω_l, ω_u]; default the range of the true θ4 over the box ([1, 17.8]).
        theta_max: (θmax,0, θmax,1, θmax,2); default the largest |θ_i| over the box.
        K_anis_range: Parameter box in K_anis.
        WOB_range: Parameter box in WOB, N.
        cf_formula: C_f reading (for the default box).
        params: :class:`~iicontrol.drilling.model.DrillingParams` (geometry, nominal point).
        n_omega: Grid size for the maximum over ω (end points included).

    Returns:
        ``{"norm_max", "omega_at_max", "norm_at_bounds", "theta_max", "theta_max_sum", "product",
        "satisfied", "omega_range", "singular", "thesis_value", "filter_bandwidth_for_thesis_value"}``.

    Raises:
        ConfigError: On a non-positive a_m, k or an empty ω range.

    """
    a_m = check_positive("a_m", a_m)
    k = check_positive("k", k)
    if theta_max is None or omega_range is None:
        box = theta_box(
            a_m=a_m, K_anis_range=K_anis_range, WOB_range=WOB_range, cf_formula=cf_formula, params=params
        )
    else:
        box = {"theta_max": [], "omega_range": None, "C_f_range": None, "singular": False}
    if theta_max is not None:
        tm = [float(v) for v in theta_max]
        if len(tm) != 3 or any(not (v >= 0) for v in tm):
            raise ConfigError(f"theta_max: expected 3 values >= 0, got {theta_max!r}")
        box["theta_max"] = tm
    wl, wu = (float(v) for v in (omega_range if omega_range is not None else box["omega_range"]))
    if not (0 < wl <= wu and math.isfinite(wu)):
        raise ConfigError(f"omega_range: need 0 < omega_l <= omega_u, got {[wl, wu]}")
    grid = np.unique(np.concatenate([np.geomspace(wl, wu, max(int(n_omega), 2)), [wl, wu]]))
    norms = np.array([first_order_l1_norm(a_m, w * k) for w in grid])
    i = int(np.argmax(norms))
    total = float(sum(box["theta_max"]))
    product = float(norms[i] * total)
    # filter bandwidth c that the thesis's (8.35) value would need (‖G‖ ≈ 2/c for c >> a)
    c_needed = 2.0 * total / THESIS_835_VALUE if math.isfinite(total) else math.inf
    return {
        "norm_max": float(norms[i]),
        "omega_at_max": float(grid[i]),
        "norm_at_bounds": [first_order_l1_norm(a_m, wl * k), first_order_l1_norm(a_m, wu * k)],
        "theta_max": box["theta_max"],
        "theta_max_sum": total,
        "product": product,
        "satisfied": bool(product < 1.0),
        "omega_range": [wl, wu],
        "C_f_range": box["C_f_range"],
        "singular": box["singular"],
        "cf_formula": cf_formula,
        "thesis_value": THESIS_835_VALUE,
        "filter_bandwidth_for_thesis_value": c_needed,
    }
