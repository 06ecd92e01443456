"""What a thesis claim is: the runs that measure it, the metric, how to compare, and how tunings make a verdict.

:mod:`.claims` evaluates the claims; the verdict rules are documented there.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

Ref = tuple[str, str]
"""(scenario, variant)."""

TIE_RTOL = 0.01
"""Two values within this relative difference are a tie: neither side is better (1 %)."""

THESIS = "thesis"
"""Label of the thesis's own tuning (always the first)."""
MATCHED = "matched"
"""Label of the matched tuning: runs ``<variant>-matched`` or scenario ``<scenario>-matched``."""
EACH_TUNED = "each tuned"
"""Label of the tuning where each controller is tuned on its own: runs ``<variant>-tuned`` or ``<scenario>-tuned``."""
EACH_TUNED_DOUBLED = "each tuned, doubled budget"
"""Label of the check of the each-tuned tuning: every controller tuned again with twice the budget.

Runs ``<variant>-tuned-2x`` or ``<scenario>-tuned-2x`` (the report builds them from ``tuning.json``).
It is a check, not a tuning of its own: it never enters the verdict (:data:`CHECKS`); the report says
whether the each-tuned state survives it (:func:`budget_check`).
"""
SUFFIXES = {MATCHED: "matched", EACH_TUNED: "tuned", EACH_TUNED_DOUBLED: "tuned-2x"}
"""Run-name suffix of each tuning beyond the thesis's."""
CHECKS = {EACH_TUNED_DOUBLED: EACH_TUNED}
"""Check label -> the tuning it checks; checks are measured and shown but do not enter the verdict."""

VERDICTS = (
    "confirmed",
    "refuted",
    "depends on tuning",
    "no difference",
    "not comparable",
    "not run",
)
"""Verdicts of a claim (rules in :mod:`.claims`)."""

MEASURED_STATES = ("holds", "fails", "tie")
"""States of a tuning that count towards the verdict."""

STATE_WORDS = {"holds": "holds", "fails": "refuted", "tie": "no difference"}
"""How a measured tuning state reads in a verdict's detail."""


@dataclass(frozen=True)
class Tuning:
    """One tuning of an ordering claim: candidate runs for each side (the first that exists is used)."""

    label: str
    claimed: tuple[Ref, ...]
    versus: tuple[Ref, ...]


@dataclass(frozen=True)
class RunTuning:
    """One further tuning of a bound claim: candidate runs per group of :attr:`Claim.runs`.

    A group without a run of this tuning keeps its thesis-tuning run; a tuning none of whose
    groups has a run of its own is not run.
    """

    label: str
    runs: tuple[tuple[Ref, ...], ...]


@dataclass(frozen=True)
class Claim:
    """A thesis claim and how to measure it.

    Attributes:
        id: Stable identifier.
        text: The claim, in the thesis's words (shortened).
        thesis: Where the thesis makes it (section, figures).
        metric: Metric key compared.
        kind: ``ordering``, ``bound`` or ``stability``.
        better: ``lower`` or ``higher`` (ordering claims).
        tunings: Thesis tuning first, then the others (matched, each tuned, ...; ordering and
            stability claims); any number.
        runs: Runs that must satisfy the bound at the thesis tuning (bound claims); each entry lists
            candidate names of one run (the first that exists is used).
        run_tunings: The bound claim's further tunings (:class:`RunTuning`).
        bound: Upper bound on the metric (bound claims).
        aggregate: For list-valued metrics (per axis): ``mean`` or ``maxabs``.
        null_value: Value of a metric present as ``null`` (e.g. ``inf`` for "no instability
            found up to the largest amplitude tried"); None: null means not available.
        rtol: Relative difference below which two values tie (ordering claims).
        note: How we read the claim (bounds, metric choice).
        replaced_by: Ids of runner-written claims (``summary.json["claims"]``) that measure the
            same thing more completely and take this claim's place when present.

    """

    id: str
    text: str
    thesis: str
    metric: str
    kind: str = "ordering"
    better: str = "lower"
    tunings: tuple[Tuning, ...] = ()
    runs: tuple[tuple[Ref, ...], ...] = ()
    run_tunings: tuple[RunTuning, ...] = ()
    bound: float | None = None
    aggregate: str = "mean"
    null_value: float | None = None
    rtol: float = TIE_RTOL
    note: str = ""
    replaced_by: tuple[str, ...] = ()

    def scenarios(self) -> set[str]:
        """Return the scenarios of this claim's bound runs and thesis-tuning runs (not the matched ones)."""
        refs = [ref for group in self.runs for ref in group]
        for t in self.tunings[:1]:
            refs += list(t.claimed) + list(t.versus)
        return {scn for scn, _ in refs}


