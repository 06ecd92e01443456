"""The claims table: each thesis claim beside our measurement, with the numbers, their units and the runs.

A claim is measured at each of its tunings (any number: the thesis's own first, then the
matched tuning, then the tuning of each controller on its own, ...). Each tuning reads:

- *holds*: the claimed ordering holds (an **ordering** claim, "A beats B on metric m"), every
  listed run ends ``ok`` below the stated bound (a **bound** claim, "both track accurately"; the
  bound is our reading of the thesis's words, printed in the table), or the claimed run ends
  ``ok`` and the other ``diverged`` (a **stability** claim);
- *fails*: the ordering is reversed, a run is above the bound or diverged, or the stability
  outcome is not the claimed one;
- *tie*: the two sides agree within the claim's ``rtol`` (:data:`TIE_RTOL`, 1 %): neither
  holding nor reversed;
- *not comparable*: the runs exist but lack the metric (e.g. too short for its window);
- *not run*: the runs of that tuning do not exist (yet).

The **verdict** is read from the tunings that were measured (holds, fails or tie), so a
tuning that has not been run never changes it:

- *confirmed*: it holds at every measured tuning; *refuted*: it fails at every one (a
  measured failure at the only tuning run is a refutation); *no difference*: a tie at every
  one; *depends on tuning*: anything else, and the verdict's detail says which (``holds at
  thesis tuning, refuted at matched tuning``);
- *not comparable* or *not run*: no tuning was measured.

The detail line also names the tunings that are not run or not comparable. Comparisons
respect divergence: a run that ends ``ok`` beats one that diverged whatever the metric; of two
diverged runs the later divergence is better. Every value carries the unit of its metric
(:mod:`iicontrol.report.quantities`).

**Runs of a tuning.** A matched-tuning run is found by name: variant ``<variant>-matched`` of
the same scenario, the same variant in scenario ``<scenario>-matched``, or (chapter 8) the
``matched`` variant of the I&I scenarios, whose target equals the L1 reference system; the
tuning of each controller on its own likewise as ``<variant>-tuned`` or ``<scenario>-tuned``.
When only one side has a run of a tuning, the other side keeps its thesis-tuning run.

**Claims written by runners.** A scenario's ``summary.json`` may carry its own
``claims`` (a list, or a mapping id -> entry); one whose ``id`` equals a built-in
claim's id, or is listed in its ``replaced_by``, takes that claim's place, and keeps the
built-in tunings whose runs it does not cover (e.g. the each-tuned runs); the others
are added. Entry format (all keys optional except ``claim``; other shapes accepted by
:func:`parse_runner_claims`)::

    {"id": "ch6-variance", "claim": "The I&I observer has the smaller error variance",
     "thesis": "6.4, Fig. 6.5", "metric": "vel_est_err_std", "better": "lower",
     "tunings": [{"label": "thesis", "holds": true,
                  "claimed": {"run": "ii", "value": 0.05}, "versus": {"run": "luenberger", "value": 0.002}},
                 {"label": "matched", ...}],
     "verdict": "refuted", "note": "..."}

``holds`` is computed from the values when absent; the verdict is computed from the tunings
by the rules above (the entry's own ``verdict`` is used only when no tuning was measured).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from .claim_types import (
    CHECKS,
    MEASURED_STATES,
    THESIS,
    TIE_RTOL,
    VERDICTS,
    Claim,
    Ref,
    Tuning,
    budget_check,
    verdict_detail,
    verdict_of,
)
from .collect import ScenarioOutput
from .quantities import unit_of, with_unit
from .thesis_claims import builtin_claims


@dataclass
class Measured:
    """One run's side of a comparison.

    Attributes:
        run: ``scenario/variant``.
        value: The metric's value (None: not available).
        status: ``ok`` or ``diverged``.
        diverged_at: Time (quadrotor, s) or drilled distance (drilling, m) of divergence.
        unit: Unit of the metric.
        at_unit: Unit of ``diverged_at``.

    """

    run: str
    value: float | None
    status: str
    diverged_at: float | None = None
    unit: str = ""
    at_unit: str = ""

    def describe(self, short: str | None = None) -> str:
        """``name: value unit`` (or its divergence)."""
        name = short or self.run
        if self.status == "diverged":
            at = self.diverged_at
            when = f" at {with_unit(fmt_number(at), self.at_unit)}" if at is not None else ""
            tail = f", {with_unit(fmt_number(self.value), self.unit)}" if self.value is not None else ""
            return f"{name}: diverged{when}{tail}"
        return f"{name}: {with_unit(fmt_number(self.value), self.unit)}"

    def describe_status(self, short: str | None = None) -> str:
        """``name: ok`` or ``name: diverged at 5.366 s``."""
        name = short or self.run
        if self.status == "diverged" and self.diverged_at is not None:
            return f"{name}: diverged at {with_unit(fmt_number(self.diverged_at), self.at_unit)}"
        return f"{name}: {self.status}"


@dataclass
class TuningResult:
    """The outcome of one tuning of a claim."""

    label: str
    holds: bool | None
    sides: list[Measured] = field(default_factory=list)
    text: str = ""
    tie: bool = False

    @property
    def state(self) -> str:
        """``holds``, ``fails``, ``tie``, ``not comparable`` (runs without the metric) or ``not run``."""
        if self.tie:
            return "tie"
        if self.holds is not None:
            return "holds" if self.holds else "fails"
        return "not comparable" if self.sides else "not run"


@dataclass
class ClaimResult:
    """A row of the claims table.

    Attributes:
        id: The claim's identifier.
        text: The claim.
        thesis: Where the thesis makes it.
        metric: Metric compared.
        verdict: One of :data:`VERDICTS`.
        tunings: One result per tuning, thesis first.
        note: How the claim is read.
        source: ``built-in`` or the scenario whose ``summary.json`` wrote it.
        detail: What was measured at which tuning (:func:`verdict_detail`).
        unit: Unit of the metric.
        budget_check: Whether the each-tuned state survives the doubled-budget check
            (:func:`~iicontrol.report.claim_types.budget_check`; ``""``: nothing to check).

    """

    id: str
    text: str
    thesis: str
    metric: str
    verdict: str
    tunings: list[TuningResult]
    note: str = ""
    source: str = "built-in"
    detail: str = ""
    unit: str = ""
    budget_check: str = ""

    @property
    def runs(self) -> list[str]:
        """Runs (``scenario/variant``) that show it."""
        seen: list[str] = []
        for t in self.tunings:
            for side in t.sides:
                if side.run not in seen:
                    seen.append(side.run)
        return seen

    def tuning(self, label: str) -> TuningResult | None:
        """Return the tuning result with this label."""
        return next((t for t in self.tunings if t.label == label), None)


def fmt_number(value: Any) -> str:
    """Format with four significant digits; ``—`` for missing values (None, NaN)."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return "—" if math.isnan(value) else f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt_number(v) for v in value) + "]"
    return str(value)


