"""The "each tuned" tuning in the report: how it was done, the tuned gains, and the doubled-budget check.

``iicontrol reproduce`` tunes every compared controller of chapters 5 to 7 by one rule and records
the rule and every result in ``tuning.json`` at the top of the reproduction tree (schema in
docs/tuning.md). From it the report takes:

- the statement of the rule (optimiser, budget, seed, bounds rule, held-out seed) and one row per
  tuned controller (scenario, tuned gains beside the thesis values, objective, constraint, training
  objective and held-out value) for the claims section (:func:`tuning_section`);
- the doubled-budget check: every tuning was repeated with twice the budget and its gains run on the
  same held-out seed. :func:`doubled_outputs` turns those records into scenario outputs named
  ``<scenario>-tuned-2x`` that only the claims read (the check tuning of
  :data:`~iicontrol.report.claim_types.EACH_TUNED_DOUBLED`), so that each claim can say whether its
  each-tuned state survives a doubled budget.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from . import html as h
from .claim_types import EACH_TUNED_DOUBLED, SUFFIXES
from .claims import fmt_number
from .collect import ScenarioOutput, chapter_of, read_json

TUNING_FILE = "tuning.json"
"""Name of the tuning record at the top of a reproduction tree."""
MAP = "ch5-stability-map"
_BUDGETS = (("thesis", "thesis", "metrics_thesis"), ("tuned", "tuned", "metrics"),
            ("twice the budget", "tuned_doubled", "metrics_doubled"))  # fmt: skip
"""Label, ``training_objective`` key and metrics key of the thesis gains and the two budgets' gains."""


def read_tuning(out: str | Path) -> dict[str, Any]:
    """Return the content of ``out/tuning.json`` (``{}`` when absent or not a JSON object)."""
    return read_json(Path(out) / TUNING_FILE)


def _check_output(out: Path, scenario: str, metrics: Mapping[str, Any]) -> ScenarioOutput | None:
    clean = {str(v): dict(m) for v, m in metrics.items() if isinstance(m, Mapping)}
    if not clean:
        return None
    name = f"{scenario}-{SUFFIXES[EACH_TUNED_DOUBLED]}"
    return ScenarioOutput(name=name, path=out / name, meta={"plant": "quadrotor"},
                          chapter=chapter_of(scenario, {}), metrics=clean)  # fmt: skip


def doubled_outputs(out: str | Path, tuning: Mapping[str, Any] | None = None) -> list[ScenarioOutput]:
    """Return the doubled-budget runs of ``tuning.json`` as scenario outputs ``<scenario>-tuned-2x`` (metrics only).

    Args:
        out: The reproduction tree.
        tuning: Its ``tuning.json`` content (default: read from ``out``).

    Returns:
        One output per scenario with doubled-budget results: the held-out run of every study
        (``metrics_doubled``), the uncertain scenarios' runs and the stability map's counts of
        ``robustness.doubled``. Records that are missing or malformed are skipped (the claim then
        says the doubled budget was not run).

    """
    out = Path(out)
    data = read_tuning(out) if tuning is None else tuning
    per_scenario: dict[str, dict[str, Any]] = {}
    studies = data.get("studies")
    for study in studies if isinstance(studies, list) else []:
        if not isinstance(study, Mapping) or not isinstance(study.get("metrics_doubled"), Mapping):
            continue
        per_scenario.setdefault(str(study.get("scenario")), {})[str(study.get("variant"))] = study["metrics_doubled"]
    robustness = data.get("robustness")
    doubled = robustness.get("doubled") if isinstance(robustness, Mapping) else None
    for name, record in (doubled.items() if isinstance(doubled, Mapping) else ()):
        if not isinstance(record, Mapping):
            continue
        if name == MAP:
            per_scenario.setdefault(name, {}).update({v: r for v, r in record.items() if isinstance(r, Mapping)})
        elif isinstance(record.get("metrics"), Mapping):
            per_scenario.setdefault(name, {}).update(record["metrics"])
    outputs = [_check_output(out, scn, metrics) for scn, metrics in per_scenario.items()]
    return [o for o in outputs if o is not None]


def _mapping(x: Any) -> Mapping[str, Any]:
    return x if isinstance(x, Mapping) else {}


def _gains(study: Mapping[str, Any]) -> str:
    rows = []
    tuned, twice = _mapping(study.get("tuned")), _mapping(study.get("tuned_doubled"))
    params = study.get("params")
    for p in params if isinstance(params, list) else []:
        if not isinstance(p, Mapping):
            continue
        key = str(p.get("key"))
        rows.append(f"{h.esc(key)}: {fmt_number(p.get('thesis'))} → {fmt_number(tuned.get(key))} "
                    f"(twice the budget: {fmt_number(twice.get(key))})")  # fmt: skip
    return "<br>".join(rows)


def tuning_rows(tuning: Mapping[str, Any]) -> list[list[str]]:
    """One HTML row per tuned controller: scenario/variant, gains, objective, training and held-out values."""
    rows = []
    studies = tuning.get("studies")
    for study in studies if isinstance(studies, list) else []:
        if not isinstance(study, Mapping):
            continue
        run = h.esc(f"{study.get('scenario')}/{study.get('variant')}")
        if "error" in study:
            rows.append([run, "—", "—", f"not tuned: {h.esc(study['error'])}"])
            continue
        objective = str(study.get("objective"))
        robust = _mapping(study.get("robust"))
        how = f"<code>{h.esc(objective)}</code>, {h.esc(fmt_number(study.get('horizon')))} s runs"
        if isinstance(robust.get("samples"), int) and robust["samples"] > 1:
            how += f", {h.esc(str(robust.get('aggregate')))} over {h.esc(str(robust.get('samples')))} seeds"
        constraint = study.get("constraint")
        if isinstance(constraint, Mapping):
            how += "".join(f"; {h.esc(k)} ≤ {fmt_number(v)} s" for k, v in constraint.items())
        train = _mapping(study.get("training_objective"))
        held = {key: _mapping(study.get(key)).get(objective) for _, _, key in _BUDGETS}
        train_text = ", ".join(f"{label} {fmt_number(train.get(key))}" for label, key, _ in _BUDGETS)
        held_text = ", ".join(f"{label} {fmt_number(held[key])}" for label, _, key in _BUDGETS)
        values = (f"training: {train_text}<br>held-out seed {h.esc(str(study.get('heldout_seed')))}, "
                  f"full length: {held_text}")  # fmt: skip
        rows.append([run, _gains(study), how, values])
    return rows


def tuning_section(tuning: Mapping[str, Any]) -> str:
    """HTML block of the claims section: how each controller was tuned (``""`` without ``tuning.json``)."""
    if not tuning:
        return ""
    statement = str(tuning.get("statement") or "")
    text = (
        "<p><strong>Each controller's own tuning.</strong> "
        f"{h.esc(statement[:1].upper() + statement[1:])}. The same rule tunes every compared controller of "
        "chapters 5 to 7; the robustness claims of chapter 5 take each controller's tuned gains to the "
        "uncertain scenarios (A* searched again) and to the stability map's whole grid. Every tuning was "
        "repeated with twice the budget; each claim says whether its each-tuned result survives it. "
        "To rerun one tuning by hand, see docs/tuning.md.</p>"
    )
    rows = tuning_rows(tuning)
    if not rows:
        return text
    return text + h.table(["controller", "gains: thesis → tuned", "objective", "objective values"], rows,
                          raw=True, cls="tuning")  # fmt: skip
