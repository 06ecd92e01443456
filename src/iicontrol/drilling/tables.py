"""Tables for the report: every chapter 8 case under both C_f readings (SPEC 6.8)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from .scenario import DRILLING_SCENARIOS, load_raw, run_drilling_scenario, variant_names

METRIC_COLUMNS = (
    "status",
    "diverged_at",
    "diverged_reason",
    "H_err_max_150_200",
    "H_err_max",
    "effort_F_pad",
    "F_pad_max",
    "tv_F_pad",
    "l1_condition",
)


def cf_reading_table(
    scenarios: Sequence[str] = DRILLING_SCENARIOS,
    *,
    readings: Sequence[str] = ("regularized", "literal"),
    overrides: Mapping[str, Any] | None = None,
    variants: Sequence[str] | None = None,
):
    """Run every case under each C_f reading and collect the SPEC 6.9 metrics.

    Args:
        scenarios: Shipped drilling scenario names.
        readings: ``cf_formula`` values to compare.
        overrides: Extra dotted overrides for every run (e.g. ``{"sim.duration": 50.0}``).
        variants: Variants to run (default: every variant of each scenario).

    Returns:
        A :class:`pandas.DataFrame`, one row per (scenario, variant, reading), with
        columns ``scenario, variant, cf_formula`` and :data:`METRIC_COLUMNS`.

    """
    import pandas as pd

    rows = []
    for name in scenarios:
        raw = load_raw(name)
        names = list(variants) if variants is not None else variant_names(raw)
        for cf in readings:
            ov = {"plant.cf_formula": cf, **dict(overrides or {})}
            results = run_drilling_scenario(raw, variants=names, overrides=ov)
            for nm, res in results.items():
                row = {"scenario": name, "variant": nm, "cf_formula": cf}
                row.update({k: res.metrics.get(k) for k in METRIC_COLUMNS})
                rows.append(row)
    return pd.DataFrame(rows, columns=["scenario", "variant", "cf_formula", *METRIC_COLUMNS])
