"""``out/summary.csv`` and ``out/summary.md``: one row per run (scenario, variant, status, key metrics).

Columns: ``scenario, chapter, variant, status, diverged_at, diverged_reason``, the
key metrics present in any row (in the order of :data:`KEY_METRICS`; per-axis lists
JSON-encoded),
then ``details`` (the row's other scalar entries as JSON, e.g. a stability map's
counts), ``wall_s`` (wall time of the whole scenario, seconds, repeated on each of
its rows; for a reused run, the time of the run that produced it), ``cached``
(the run was reused because its fingerprint had not changed) and ``error`` (why
a scenario could not run; its row then has status ``error``).
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..io import atomic_file
from .claim_types import tuning_phrase
from .claims import ClaimResult, fmt_number
from .collect import ScenarioOutput
from .quantities import labelled, unit_of, with_unit

KEY_METRICS = (
    "status", "diverged_at", "diverged_reason", "pos_err_max_20_30", "pos_err_rms", "pos_err_rms_after_10",
    "att_err_rms", "effort_tau", "effort_thrust", "tv_tau", "rotor_force_min", "rotor_force_max", "clipped_steps",
    "vel_est_err_mean", "vel_est_err_std", "vel_est_err_rms", "A_star", "amplitude", "l1_condition",
    "H_err_max_150_200", "effort_F_pad", "F_pad_max",
)  # fmt: skip
"""Metrics copied into a scenario's ``summary.json`` and into ``summary.csv`` (when present)."""

LEAD_COLUMNS = ("scenario", "chapter", "variant", "status", "diverged_at", "diverged_reason")
TAIL_COLUMNS = ("details", "wall_s", "cached", "error")
MD_METRICS = (
    "pos_err_max_20_30", "pos_err_rms", "att_err_rms", "tv_tau", "vel_est_err_std", "A_star",
    "H_err_max_150_200", "effort_F_pad", "l1_condition",
)  # fmt: skip
"""Metrics shown in ``summary.md`` (where any row has them)."""


CLAIMS_LEGEND_MD = (
    "Verdicts read only the tunings that were measured: *confirmed* (holds at every one), *refuted* (fails at "
    "every one), *no difference* (equal within 1 % at every one), *depends on tuning* (otherwise; the verdict "
    "says which tuning gave what), *not run* / *not comparable* (nothing measured). A tuning not yet run never "
    "changes the verdict. Each controller's own tuning is checked by the same tuning at twice the budget, which "
    "does not enter the verdict; the verdict says whether the each-tuned result survives it. Values carry their "
    "units (docs/quantities.md)."
)
"""The verdict legend of ``summary.md`` (the rules of :mod:`iicontrol.report.claims`)."""


def key_metrics() -> tuple[str, ...]:
    """Return the key metrics of the summaries, without the status fields."""
    return tuple(k for k in KEY_METRICS if k not in LEAD_COLUMNS)


def rows_for(out: ScenarioOutput) -> list[dict[str, Any]]:
    """Rows of one scenario directory: one per variant, or one for a table-only scenario."""
    keys = key_metrics()
    rows: list[dict[str, Any]] = []
    for variant, metrics in out.metrics.items():
        row: dict[str, Any] = {"scenario": out.name, "chapter": out.chapter, "variant": variant, "plant": out.plant}
        row["status"] = metrics.get("status", "ok")
        row["diverged_at"] = metrics.get("diverged_at")
        row["diverged_reason"] = metrics.get("diverged_reason")
        row.update({k: metrics[k] for k in keys if k in metrics})
        other = {k: v for k, v in metrics.items() if k not in row and k not in keys and _scalar(v)}
        row["details"] = json.dumps(other, sort_keys=False) if other else None
        rows.append(row)
    if not rows:
        row = {"scenario": out.name, "chapter": out.chapter, "variant": "", "status": "ok", "plant": out.plant}
        row.update(
            {k: out.summary[k] for k in keys if k in out.summary and not isinstance(out.summary[k], dict)}
        )
        rows.append(row)
    return rows


def _scalar(value: Any) -> bool:
    return value is None or isinstance(value, (str, int, float, bool))


def summary_rows(
    outputs: Sequence[ScenarioOutput], runs: Mapping[str, Mapping[str, Any]] | None = None
) -> list[dict[str, Any]]:
    """Rows of every scenario, with the reproduce run's timing and errors.

    Args:
        outputs: Collected scenario directories.
        runs: Scenario name -> ``{"chapter", "wall_s", "cached", "error"}`` from
            ``iicontrol reproduce``; a scenario listed here with an ``error`` gets one
            ``error`` row even if an older output directory exists. Scenarios in
            ``runs`` but not in ``outputs`` get an ``error`` row too. When given,
            only the scenarios it lists are summarised.

    """
    by_name = {o.name: o for o in outputs}
    names = list(runs) if runs is not None else [o.name for o in outputs]
    rows: list[dict[str, Any]] = []
    for name in names:
        info = dict((runs or {}).get(name, {}))
        out = by_name.get(name)
        if info.get("error") or out is None:
            rows.append(
                {
                    "scenario": name,
                    "chapter": info.get("chapter"),
                    "variant": "",
                    "status": "error",
                    "wall_s": info.get("wall_s"),
                    "cached": False,
                    "error": info.get("error") or "no output directory",
                }
            )
            continue
        for row in rows_for(out):
            row["wall_s"] = info.get("wall_s")
            row["cached"] = bool(info.get("cached", False))
            row["error"] = None
            rows.append(row)
    return rows