# --------------------------------------------------------------------------- evaluation
def _number(value: Any, aggregate: str) -> float | None:
    if isinstance(value, bool) or value is None:
        return None
    if isinstance(value, (int, float)):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, (list, tuple)) and value:
        nums = [_number(v, aggregate) for v in value]
        if any(n is None for n in nums):
            return None
        vals = [float(n) for n in nums if n is not None]
        if aggregate == "maxabs":
            return max(abs(v) for v in vals)
        return sum(vals) / len(vals)
    return None


def _units(out: ScenarioOutput, metric: str) -> tuple[str, str]:
    """Units of ``metric`` and of the divergence point for the plant of ``out``."""
    return unit_of(metric, out.plant), unit_of("diverged_at", out.plant)


def lookup(
    outputs: Mapping[str, ScenarioOutput],
    ref: Ref,
    metric: str,
    aggregate: str = "mean",
    null: float | None = None,
) -> Measured | None:
    """Return the measured value of ``metric`` for run ``ref``, or None when that run does not exist.

    Looks in the variant's metrics first, then in summary-level entries a table
    runner may write: ``summary[metric][variant]`` or ``summary[f"{metric}_{variant}"]``.
    """
    scn, variant = ref
    out = outputs.get(scn)
    if out is None:
        return None
    run = f"{scn}/{variant}"
    unit, at_unit = _units(out, metric)
    metrics = out.metrics.get(variant)
    if metrics is not None:
        value = _number(metrics.get(metric), aggregate)
        if value is None and null is not None and metric in metrics and metrics[metric] is None:
            value = null
        return Measured(
            run=run,
            value=value,
            status=str(metrics.get("status", "ok")),
            diverged_at=_number(metrics.get("diverged_at"), aggregate),
            unit=unit,
            at_unit=at_unit,
        )
    table = out.summary.get(metric)
    if isinstance(table, Mapping) and variant in table:
        return Measured(run=run, value=_number(table[variant], aggregate), status="ok", unit=unit)
    flat = out.summary.get(f"{metric}_{variant}")
    if flat is not None:
        return Measured(run=run, value=_number(flat, aggregate), status="ok", unit=unit)
    return None


