"""Runner ``drilling-cf-table``: every chapter 8 case under each reading of the ``C_f`` formula (8.1).

The scenario ``ch8-cf-readings`` writes ``DIR/table.parquet`` (one row per case,
variant and reading), ``DIR/table.csv`` and ``DIR/summary.json``, so that the
report can show how much the unresolved ``C_f`` formula (8.1) matters
(docs/errata.md, chapter 8). Settings: ``[cf_readings]`` (``cases``, ``readings``).
The cases themselves run with the default runner ``variants``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from ..errors import ConfigError
from ..io import ensure_writable_parent, staged_output, write_json
from ..sim.result import write_timeseries
from .common import RunRequest, ScenarioOutcome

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
"""Metrics of each row of the table."""


def cf_reading_table(
    scenarios: Sequence[str],
    *,
    readings: Sequence[str] = ("regularized", "literal"),
    overrides: Mapping[str, Any] | None = None,
    variants: Sequence[str] | None = None,
):
    """Run every case under each ``C_f`` reading and collect its metrics.

    Args:
        scenarios: Drilling scenario names (or TOML paths).
        readings: ``plant.cf_formula`` values to compare.
        overrides: Extra dotted overrides for every run (e.g. ``{"sim.duration": 50.0}``).
        variants: Variants to run (default: every variant of each scenario).

    Returns:
        A :class:`pandas.DataFrame`, one row per (scenario, variant, reading), with
        columns ``scenario, variant, cf_formula`` and :data:`METRIC_COLUMNS`.

    Raises:
        ConfigError: For a scenario that is not a drilling scenario, or a bad override.

    """
    import pandas as pd

    from ..drilling.simulate import simulate_drilling
    from ..scenarios.registry import load_scenario

    rows = []
    for name in scenarios:
        scn = load_scenario(name)
        if scn.plant != "drilling":
            raise ConfigError(f"cf_readings.cases: {name!r} is a {scn.plant} scenario, not a drilling one")
        names = list(variants) if variants is not None else scn.variant_names()
        for cf in readings:
            ov = {"plant.cf_formula": cf, **dict(overrides or {})}
            configs = {nm: scn.validate(nm, ov) for nm in names}
            for nm, cfg in configs.items():
                res = simulate_drilling(cfg, nm)
                row = {"scenario": name, "variant": nm, "cf_formula": cf}
                row.update({k: res.metrics.get(k) for k in METRIC_COLUMNS})
                rows.append(row)
    return pd.DataFrame(rows, columns=["scenario", "variant", "cf_formula", *METRIC_COLUMNS])


def run_cf_table(request: RunRequest) -> ScenarioOutcome:
    """Run the chapter 8 cases under each reading and write the comparison table."""
    opts = request.options()
    if request.out is not None:
        ensure_writable_parent(request.out)
    section = f"{request.scenario.section}."
    case_overrides = {k: v for k, v in request.overrides.items() if not k.startswith(section)}
    table = cf_reading_table(opts.cases, readings=opts.readings, overrides=case_overrides or None)
    summary = {
        "scenario": request.scenario.name,
        "variants": {},
        "rows": len(table),
        "all_ok": bool((table["status"] == "ok").all()),
    }
    if request.out is not None:
        with staged_output(request.out, force=request.force) as tmp:
            cols = {c: table[c].to_numpy() for c in table.columns}
            write_timeseries(tmp / "table.parquet", cols, "parquet")
            table.to_csv(tmp / "table.csv", index=False)
            write_json(tmp / "summary.json", summary)
    return ScenarioOutcome(request.scenario.name, tables={"cf_readings": table}, summary=summary, out=request.out)
