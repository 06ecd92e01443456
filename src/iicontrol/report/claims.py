"""The claims table: each thesis claim beside our measurement, with the numbers and the runs.

Verdicts (issue 7, SPEC section 5):

- an **ordering** claim ("A beats B on metric m") is *confirmed* when the claimed
  ordering holds at the thesis's tuning and at the matched tuning, *refuted* when
  it is reversed at both, and *depends on tuning* otherwise; when only one tuning
  was run the verdict is *partial* ("thesis tuning only"); when neither was run,
  *not run*; when the runs exist but lack the metric, *not comparable*;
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
``claims`` (a list, or a mapping id -> entry); those replace the built-in claims
that refer only to that scenario. Entry format (all keys optional except ``claim``)::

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

from .collect import ScenarioOutput

Ref = tuple[str, str]
"""(scenario, variant)."""

VERDICTS = ("confirmed", "refuted", "depends on tuning", "partial", "not comparable", "not run")


@dataclass(frozen=True)
class Tuning:
    """One tuning of an ordering claim: candidate runs for each side (the first that exists is used)."""

    label: str
    claimed: tuple[Ref, ...]
    versus: tuple[Ref, ...]


@dataclass(frozen=True)
class Claim:
    """A thesis claim and how to measure it.

    Attributes:
        id: Stable identifier.
        text: The claim, in the thesis's words (shortened).
        thesis: Where the thesis makes it (section, figures).
        metric: SPEC 6.9 metric key compared.
        kind: ``ordering``, ``bound`` or ``stability``.
        better: ``lower`` or ``higher`` (ordering claims).
        tunings: Thesis tuning first, then the matched tuning (ordering, stability).
        runs: Runs that must satisfy the bound (bound claims); each entry lists candidate
            names of one run (the first that exists is used).
        bound: Upper bound on the metric (bound claims).
        aggregate: For list-valued metrics (per axis): ``mean`` or ``maxabs``.
        null_value: Value of a metric present as ``null`` (e.g. ``inf`` for "no instability
            found up to the largest amplitude tried"); None: null means not available.
        note: How we read the claim (bounds, metric choice).
    """

    id: str
    text: str
    thesis: str
    metric: str
    kind: str = "ordering"
    better: str = "lower"
    tunings: tuple[Tuning, ...] = ()
    runs: tuple[tuple[Ref, ...], ...] = ()
    bound: float | None = None
    aggregate: str = "mean"
    null_value: float | None = None
    note: str = ""

    def scenarios(self) -> set[str]:
        """The scenarios of this claim's bound runs and thesis-tuning runs (not the matched ones)."""
        refs = [ref for group in self.runs for ref in group]
        for t in self.tunings[:1]:
            refs += list(t.claimed) + list(t.versus)
        return {scn for scn, _ in refs}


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


@dataclass
class TuningResult:
    """The outcome of one tuning (or of a bound check)."""

    label: str
    holds: bool | None
    sides: list[Measured] = field(default_factory=list)
    text: str = ""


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
        """The tuning result with this label."""
        return next((t for t in self.tunings if t.label == label), None)


def fmt_number(value: Any) -> str:
    """Four significant digits; ``—`` for missing values."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.4g}"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(fmt_number(v) for v in value) + "]"
    return str(value)


# --------------------------------------------------------------------------- built-in claims
def _matched(*refs: Ref) -> tuple[Ref, ...]:
    out: list[Ref] = []
    for scn, var in refs:
        out += [(scn, f"{var}-matched"), (f"{scn}-matched", var)]
    return tuple(out)


def _pair(label_scn: str, claimed: Sequence[str], versus: Sequence[str]) -> tuple[Tuning, Tuning]:
    thesis = Tuning("thesis", tuple((label_scn, v) for v in claimed), tuple((label_scn, v) for v in versus))
    matched = Tuning(
        "matched",
        _matched(*((label_scn, v) for v in claimed)),
        _matched(*((label_scn, v) for v in versus)),
    )
    return thesis, matched


def _drilling_claims() -> list[Claim]:
    claims: list[Claim] = []
    what = (
        ("energy", "effort_F_pad", "I&I adaptive control consumes less energy than L1 adaptive control"),
        ("tracking", "H_err_max_150_200", "I&I adaptive control tracks the reference better than L1"),
        ("magnitude", "F_pad_max", "The I&I adaptive control signal is smaller than the L1 one"),
    )
    for key, metric, text in what:
        for case in (1, 2, 3):
            ii, l1 = f"ch8-ii-case{case}", f"ch8-l1-case{case}"
            thesis = Tuning("thesis", ((ii, "ii-adaptive"),), ((l1, "l1-adaptive"),))
            matched = Tuning(
                "matched",
                ((ii, "matched"), (ii, "ii-adaptive-matched")),
                ((l1, "l1-adaptive-matched"), (l1, "matched")),
            )
            claims.append(
                Claim(
                    id=f"ch8-{key}-case{case}",
                    text=f"{text} (case {case})",
                    thesis="8.4 (Figs 8.2-8.8), 8.5",
                    metric=metric,
                    tunings=(thesis, matched),
                    note="matched tuning: the I&I target equals the L1 reference system (K = a_m)",
                )
            )
    claims.append(
        Claim(
            id="ch8-l1-condition",
            text="The L1-norm condition (8.35) holds (thesis value 9.0181e-17 < 1)",
            thesis="8.4, eq. (8.35)",
            metric="l1_condition",
            kind="bound",
            runs=((("ch8-l1-nominal", "l1-adaptive"),),),
            bound=1.0,
            note="SPEC 6.8 definition of the condition (8.29); the printed value is implausible (SPEC 1, (8.35))",
        )
    )
    return claims


def builtin_claims() -> list[Claim]:
    """The thesis's claims that SPEC section 5 asks the report to check, in chapter order."""
    observer_ii = ("ii-observer", "ii", "ii-ii")
    return [
        Claim(
            id="ch5-nominal-accuracy",
            text="Under nominal parameters both controllers track the helix accurately",
            thesis="5.4.1, Figs 5.2-5.7",
            metric="pos_err_max_20_30",
            kind="bound",
            runs=((("ch5-nominal", "ii"),), (("ch5-nominal", "backstepping"),)),
            bound=0.01,
            note="'accurately' read as a maximum position error below 1 cm over t in [20, 30] s",
        ),
        Claim(
            id="ch5-chattering",
            text="The I&I control inputs have less chattering than backstepping's",
            thesis="5.4.1, Figs 5.8-5.9",
            metric="tv_tau",
            tunings=_pair("ch5-nominal", ("ii",), ("backstepping",)),
            note="chattering measured as the total variation of the torque, sum of |Δτ|",
        ),
        Claim(
            id="ch5-uncertain-below",
            text="Near backstepping's instability point, I&I performs better than backstepping",
            thesis="5.4.2, Figs 5.10-5.17",
            metric="pos_err_rms",
            tunings=_pair("ch5-uncertain-below", ("ii",), ("backstepping",)),
        ),
        Claim(
            id="ch5-uncertain-above",
            text="Beyond that point backstepping becomes unstable while I&I stays stable",
            thesis="5.4.2, Figs 5.18-5.19",
            metric="status",
            kind="stability",
            tunings=_pair("ch5-uncertain-above", ("ii",), ("backstepping",)),
        ),
        Claim(
            id="ch5-robustness",
            text="The robustness of I&I control is better than that of backstepping (larger tolerated A)",
            thesis="5.4.2, 5.5",
            metric="smallest_unstable_A_at_m1",
            better="higher",
            tunings=_pair("ch5-stability-map", ("ii",), ("backstepping",)),
            null_value=math.inf,
            note=(
                "smallest relative amplitude of k_r(t), I_R(t) at the default frequencies at which the controller "
                "is not stable (SPEC 6.16); inf: stable up to the largest amplitude of the map"
            ),
        ),
        Claim(
            id="ch5-robustness-region",
            text="I&I is stable over a larger region of uncertainty amplitude and frequency than backstepping",
            thesis="5.4.2, 5.5 (beyond: SPEC section 5 stability map)",
            metric="stable",
            better="higher",
            tunings=_pair("ch5-stability-map", ("ii",), ("backstepping",)),
            note="number of stable points of the amplitude x frequency grid (SPEC 6.16 criterion)",
        ),
        Claim(
            id="ch6-variance",
            text="The variance of the I&I observer's estimation error is much smaller than the Luenberger observer's",
            thesis="6.4, Fig. 6.5; 9.2",
            metric="vel_est_err_std",
            tunings=_pair("ch6-observers", observer_ii, ("luenberger",)),
            note="standard deviation of the velocity-estimation error over t >= 5 s, mean of the three axes",
        ),
        Claim(
            id="ch6-mean",
            text="The I&I observer's estimation error has zero mean",
            thesis="6.4, Fig. 6.4",
            metric="vel_est_err_mean",
            kind="bound",
            runs=(tuple(("ch6-observers", v) for v in observer_ii),),
            bound=0.01,
            aggregate="maxabs",
            note="'zero mean' read as |mean| below 0.01 m/s on every axis over t >= 5 s",
        ),
        Claim(
            id="ch7-smoothness",
            text="L1 adaptive control produces a smoother control signal than I&I adaptive control",
            thesis="7.3, Fig. 7.11; 7.4",
            metric="tv_tau",
            tunings=_pair("ch7-adaptive", ("l1-adaptive",), ("ii-adaptive",)),
            note="smoothness measured as the total variation of the torque, sum of |Δτ|",
        ),
        Claim(
            id="ch7-tracking",
            text="Both adaptive controllers show acceptable trajectory tracking",
            thesis="7.3-7.4, Figs 7.3-7.10",
            metric="pos_err_max_20_30",
            kind="bound",
            runs=((("ch7-adaptive", "ii-adaptive"),), (("ch7-adaptive", "l1-adaptive"),)),
            bound=0.05,
            note="'acceptable' read as a maximum position error below 5 cm over t in [20, 30] s",
        ),
        *_drilling_claims(),
    ]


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
    outputs: Mapping[str, ScenarioOutput], ref: Ref, metric: str, aggregate: str = "mean", null: float | None = None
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


def _better(a: Measured, b: Measured, better: str) -> bool | None:
    """Whether ``a`` beats ``b`` (None when they cannot be compared)."""
    a_div, b_div = a.status == "diverged", b.status == "diverged"
    if a_div != b_div:
        return b_div
    if a_div and b_div:
        if a.diverged_at is None or b.diverged_at is None:
            return None
        return a.diverged_at > b.diverged_at
    if a.value is None or b.value is None or a.value == b.value:
        return None  # not comparable, or a tie: the claimed superiority is not shown either way
    return a.value > b.value if better == "higher" else a.value < b.value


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
        if claim.kind == "stability":
            holds: bool | None = a.status == "ok" and b.status == "diverged"
        else:
            holds = _better(a, b, claim.better)
        sep = {True: ">" if claim.better == "higher" else "<", False: "vs", None: "vs"}[holds]
        if claim.kind == "stability":
            sep = "vs"
        mark = {True: "holds", False: "reversed", None: "not comparable"}[holds]
        if holds is None and a.value is not None and a.value == b.value and a.status == b.status:
            mark = "equal"
        text = f"{a.describe(_short(a.run, b.run))} {sep} {b.describe(_short(b.run, a.run))} ({mark})"
        results.append(TuningResult(tuning.label, holds, [a, b], text))
    return results


def _evaluate_bound(claim: Claim, outputs: Mapping[str, ScenarioOutput]) -> list[TuningResult]:
    found = [_first(outputs, group, claim) for group in claim.runs]
    sides = [m for m in found if m is not None]
    if not sides or len(sides) < len(found):
        return [TuningResult("thesis", None, sides, "not run" if not sides else "some runs missing")]
        return [TuningResult("thesis", None, [], "not run")]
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


def verdict_of(holds: Sequence[bool | None], n_tunings: int) -> str:
    """Verdict from the per-tuning outcomes (None: not run or not comparable)."""
    known = [h for h in holds if h is not None]
    if not known:
        return "not run"
    if n_tunings <= 1:
        return "confirmed" if known[0] else "refuted"
    if len(known) < n_tunings:
        return "partial"
    if all(known):
        return "confirmed"
    if not any(known):
        return "refuted"
    return "depends on tuning"


def evaluate_claim(claim: Claim, outputs: Mapping[str, ScenarioOutput]) -> ClaimResult:
    """Measure one built-in claim on the collected outputs."""
    if claim.kind == "bound":
        tunings = _evaluate_bound(claim, outputs)
        n = 1
    else:
        tunings = _evaluate_ordering(claim, outputs)
        n = len(claim.tunings)
    verdict = verdict_of([t.holds for t in tunings], n)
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


def parse_runner_claims(out: ScenarioOutput) -> list[ClaimResult]:
    """Claims a runner wrote into ``summary.json`` (format in the module docstring)."""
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
        tunings_raw = entry.get("tunings", [])
        if isinstance(tunings_raw, Mapping):
            tunings_raw = [dict(v, label=v.get("label", k)) for k, v in tunings_raw.items() if isinstance(v, Mapping)]
        tunings: list[TuningResult] = []
        for i, t in enumerate(tunings_raw if isinstance(tunings_raw, list) else []):
            if not isinstance(t, Mapping):
                continue
            a, b = _side(t.get("claimed"), out.name), _side(t.get("versus"), out.name)
            holds = t.get("holds")
            if not isinstance(holds, bool):
                holds = _better(a, b, better) if a is not None and b is not None else None
            sides = [s for s in (a, b) if s is not None]
            if "text" in t:
                text = str(t["text"])
            elif len(sides) == 2:
                mark = {True: "holds", False: "reversed", None: "not comparable"}[holds]
                text = f"{sides[0].describe(_short(sides[0].run, sides[1].run))} vs " \
                       f"{sides[1].describe(_short(sides[1].run, sides[0].run))} ({mark})"
            else:
                text = "; ".join(s.describe() for s in sides) or "—"
            tunings.append(TuningResult(str(t.get("label", "thesis" if i == 0 else "matched")), holds, sides, text))
        verdict = str(entry.get("verdict", "")).strip().lower()
        if verdict not in VERDICTS:
            verdict = verdict_of([t.holds for t in tunings], max(len(tunings), 1))
        results.append(
            ClaimResult(
                id=str(entry.get("id", f"{out.name}-{n + 1}")),
                text=str(entry.get("claim", entry.get("text", ""))),
                thesis=str(entry.get("thesis", out.meta.get("thesis", ""))),
                metric=str(entry.get("metric", "")),
                verdict=verdict,
                tunings=tunings,
                note=str(entry.get("note", "")),
                source=out.name,
            )
        )
    return results


def evaluate_claims(outputs: Sequence[ScenarioOutput], claims: Sequence[Claim] | None = None) -> list[ClaimResult]:
    """The claims table: built-in claims (minus those a runner replaced) and runner-written claims.

    Args:
        outputs: Collected scenario outputs.
        claims: Claims to check (default :func:`builtin_claims`).

    Returns:
        One :class:`ClaimResult` per claim, built-in claims first in chapter order,
        each runner's claims in place of the built-in ones it replaces.
    """
    by_name = {o.name: o for o in outputs}
    written = {o.name: parse_runner_claims(o) for o in outputs}
    written = {k: v for k, v in written.items() if v}
    results: list[ClaimResult] = []
    placed: set[str] = set()
    for claim in claims if claims is not None else builtin_claims():
        scns = claim.scenarios()
        owner = next(iter(scns)) if len(scns) == 1 else None
        if owner in written:
            if owner not in placed:
                results += written[owner]
                placed.add(owner)
            continue
        results.append(evaluate_claim(claim, by_name))
    for name, extra in written.items():
        if name not in placed:
            results += extra
    return results