def _first(outputs: Mapping[str, ScenarioOutput], refs: Iterable[Ref], claim: Claim) -> Measured | None:
    for ref in refs:
        found = lookup(outputs, ref, claim.metric, claim.aggregate, claim.null_value)
        if found is not None:
            return found
    return None


def _compare(a: Measured, b: Measured, better: str, rtol: float = TIE_RTOL) -> str | None:
    """Compare two runs: ``holds`` (``a`` is better), ``reversed``, ``tie`` (within ``rtol``) or None."""
    a_div, b_div = a.status == "diverged", b.status == "diverged"
    if a_div != b_div:
        return "holds" if b_div else "reversed"
    if a_div and b_div:  # the later divergence is the better run
        x, y, higher = a.diverged_at, b.diverged_at, True
    else:
        x, y, higher = a.value, b.value, better == "higher"
    if x is None or y is None:
        return None
    if x == y or (math.isfinite(x) and math.isfinite(y) and abs(x - y) <= rtol * max(abs(x), abs(y))):
        return "tie"
    return "holds" if (x > y) == higher else "reversed"


def _short(run: str, other: str) -> str:
    """Variant name alone when both runs are in the same scenario."""
    a, b = run.split("/", 1), other.split("/", 1)
    return a[1] if len(a) == 2 and len(b) == 2 and a[0] == b[0] else run


def _ordering_tuning(claim: Claim, tuning: Tuning, a: Measured | None, b: Measured | None) -> TuningResult:
    if a is None or b is None:
        return TuningResult(tuning.label, None, [s for s in (a, b) if s is not None], "not run")
    na, nb = _short(a.run, b.run), _short(b.run, a.run)
    if claim.kind == "stability":
        holds = a.status == "ok" and b.status == "diverged"
        text = f"{a.describe_status(na)} vs {b.describe_status(nb)} ({'holds' if holds else 'fails'})"
        return TuningResult(tuning.label, holds, [a, b], text)
    outcome = _compare(a, b, claim.better, claim.rtol)
    sep = (">" if claim.better == "higher" else "<") if outcome == "holds" else "vs"
    mark = {"holds": "holds", "reversed": "reversed", "tie": f"equal within {claim.rtol:.0%}"}.get(
        str(outcome), "not comparable"
    )
    text = f"{a.describe(na)} {sep} {b.describe(nb)} ({mark})"
    holds_: bool | None = None if outcome in (None, "tie") else outcome == "holds"
    return TuningResult(tuning.label, holds_, [a, b], text, tie=outcome == "tie")


