"""Chapter 8 table runner: every drilling case under both ``C_f`` readings (SPEC 6.8).

The scenario ``ch8-cf-readings`` writes ``DIR/table.parquet`` (one row per case,
variant and reading), ``DIR/table.csv`` and ``DIR/summary.json``, so that the
report can show how much the unresolved ``C_f`` formula (8.1) matters.
"""

from __future__ import annotations

from ..io import ensure_writable_parent, staged_output, write_json
from ..sim.result import write_timeseries
from .registry import RunRequest, register_runner
from .runners import ScenarioOutcome


@register_runner("drilling-cf-table")
def run_cf_table(request: RunRequest) -> ScenarioOutcome:
    """Run the chapter 8 cases under each reading and write the comparison table."""
    from ..drilling.tables import cf_reading_table

    extra = request.scenario.base.get("extra", {})
    cases = list(extra.get("cases", []))
    readings = list(extra.get("readings", ["regularized", "literal"]))
    if request.out is not None:
        ensure_writable_parent(request.out)
    table = cf_reading_table(cases, readings=readings, overrides=request.overrides or None)
    summary = {
        "scenario": request.scenario.name,
        "variants": {},
        "rows": len(table),
        "all_ok": bool((table["status"] == "ok").all()),
    }
    if request.out is not None:
        with staged_output(request.out) as tmp:
            cols = {c: table[c].to_numpy() for c in table.columns}
            write_timeseries(tmp / "table.parquet", cols, "parquet")
            table.to_csv(tmp / "table.csv", index=False)
            write_json(tmp / "summary.json", summary)
    return ScenarioOutcome(
        request.scenario.name, tables={"cf_readings": table}, summary=summary, out=request.out
    )
