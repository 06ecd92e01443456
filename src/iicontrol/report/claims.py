"""The claims table: each thesis claim beside our measurement, with the numbers and the runs.

Verdicts:

- an **ordering** claim ("A beats B on metric m") is *confirmed* when the claimed
  ordering holds at the thesis's tuning and at the matched tuning, *refuted* when
  it is reversed at both, and *depends on tuning* otherwise; when only one tuning
  was run the verdict is *partial* ("thesis tuning only"); when neither was run,
  *not run*; when the runs exist but lack the metric, *not comparable*; when the two
  sides agree within :data:`TIE_RTOL` (1 %) at every tuning, *no difference* (a tie
  counts as neither holding nor reversed);
- a **bound** claim ("both track accurately") is confirmed when every listed run
  ends ``ok`` with the metric below the stated bound (our reading of the thesis's
  words, printed in the table), refuted otherwise;
- a **stability** claim ("B diverges, A does not") holds when the claimed run ends
  ``ok`` and the other ``diverged``.

Comparisons respect divergence: a run that ends ``ok`` beats one that diverged
whatever the metric; of two diverged runs the later divergence is better.

**Matched tuning.** A matched-tuning run is found by name: variant
``<variant>-matched`` of the same scenario, the same variant in scenario
``<scenario>-matched``, or (chapter 8) the ``matched`` variant of the I&I
scenarios, whose target equals the L1 reference system. When only one side has
a matched run, the other side keeps its thesis-tuning run.

**Claims written by runners.** A scenario's ``summary.json`` may carry its own
``claims`` (a list, or a mapping id -> entry); one whose ``id`` equals a built-in
claim's id, or is listed in its ``replaced_by``, takes that claim's place; the others
are added. Entry format (all keys optional except ``claim``; other shapes accepted by
:func:`parse_runner_claims`)::

    {"id": "ch6-variance", "claim": "The I&I observer has the smaller error variance",
     "thesis": "6.4, Fig. 6.5", "metric": "vel_est_err_std", "better": "lower",
     "tunings": [{"label": "thesis", "holds": true,
                  "claimed": {"run": "ii", "value": 0.05}, "versus": {"run": "luenberger", "value": 0.002}},
                 {"label": "matched", ...}],
     "verdict": "refuted", "note": "..."}

``holds`` is computed from the values when absent; ``verdict`` from the tunings.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .claim_types import TIE_RTOL, Claim, Ref
from .collect import ScenarioOutput
from .thesis_claims import builtin_claims

VERDICTS = (
    "confirmed",
    "refuted",
    "depends on tuning",
    "no difference",
    "partial",
    "not comparable",
    "not run",
)

@dataclass
class Measured:
    """One run's side of a comparison."""

    run: str
    value: float | None
    status: str
    diverged_at: float | None = None

    def describe(self, short: str | None = None) -> str:
        """``name = value`` (or its divergence)."""
        name = short or self.run
        if self.status == "diverged":
            when = f" at t = {fmt_number(self.diverged_at)}" if self.diverged_at is not None else ""
            tail = f", {fmt_number(self.value)}" if self.value is not None else ""
            return f"{name}: diverged{when}{tail}"
        return f"{name}: {fmt_number(self.value)}"

    def describe_status(self, short: str | None = None) -> str:
        """``name: ok`` or ``name: diverged at t = ...``."""
        name = short or self.run
        if self.status == "diverged" and self.diverged_at is not None:
            return f"{name}: diverged at t = {fmt_number(self.diverged_at)}"
        return f"{name}: {self.status}"


@dataclass
class TuningResult:
    """The outcome of one tuning (or of a bound check)."""

    label: str
    holds: bool | None
    sides: list[Measured] = field(default_factory=list)
    text: str = ""
    tie: bool = False

    @property
    def outcome(self) -> str | None:
        """``holds``, ``reversed``, ``tie`` or None (not run, not comparable)."""
        if self.tie:
            return "tie"
        return None if self.holds is None else ("holds" if self.holds else "reversed")


@dataclass
class ClaimResult:
    """A row of the claims table."""

    id: str
    text: str
    thesis: str
    metric: str
    verdict: str
    tunings: list[TuningResult]
    note: str = ""
    source: str = "built-in"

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
        )
    table = out.summary.get(metric)
    if isinstance(table, Mapping) and variant in table:
        return Measured(run=run, value=_number(table[variant], aggregate), status="ok")
    flat = out.summary.get(f"{metric}_{variant}")
    if flat is not None:
        return Measured(run=run, value=_number(flat, aggregate), status="ok")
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


