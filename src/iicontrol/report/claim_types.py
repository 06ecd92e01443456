"""What a thesis claim is: the runs that measure it, the metric and how to compare (:mod:`.claims` evaluates)."""

from __future__ import annotations

from dataclasses import dataclass

Ref = tuple[str, str]
"""(scenario, variant)."""

TIE_RTOL = 0.01
"""Two values within this relative difference are a tie: neither side is better (1 %)."""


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
        metric: Metric key compared.
        kind: ``ordering``, ``bound`` or ``stability``.
        better: ``lower`` or ``higher`` (ordering claims).
        tunings: Thesis tuning first, then the matched tuning (ordering, stability).
        runs: Runs that must satisfy the bound (bound claims); each entry lists candidate
            names of one run (the first that exists is used).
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
