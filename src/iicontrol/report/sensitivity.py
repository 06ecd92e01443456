"""Sensitivity of the results to the two assumed constants: the thrust coefficient ``k``, the ``C_f`` reading.

Neither constant is given by the thesis (docs/errata.md), so the report shows how much
the conclusions move with them:

- ``k`` (assumed 3.13e-5 N s²): from a k-sensitivity scenario
  (a directory whose name contains ``k-sensitivity``, e.g. ``ch5-k-sensitivity``),
  or any ``table.parquet`` with a ``k`` / ``plant.k`` column;
- ``C_f`` ((8.1), reading B ``regularized`` by default, reading A ``literal``):
  from a C_f scenario (a name containing ``cf``), any table with a ``cf_formula``
  column, or else the chapter 8 runs themselves grouped by their ``plant.cf_formula``.

Absent inputs give an empty list; the report then says which scenario to run. Column
headers carry their units (``name [unit]``, :mod:`iicontrol.report.quantities`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from .claims import fmt_number
from .collect import ScenarioOutput, read_table
from .quantities import labelled

MAX_ROWS = 60
"""Rows shown per table (the full table stays in the scenario directory)."""

_METRICS = (
    "status", "diverged_at", "pos_err_max_20_30", "pos_err_rms", "att_err_rms", "tv_tau", "effort_tau",
    "rotor_force_min", "rotor_force_max", "clipped_steps", "A_star",
    "H_err_max_150_200", "effort_F_pad", "F_pad_max", "l1_condition",
)  # fmt: skip


@dataclass
class SensitivityTable:
    """A rendered table: title, source scenario, header and rows of strings."""

    title: str
    source: str
    columns: list[str]
    rows: list[list[str]] = field(default_factory=list)
    note: str = ""


def _config_value(cfg: dict[str, Any], dotted: str) -> Any:
    node: Any = cfg
    for part in dotted.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def _from_frame(title: str, source: str, frame: Any, plant: str, note: str = "") -> SensitivityTable:
    columns = [labelled(str(c), plant) for c in frame.columns]
    rows = [[fmt_number(_plain(v)) for v in rec] for rec in frame.head(MAX_ROWS).itertuples(index=False)]
    if len(frame) > MAX_ROWS:
        note = (note + " " if note else "") + f"First {MAX_ROWS} of {len(frame)} rows."
    return SensitivityTable(title, source, columns, rows, note)


def _plain(value: Any) -> Any:
    if hasattr(value, "tolist"):
        value = value.tolist()
    if isinstance(value, float) and value != value:  # NaN: a metric that does not apply
        return None
    return value


def _from_variants(
    title: str, out: ScenarioOutput, params: Sequence[str], note: str = ""
) -> SensitivityTable:
    present = [m for m in _METRICS if any(m in met for met in out.metrics.values())]
    columns = ["variant", *params, *[labelled(m, out.plant) for m in present]]
    rows = []
    for variant, metrics in out.metrics.items():
        cfg = out.configs.get(variant, {})
        row = [variant, *[fmt_number(_config_value(cfg, p)) for p in params]]
        row += [fmt_number(metrics.get(m)) for m in present]
        rows.append(row)
    return SensitivityTable(title, out.name, columns, rows[:MAX_ROWS], note)


def _table_with(
    outputs: Sequence[ScenarioOutput], names: Sequence[str], exclude: set[str]
) -> list[ScenarioOutput]:
    found = []
    for out in outputs:
        if out.name in exclude or out.table is None:
            continue
        frame = read_table(out.table, max_rows=1)
        if frame is not None and any(c in frame.columns for c in names):
            found.append(out)
    return found


def k_sensitivity(outputs: Sequence[ScenarioOutput]) -> list[SensitivityTable]:
    """Tables showing the results against the thrust coefficient ``k`` (assumed; the thesis gives none)."""
    named = [o for o in outputs if "k-sensitivity" in o.name or "k_sensitivity" in o.name]
    return _sensitivity_tables(outputs, named, ("k", "plant.k"), "Thrust coefficient k", "plant.k")


def _sensitivity_tables(
    outputs: Sequence[ScenarioOutput], named: list[ScenarioOutput], columns: tuple[str, ...], label: str, key: str
) -> list[SensitivityTable]:
    """Tables of the named scenarios and of any other output whose table has one of ``columns``."""
    tables: list[SensitivityTable] = []
    for out in named + _table_with(outputs, columns, {o.name for o in named}):
        title = f"{label}: {out.name}"
        frame = read_table(out.table) if out.table is not None else None
        if frame is not None:
            tables.append(_from_frame(title, out.name, frame, out.plant))
        elif out.metrics:
            tables.append(_from_variants(title, out, (key,)))
    return tables


def cf_sensitivity(outputs: Sequence[ScenarioOutput]) -> list[SensitivityTable]:
    """Tables showing the drilling results under the two ``C_f`` readings of (8.1)."""
    named = [o for o in outputs if o.chapter in (8, None) and "cf" in o.name.replace("case", "")]
    tables = _sensitivity_tables(
        outputs, named, ("cf_formula", "plant.cf_formula"), "C_f reading", "plant.cf_formula"
    )
    if tables:
        return tables
    drilling = [o for o in outputs if o.plant == "drilling" and o.metrics]
    if not drilling:
        return []
    metrics = ("status", "H_err_max_150_200", "effort_F_pad", "F_pad_max", "l1_condition")
    rows: list[list[str]] = []
    readings: set[str] = set()
    for out in drilling:
        for variant, met in out.metrics.items():
            reading = _config_value(out.configs.get(variant, {}), "plant.cf_formula")
            readings.add(str(reading))
            rows.append([out.name, variant, fmt_number(reading), *[fmt_number(met.get(m)) for m in metrics]])
    note = ""
    if len(readings) < 2:
        note = (
            f"Only reading {', '.join(sorted(readings))} was run; rerun a chapter 8 scenario with "
            '--set plant.cf_formula="literal" (reading A) to compare.'
        )
    return [
        SensitivityTable(
            "C_f reading of the chapter 8 runs",
            "ch8-*",
            ["scenario", "variant", "cf_formula", *[labelled(m, "drilling") for m in metrics]],
            rows[:MAX_ROWS],
            note,
        )
    ]