def _evaluate_ordering(claim: Claim, outputs: Mapping[str, ScenarioOutput]) -> list[TuningResult]:
    results: list[TuningResult] = []
    base: tuple[Measured | None, Measured | None] = (None, None)
    for i, tuning in enumerate(claim.tunings):
        a = _first(outputs, tuning.claimed, claim)
        b = _first(outputs, tuning.versus, claim)
        if i == 0:
            base = (a, b)
        elif a is not None or b is not None:  # matched tuning: the other side keeps its thesis run
            a = a if a is not None else base[0]
            b = b if b is not None else base[1]
        if a is None or b is None:
            results.append(TuningResult(tuning.label, None, [s for s in (a, b) if s is not None], "not run"))
            continue
        na, nb = _short(a.run, b.run), _short(b.run, a.run)
        if claim.kind == "stability":
            holds = a.status == "ok" and b.status == "diverged"
            text = f"{a.describe_status(na)} vs {b.describe_status(nb)} ({'holds' if holds else 'fails'})"
            results.append(TuningResult(tuning.label, holds, [a, b], text))
            continue
        outcome = _compare(a, b, claim.better, claim.rtol)
        sep = (">" if claim.better == "higher" else "<") if outcome == "holds" else "vs"
        mark = {"holds": "holds", "reversed": "reversed", "tie": f"equal within {claim.rtol:.0%}"}.get(
            str(outcome), "not comparable"
        )
        text = f"{a.describe(na)} {sep} {b.describe(nb)} ({mark})"
        holds_: bool | None = None if outcome in (None, "tie") else outcome == "holds"
        results.append(TuningResult(tuning.label, holds_, [a, b], text, tie=outcome == "tie"))
    return results


def _evaluate_bound(claim: Claim, outputs: Mapping[str, ScenarioOutput]) -> list[TuningResult]:
    found = [_first(outputs, group, claim) for group in claim.runs]
    sides = [m for m in found if m is not None]
    if not sides or len(sides) < len(found):
        return [TuningResult("thesis", None, sides, "not run" if not sides else "some runs missing")]
    bound = claim.bound if claim.bound is not None else math.inf
    shown = "; ".join(s.describe() for s in sides)
    if any(s.status == "diverged" for s in sides):
        holds: bool | None = False
    elif any(s.value is None for s in sides):  # e.g. a run too short for the metric's window
        return [TuningResult("thesis", None, sides, f"{shown} (metric not available)")]
    else:
        holds = all(s.value is not None and s.value < bound for s in sides)
    mark = "holds" if holds else "fails"
    return [TuningResult("thesis", holds, sides, f"{shown} (bound {fmt_number(bound)}: {mark})")]


def verdict_of(outcomes: Sequence[bool | str | None], n_tunings: int) -> str:
    """Return the verdict from the per-tuning outcomes.

    Args:
        outcomes: Per tuning ``True``/``"holds"``, ``False``/``"reversed"``, ``"tie"``, or
            None (not run or not comparable).
        n_tunings: Tunings the claim defines.

    """
    mapped = ["holds" if o is True else "reversed" if o is False else o for o in outcomes]
    known = [o for o in mapped if o is not None]
    if not known:
        return "not run"
    if n_tunings > 1 and len(known) < n_tunings:
        return "partial"
    if all(o == "holds" for o in known):
        return "confirmed"
    if all(o == "reversed" for o in known):
        return "refuted"
    if all(o == "tie" for o in known):
        return "no difference"
    return "depends on tuning"


def evaluate_claim(claim: Claim, outputs: Mapping[str, ScenarioOutput]) -> ClaimResult:
    """Measure one built-in claim on the collected outputs."""
    if claim.kind == "bound":
        tunings = _evaluate_bound(claim, outputs)
        n = 1
    else:
        tunings = _evaluate_ordering(claim, outputs)
        n = len(claim.tunings)
    verdict = verdict_of([t.outcome for t in tunings], n)
    if verdict == "not run" and any(t.sides for t in tunings):
        verdict = "not comparable"  # the runs exist but lack the metric (e.g. too short for its window)
    return ClaimResult(claim.id, claim.text, claim.thesis, claim.metric, verdict, tunings, claim.note)


def _side(entry: Any, scenario: str) -> Measured | None:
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


def _runner_tuning(block: Mapping[str, Any], label: str, out: ScenarioOutput, better: str) -> TuningResult:
    """One tuning of a runner-written claim: the documented format, or any block with ``holds``."""
    a, b = _side(block.get("claimed"), out.name), _side(block.get("versus"), out.name)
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
    otherwise its scalar entries are shown. The entry's ``verdict`` is used when it is
    one of :data:`VERDICTS`, else computed from the tunings.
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
        tunings = [_runner_tuning(block, label, out, better) for label, block in blocks]
        verdict = str(entry.get("verdict", "")).strip().lower()
        if verdict not in VERDICTS:
            verdict = verdict_of([t.outcome for t in tunings], max(len(tunings), 1))
        results.append(
            ClaimResult(
                id=str(entry.get("id", f"{out.name}-{n + 1}")),
                text=str(entry.get("claim", entry.get("text", ""))),
                thesis=str(entry.get("thesis", out.meta.get("thesis", ""))),
                metric=str(entry.get("metric", entry.get("measure", ""))),
                verdict=verdict,
                tunings=tunings,
                note=str(entry.get("note", "")),
                source=out.name,
            )
        )
    return results


def evaluate_claims(
    outputs: Sequence[ScenarioOutput], claims: Sequence[Claim] | None = None
) -> list[ClaimResult]:
    """Build the claims table: built-in claims, each replaced by the runner-written claim it names.

    Args:
        outputs: Collected scenario outputs.
        claims: Claims to check (default :func:`iicontrol.report.thesis_claims.builtin_claims`).

    Returns:
        One :class:`ClaimResult` per claim, in the built-in order; a runner-written claim
        whose ``id`` is a built-in claim's ``id`` or in its ``replaced_by`` takes its place,
        other runner-written claims follow.

    """
    by_name = {o.name: o for o in outputs}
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
            results.append(replacement)
            placed.add(replacement.id)
    results += [c for c in written if c.id not in placed]
    return results