def verdict_of(states: Sequence[str]) -> str:
    """Return the verdict from the per-tuning states (``TuningResult.state``; rules in :mod:`.claims`).

    Args:
        states: Per tuning ``holds``, ``fails``, ``tie``, ``not comparable`` or ``not run``.

    """
    measured = [s for s in states if s in MEASURED_STATES]
    if not measured:
        return "not comparable" if "not comparable" in states else "not run"
    if all(s == "holds" for s in measured):
        return "confirmed"
    if all(s == "fails" for s in measured):
        return "refuted"
    if all(s == "tie" for s in measured):
        return "no difference"
    return "depends on tuning"


def tuning_phrase(label: str) -> str:
    """How a tuning is named in a verdict's detail: ``thesis tuning``, ``matched tuning``, ..."""
    if label in (THESIS, MATCHED):
        return f"{label} tuning"
    if label == EACH_TUNED:
        return "each controller's own tuning"
    if label == EACH_TUNED_DOUBLED:
        return "each controller's own tuning at twice the budget (check)"
    return label


def budget_check(tunings: Sequence[Any]) -> str:
    """Say whether the each-tuned state survives the doubled-budget check; ``""`` when there is nothing to say.

    Args:
        tunings: Tuning results, each with a ``label`` and a ``state``.

    Returns:
        ``survives a doubled budget (holds again)``, ``does not survive a doubled budget (holds, then
        refuted; the verdict would read ...)``, ``doubled budget not run`` (each tuned measured, the
        check missing), or ``""`` when the each-tuned tuning itself was not measured.

    """
    by_label = {t.label: t for t in tunings}
    once, twice = by_label.get(EACH_TUNED), by_label.get(EACH_TUNED_DOUBLED)
    if once is None or once.state not in MEASURED_STATES:
        return ""
    if twice is None or twice.state not in MEASURED_STATES:
        return "doubled budget not run"
    if twice.state == once.state:
        return f"survives a doubled budget ({STATE_WORDS[twice.state]} again)"
    states = [twice.state if t.label == EACH_TUNED else t.state for t in tunings if t.label not in CHECKS]
    return (
        f"does not survive a doubled budget ({STATE_WORDS[once.state]}, then {STATE_WORDS[twice.state]}; "
        f"the verdict would read {verdict_of(states)})"
    )


def _join(phrases: list[str]) -> str:
    return phrases[0] if len(phrases) == 1 else ", ".join(phrases[:-1]) + " and " + phrases[-1]


def verdict_detail(tunings: Sequence[Any]) -> str:
    """Say what was measured at which tuning, e.g. ``holds at thesis tuning, refuted at matched tuning``.

    Args:
        tunings: Tuning results, each with a ``label`` and a ``state`` (``holds``, ``fails``, ``tie``,
            ``not comparable``, ``not run``).

    Measured tunings are grouped by outcome in the order they first appear; tunings not run or
    not comparable are listed after a semicolon. Checks (:data:`CHECKS`) are left out.

    """
    groups: dict[str, list[str]] = {}
    for t in tunings:
        if t.label in CHECKS:
            continue
        groups.setdefault(t.state, []).append(tuning_phrase(t.label))
    parts = [f"{STATE_WORDS[state]} at {_join(names)}" for state, names in groups.items() if state in STATE_WORDS]
    rest = [f"{state}: {_join(names)}" for state, names in groups.items() if state not in STATE_WORDS]
    return "; ".join(filter(None, [", ".join(parts), *rest]))