def _evaluate_ordering(claim: Claim, outputs: Mapping[str, ScenarioOutput]) -> list[TuningResult]:
    results: list[TuningResult] = []
    base: tuple[Measured | None, Measured | None] = (None, None)
    for i, tuning in enumerate(claim.tunings):
        a = _first(outputs, tuning.claimed, claim)
        b = _first(outputs, tuning.versus, claim)
        if i == 0:
            base = (a, b)
        elif a is None and b is None:  # no run of this tuning: not run, whatever the thesis runs say
            results.append(TuningResult(tuning.label, None, [], "not run"))
            continue
        else:  # the side without a run of this tuning keeps its thesis run
            a = a if a is not None else base[0]
            b = b if b is not None else base[1]
        results.append(_ordering_tuning(claim, tuning, a, b))
    return results


def _bound_tuning(
    claim: Claim, label: str, found: list[Measured | None], base: list[Measured | None] | None
) -> TuningResult:
    if base is not None:  # a further tuning: groups without a run of their own keep the thesis run
        if all(m is None for m in found):
            return TuningResult(label, None, [], "not run")
        found = [m if m is not None else b for m, b in zip(found, base, strict=True)]
    sides = [m for m in found if m is not None]
    if not sides or len(sides) < len(found):
        return TuningResult(label, None, sides, "not run" if not sides else "some runs missing")
    bound = claim.bound if claim.bound is not None else math.inf
    shown = "; ".join(s.describe() for s in sides)
    if any(s.status == "diverged" for s in sides):
        holds: bool | None = False
    elif any(s.value is None for s in sides):  # e.g. a run too short for the metric's window
        return TuningResult(label, None, sides, f"{shown} (metric not available)")
    else:
        holds = all(s.value is not None and s.value < bound for s in sides)
    mark = "holds" if holds else "fails"
    limit = with_unit(fmt_number(bound), sides[0].unit)
    return TuningResult(label, holds, sides, f"{shown} (bound {limit}: {mark})")


def _evaluate_bound(claim: Claim, outputs: Mapping[str, ScenarioOutput]) -> list[TuningResult]:
    base = [_first(outputs, group, claim) for group in claim.runs]
    results = [_bound_tuning(claim, THESIS, base, None)]
    for tuning in claim.run_tunings:
        found = [_first(outputs, group, claim) for group in tuning.runs]
        results.append(_bound_tuning(claim, tuning.label, found, base))
    return results


def _decide(result: ClaimResult, fallback: str | None = None) -> ClaimResult:
    """Set the verdict, its detail and the budget check from the tunings.

    ``fallback``: a runner's verdict, used if no tuning was measured. Checks (the doubled-budget
    tuning, :data:`~iicontrol.report.claim_types.CHECKS`) do not enter the verdict.
    """
    states = [t.state for t in result.tunings if t.label not in CHECKS]
    verdict = verdict_of(states)
    if fallback in VERDICTS and not any(s in MEASURED_STATES for s in states):
        verdict = str(fallback)
    result.verdict, result.detail = verdict, verdict_detail(result.tunings)
    result.budget_check = budget_check(result.tunings)
    return result


def _claim_unit(claim_metric: str, outputs: Iterable[ScenarioOutput]) -> str:
    plants = {o.plant for o in outputs}
    return unit_of(claim_metric, plants.pop() if len(plants) == 1 else "quadrotor")


def evaluate_claim(claim: Claim, outputs: Mapping[str, ScenarioOutput]) -> ClaimResult:
    """Measure one built-in claim on the collected outputs."""
    tunings = _evaluate_bound(claim, outputs) if claim.kind == "bound" else _evaluate_ordering(claim, outputs)
    mine = [outputs[s] for s in claim.scenarios() if s in outputs]
    result = ClaimResult(
        claim.id, claim.text, claim.thesis, claim.metric, "", tunings, claim.note,
        unit=_claim_unit(claim.metric, mine) if claim.metric != "status" else "",
    )  # fmt: skip
    return _decide(result)