def columns_of(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Summary columns: the lead columns, the metrics any row has, the tail columns."""
    present = {k for row in rows for k, v in row.items() if v is not None}
    return [*LEAD_COLUMNS, *[k for k in key_metrics() if k in present], *TAIL_COLUMNS]


def _csv_value(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value)
    return str(value)


def write_summary_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Write ``summary.csv`` atomically (full precision; empty cell = metric does not apply)."""
    columns = columns_of(rows)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_csv_value(row.get(c)) for c in columns])
    with atomic_file(path) as fh:
        fh.write(buf.getvalue())


def read_summary_csv(path: Path) -> list[dict[str, str]]:
    """Rows of a ``summary.csv`` as strings (empty list if absent)."""
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            return list(csv.DictReader(fh))
    except OSError:
        return []


def _md_cell(value: Any) -> str:
    text = fmt_number(value) if not isinstance(value, str) else (value or "—")
    return text.replace("|", "\\|").replace("\n", " ")


def summary_markdown(
    rows: Sequence[Mapping[str, Any]],
    *,
    provenance: Mapping[str, Any] | None = None,
    claims: Sequence[ClaimResult] = (),
) -> str:
    """Text of ``summary.md``: runs table, per-scenario wall times, claims, errors."""
    lines = ["# iicontrol reproduction summary", ""]
    if provenance:
        lines += [
            f"iicontrol {provenance.get('package_version', '?')}, commit "
            f"`{provenance.get('git_commit', '?')}`, "
            f"{provenance.get('created_utc', '')}; {provenance.get('cpu', '?')} "
            f"({provenance.get('cores', '?')} "
            f"cores); total wall time {fmt_number(provenance.get('wall_s'))} s.",
            "",
        ]
    present = {k for row in rows for k, v in row.items() if v is not None and v != ""}
    metrics = [m for m in MD_METRICS if m in present]
    header = ["scenario", "variant", "status", *[labelled(m, None) for m in metrics]]
    lines += ["## Runs", "", "| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in rows:
        status = str(row.get("status", ""))
        if status == "diverged" and row.get("diverged_at") is not None:
            at_unit = unit_of("diverged_at", str(row.get("plant") or "quadrotor"))
            status += f" at {with_unit(fmt_number(row.get('diverged_at')), at_unit)}"
        cells = [str(row.get("scenario", "")), str(row.get("variant", "")), status]
        cells += [_md_cell(row.get(m)) for m in metrics]
        lines.append("| " + " | ".join(_md_cell(c) for c in cells) + " |")
    lines += [
        "",
        "## Wall time per scenario",
        "",
        "| scenario | runs | status | wall_s [s] | cached |",
        "|---|---|---|---|---|",
    ]
    seen: dict[str, list[Mapping[str, Any]]] = {}
    for row in rows:
        seen.setdefault(str(row.get("scenario")), []).append(row)
    for name, group in seen.items():
        statuses = sorted({str(r.get("status")) for r in group})
        lines.append(
            f"| {name} | {len(group)} | {', '.join(statuses)} | {_md_cell(group[0].get('wall_s'))} | "
            f"{'yes' if group[0].get('cached') else 'no'} |"
        )
    if claims:
        lines += ["", "## Thesis claims", "", CLAIMS_LEGEND_MD, ""]
        lines += ["| claim | thesis | metric [unit] | verdict | measured at each tuning |", "|---|---|---|---|---|"]
        for c in claims:
            measured = "<br>".join(
                f"*{tuning_phrase(t.label)}* ({t.state})" + (f": {t.text}" if t.text not in ("", t.state) else "")
                for t in c.tunings
            ) or "—"
            metric = f"`{c.metric}` [{c.unit}]" if c.unit else f"`{c.metric}`"
            verdict = f"**{c.verdict}**" + (f": {c.detail}" if c.detail else "")
            verdict += f"; each tuned {c.budget_check}" if c.budget_check else ""
            lines.append(
                f"| {_md_cell(c.text)} | {_md_cell(c.thesis)} | {_md_cell(metric)} | {_md_cell(verdict)} | "
                f"{_md_cell(measured)} |"
            )
    errors = [r for r in rows if r.get("status") == "error"]
    if errors:
        lines += ["", "## Errors", ""]
        lines += [f"- **{r.get('scenario')}**: {r.get('error')}" for r in errors]
    return "\n".join(lines) + "\n"


def write_summary_md(path: Path, text: str) -> None:
    """Write ``summary.md`` atomically."""
    with atomic_file(path) as fh:
        fh.write(text)