def _side(entry: Any, scenario: str, units: tuple[str, str]) -> Measured | None:
    if not isinstance(entry, Mapping):
        return None
    run = str(entry.get("run", "?"))
    if "/" not in run:
        run = f"{scenario}/{run}"
    return Measured(
        run=run,
        value=_number(entry.get("value"), "mean"),
        status=str(entry.get("status", "ok")),
        diverged_at=_number(entry.get("diverged_at"), "mean"),
        unit=units[0],
        at_unit=units[1],
    )


def _block_text(block: Mapping[str, Any], label: str, runs: Iterable[str]) -> str:
    """Text ``key = value; ...`` of a runner's tuning block (scalars, short lists; not label or runs)."""
    names = set(runs)
    parts = []
    for key, value in block.items():
        if key in ("holds", "label", "text", "comparison") or isinstance(value, Mapping):
            continue
        if isinstance(value, str) and (value == label or value in names):
            continue
        if isinstance(value, list) and (len(value) > 6 or any(isinstance(v, (Mapping, list)) for v in value)):
            continue
        parts.append(f"{key} = {fmt_number(value)}")
    holds = block.get("holds")
    mark = {True: " (holds)", False: " (fails)"}.get(holds, "") if isinstance(holds, bool) else ""
    return "; ".join(parts) + mark


def _runner_tuning(
    block: Mapping[str, Any], label: str, out: ScenarioOutput, better: str, metric: str
) -> TuningResult:
    """One tuning of a runner-written claim: the documented format, or any block with ``holds``."""
    units = _units(out, metric)
    a, b = _side(block.get("claimed"), out.name, units), _side(block.get("versus"), out.name, units)
    holds = block.get("holds")
    tie = False
    if not isinstance(holds, bool):
        outcome = _compare(a, b, better) if a is not None and b is not None else None
        holds, tie = (None if outcome in (None, "tie") else outcome == "holds"), outcome == "tie"
    sides = [x for x in (a, b) if x is not None]
    if not sides:  # runs named in the block (e.g. {"ii": "ii-adaptive", "l1": "l1-adaptive"})
        sides = [
            Measured(run=f"{out.name}/{v}", value=None, status=str(out.metrics[v].get("status", "ok")))
            for v in block.values()
            if isinstance(v, str) and v in out.metrics
        ]
    if "text" in block:
        text = str(block["text"])
    elif a is not None and b is not None:
        mark = "equal within 1%" if tie else {True: "holds", False: "reversed", None: "not comparable"}[holds]
        text = f"{a.describe(_short(a.run, b.run))} vs {b.describe(_short(b.run, a.run))} ({mark})"
    else:
        text = _block_text(block, label, out.metrics) or "—"
    return TuningResult(label, holds, sides, text, tie=tie)


def parse_runner_claims(out: ScenarioOutput) -> list[ClaimResult]:
    """Parse the claims a runner wrote into ``summary.json``.

    Accepted shapes of an entry's tunings: ``tunings`` (list, or mapping label -> block;
    the format of the module docstring), ``thesis_tuning`` / ``matched_tuning`` blocks
    (any ``<label>_tuning`` key), or a ``comparisons`` list (label ``comparison``).
    Each block may give ``holds``; ``claimed``/``versus`` sides give the numbers,
    otherwise its scalar entries are shown. The verdict is computed from the tunings
    (:func:`verdict_of`); the entry's own ``verdict`` is kept only when no tuning was measured.
    """
    raw = out.summary.get("claims")
    if isinstance(raw, Mapping):
        entries = [dict(v, id=v.get("id", k)) for k, v in raw.items() if isinstance(v, Mapping)]
    elif isinstance(raw, list):
        entries = [e for e in raw if isinstance(e, Mapping)]
    else:
        return []
    results: list[ClaimResult] = []
    for n, entry in enumerate(entries):
        better = str(entry.get("better", "lower"))
        blocks: list[tuple[str, Mapping[str, Any]]] = []
        raw_tunings = entry.get("tunings")
        if isinstance(raw_tunings, Mapping):
            blocks = [(str(k), v) for k, v in raw_tunings.items() if isinstance(v, Mapping)]
        elif isinstance(raw_tunings, list):
            blocks = [
                (str(t.get("label", "thesis" if i == 0 else "matched")), t)
                for i, t in enumerate(raw_tunings)
                if isinstance(t, Mapping)
            ]
        else:
            blocks = [
                (k[: -len("_tuning")], v)
                for k, v in entry.items()
                if k.endswith("_tuning") and isinstance(v, Mapping)
            ]
            comparisons = entry.get("comparisons")
            if not blocks and isinstance(comparisons, list):
                blocks = [
                    (str(c.get("comparison", f"comparison {i + 1}")), c)
                    for i, c in enumerate(comparisons)
                    if isinstance(c, Mapping)
                ]
        metric = str(entry.get("metric", entry.get("measure", "")))
        tunings = [_runner_tuning(block, label, out, better, metric) for label, block in blocks]
        claim = ClaimResult(
            id=str(entry.get("id", f"{out.name}-{n + 1}")),
            text=str(entry.get("claim", entry.get("text", ""))),
            thesis=str(entry.get("thesis", out.meta.get("thesis", ""))),
            metric=metric,
            verdict="",
            tunings=tunings,
            note=str(entry.get("note", "")),
            source=out.name,
            unit=unit_of(metric, out.plant),
        )
        results.append(_decide(claim, str(entry.get("verdict", "")).strip().lower()))
    return results


def _with_builtin_tunings(written: ClaimResult, builtin: ClaimResult) -> ClaimResult:
    """``written`` plus the built-in claim's further tunings that it does not cover (e.g. each tuned).

    A built-in tuning is covered when ``written`` has a tuning of the same label or measures one of
    the tuning's own runs (those that are not the built-in thesis-tuning runs).
    """
    labels = {t.label for t in written.tunings}
    runs = set(written.runs)
    thesis_runs = {s.run for s in builtin.tunings[0].sides} if builtin.tunings else set()
    extra = [
        t for t in builtin.tunings[1:]
        if t.label not in labels and not runs.intersection({s.run for s in t.sides} - thesis_runs)
    ]  # fmt: skip
    if not extra:
        return written
    return _decide(replace(written, tunings=[*written.tunings, *extra]))


def evaluate_claims(
    outputs: Sequence[ScenarioOutput],
    claims: Sequence[Claim] | None = None,
    checks: Sequence[ScenarioOutput] = (),
) -> list[ClaimResult]:
    """Build the claims table: built-in claims, each replaced by the runner-written claim it names.

    Args:
        outputs: Collected scenario outputs.
        claims: Claims to check (default :func:`iicontrol.report.thesis_claims.builtin_claims`).
        checks: Outputs that only the checks read, not shown as scenarios: the doubled-budget runs
            (:func:`iicontrol.report.each_tuned.doubled_outputs`).

    Returns:
        One :class:`ClaimResult` per claim, in the built-in order; a runner-written claim
        whose ``id`` is a built-in claim's ``id`` or in its ``replaced_by`` takes its place,
        other runner-written claims follow.

    """
    by_name = {o.name: o for o in [*checks, *outputs]}
    written = [c for o in outputs for c in parse_runner_claims(o)]
    by_id = {c.id: c for c in written}
    results: list[ClaimResult] = []
    placed: set[str] = set()
    if claims is None:
        claims = builtin_claims()
    for claim in claims:
        replacement = next((by_id[i] for i in (claim.id, *claim.replaced_by) if i in by_id), None)
        if replacement is None:
            results.append(evaluate_claim(claim, by_name))
        elif replacement.id not in placed:
            results.append(_with_builtin_tunings(replacement, evaluate_claim(claim, by_name)))
            placed.add(replacement.id)
    results += [c for c in written if c.id not in placed]
    return results
