"""The claims table's verdict rules (iicontrol.report.claims), on hand-made outputs whose outcome is known.

The rules: a tuning holds, fails, ties (within 1 %), is not comparable or not run; the verdict reads
only the measured tunings (confirmed, refuted, no difference, depends on tuning), for any number of
tunings, and its detail says which tuning gave what.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from iicontrol.api import load_scenario
from iicontrol.report.claim_types import EACH_TUNED, EACH_TUNED_DOUBLED, MATCHED, Claim, RunTuning, Tuning
from iicontrol.report.claims import evaluate_claim, evaluate_claims, verdict_detail, verdict_of
from iicontrol.report.collect import ScenarioOutput
from iicontrol.report.thesis_claims import builtin_claims


def _out(name: str, metrics: dict[str, dict], summary: dict | None = None, plant: str = "quadrotor") -> ScenarioOutput:
    return ScenarioOutput(name=name, path=Path(name), meta={"plant": plant}, metrics=metrics, summary=summary or {})


@pytest.mark.parametrize(
    ("states", "verdict"),
    [
        (["holds", "holds"], "confirmed"),
        (["fails", "fails"], "refuted"),
        (["holds", "fails"], "depends on tuning"),
        (["fails", "holds"], "depends on tuning"),
        (["holds", "not run"], "confirmed"),  # a tuning not run does not weaken the verdict
        (["fails", "not run", "not run"], "refuted"),  # a measured failure is a refutation
        (["not run", "not run"], "not run"),
        (["not comparable", "not run"], "not comparable"),
        (["holds"], "confirmed"),
        (["tie", "tie"], "no difference"),
        (["tie", "not run", "tie"], "no difference"),
        (["holds", "tie"], "depends on tuning"),
        (["fails", "tie"], "depends on tuning"),
        (["holds", "holds", "holds", "fails"], "depends on tuning"),  # any number of tunings
        (["holds", "not comparable"], "confirmed"),
    ],
)
def test_verdict_rules(states, verdict):
    assert verdict_of(states) == verdict


class _T:
    def __init__(self, label, state):
        self.label, self.state = label, state


def test_verdict_detail_says_which_tuning_gave_what():
    detail = verdict_detail([_T("thesis", "holds"), _T(MATCHED, "fails"), _T(EACH_TUNED, "not run")])
    assert detail == "holds at thesis tuning, refuted at matched tuning; not run: each controller's own tuning"
    assert (
        verdict_detail([_T("thesis", "tie"), _T(MATCHED, "tie")]) == "no difference at thesis tuning and matched tuning"
    )
    assert verdict_detail([_T("a", "holds"), _T("b", "fails"), _T("c", "holds")]) == "holds at a and c, refuted at b"


CHATTER = Claim(
    id="t",
    text="a chatters less than b",
    thesis="x",
    metric="tv_tau",
    tunings=(
        Tuning("thesis", (("s", "a"),), (("s", "b"),)),
        Tuning(MATCHED, (("s", "a-matched"),), (("s", "b-matched"),)),
        Tuning(EACH_TUNED, (("s", "a-tuned"),), (("s", "b-tuned"),)),
    ),
)


def test_ordering_claim_with_three_tunings_and_the_matched_fallback():
    both = _out("s", {"a": {"tv_tau": 1.0}, "b": {"tv_tau": 2.0}, "a-matched": {"tv_tau": 1.5}})
    result = evaluate_claim(CHATTER, {"s": both})
    assert [t.state for t in result.tunings] == ["holds", "holds", "not run"]
    assert result.verdict == "confirmed"  # matched: a-matched (1.5) against b's thesis run (2.0)
    assert [s.run for s in result.tuning(MATCHED).sides] == ["s/a-matched", "s/b"]
    assert result.detail == "holds at thesis tuning and matched tuning; not run: each controller's own tuning"
    assert "a: 1 N m < b: 2 N m (holds)" == result.tunings[0].text and result.unit == "N m"
    mixed = _out("s", {"a": {"tv_tau": 1.0}, "b": {"tv_tau": 2.0}, "b-matched": {"tv_tau": 0.5}})
    result = evaluate_claim(CHATTER, {"s": mixed})
    assert result.verdict == "depends on tuning"
    assert result.detail.startswith("holds at thesis tuning, refuted at matched tuning")
    reversed_ = _out("s", {"a": {"tv_tau": 3.0}, "b": {"tv_tau": 2.0}, "a-tuned": {"tv_tau": 2.5}})
    assert evaluate_claim(CHATTER, {"s": reversed_}).verdict == "refuted"
    only_thesis = _out("s", {"a": {"tv_tau": 3.0}, "b": {"tv_tau": 2.0}})
    assert evaluate_claim(CHATTER, {"s": only_thesis}).verdict == "refuted"
    assert evaluate_claim(CHATTER, {}).verdict == "not run"


def test_values_within_one_percent_tie():
    close = _out("s", {"a": {"tv_tau": 1.000}, "b": {"tv_tau": 1.005}, "a-matched": {"tv_tau": 0.996}})
    result = evaluate_claim(CHATTER, {"s": close})
    assert [t.state for t in result.tunings] == ["tie", "tie", "not run"] and result.verdict == "no difference"
    assert "equal within 1%" in result.tunings[0].text


def test_divergence_outranks_the_metric_and_carries_its_unit():
    out = _out(
        "s", {"a": {"tv_tau": 9.0, "status": "ok"}, "b": {"tv_tau": 0.1, "status": "diverged", "diverged_at": 3.0}}
    )
    result = evaluate_claim(CHATTER, {"s": out})
    assert result.tunings[0].holds is True and "b: diverged at 3 s, 0.1 N m" in result.tunings[0].text
    out = _out("s", {"a": {"status": "diverged", "diverged_at": 2.0}, "b": {"status": "diverged", "diverged_at": 5.0}})
    assert evaluate_claim(CHATTER, {"s": out}).tunings[0].holds is False
    drilled = _out("d", {"a": {"status": "diverged", "diverged_at": 2.0}, "b": {}}, plant="drilling")
    claim = Claim(
        id="d", text="x", thesis="x", metric="effort_F_pad", tunings=(Tuning("thesis", (("d", "a"),), (("d", "b"),)),)
    )
    assert "a: diverged at 2 m" in evaluate_claim(claim, {"d": drilled}).tunings[0].text  # drilled distance


def test_stability_claim_fails_when_both_diverge():
    claim = Claim(
        id="st", text="b diverges, a does not", thesis="x", metric="status", kind="stability",
        tunings=CHATTER.tunings,
    )  # fmt: skip
    both = _out(
        "s", {"a": {"status": "diverged", "diverged_at": 5.37}, "b": {"status": "diverged", "diverged_at": 2.5}}
    )
    result = evaluate_claim(claim, {"s": both})
    assert result.verdict == "refuted" and result.tunings[0].state == "fails"
    assert "a: diverged at 5.37 s vs b: diverged at 2.5 s (fails)" == result.tunings[0].text
    good = _out("s", {**both.metrics, "a-matched": {"status": "ok"}})
    assert evaluate_claim(claim, {"s": good}).verdict == "depends on tuning"


BOUND = Claim(
    id="b", text="both accurate", thesis="x", metric="pos_err_max", kind="bound",
    runs=((("s", "a"),), (("s", "b"),)),
    run_tunings=(RunTuning(MATCHED, ((("s", "a-matched"),), (("s", "b-matched"),))),),
    bound=0.01,
)  # fmt: skip


def test_bound_claim_at_several_tunings():
    ok = _out("s", {"a": {"pos_err_max": 1e-3}, "b": {"pos_err_max": 2e-3}})
    result = evaluate_claim(BOUND, {"s": ok})
    assert result.verdict == "confirmed" and [t.state for t in result.tunings] == ["holds", "not run"]
    assert "(bound 0.01 m: holds)" in result.tunings[0].text
    matched_bad = _out("s", {**ok.metrics, "b-matched": {"pos_err_max": 0.2}})
    result = evaluate_claim(BOUND, {"s": matched_bad})
    assert result.verdict == "depends on tuning"
    assert [s.run for s in result.tuning(MATCHED).sides] == ["s/a", "s/b-matched"]  # a keeps its thesis run
    assert (
        evaluate_claim(BOUND, {"s": _out("s", {"a": {"pos_err_max": 1e-3}, "b": {"pos_err_max": 0.2}})}).verdict
        == "refuted"
    )
    assert evaluate_claim(BOUND, {"s": _out("s", {"a": {"pos_err_max": 1e-3}, "b": {}})}).verdict == "not comparable"


def test_null_reads_as_infinity_where_the_claim_says_so():
    robust = Claim(
        id="r", text="a tolerates more", thesis="x", metric="A", better="higher", null_value=math.inf,
        tunings=(Tuning("thesis", (("m", "a"),), (("m", "b"),)),),
    )  # fmt: skip
    res = evaluate_claim(robust, {"m": _out("m", {"a": {"A": None}, "b": {"A": 1.7}})})
    assert res.verdict == "confirmed" and res.tunings[0].sides[0].value == math.inf


def test_runner_claims_take_the_place_of_the_builtin_claim_and_keep_its_other_tunings():
    documented = {
        "id": "ch6-variance",
        "claim": "I&I observer variance smaller",
        "metric": "vel_est_err_std",
        "tunings": [
            {
                "label": "thesis",
                "claimed": {"run": "ii", "value": 0.05},
                "versus": {"run": "luenberger", "value": 0.002},
            },
            {"label": "matched", "holds": False},
        ],
        "verdict": "depends on tuning",  # a runner's own verdict is not used when tunings were measured
    }
    results = evaluate_claims([_out("ch6-observers", {}, {"claims": [documented]})])
    ids = [r.id for r in results]
    assert ids.count("ch6-variance") == 1 and "ch6-mean" in ids
    own = results[ids.index("ch6-variance")]
    assert own.source == "ch6-observers" and own.verdict == "refuted"
    assert [t.label for t in own.tunings] == ["thesis", "matched", EACH_TUNED, EACH_TUNED_DOUBLED]  # built-in ones
    assert own.tunings[0].text == "ii: 0.05 m/s vs luenberger: 0.002 m/s (reversed)"
    assert own.detail.endswith("not run: each controller's own tuning")


def test_runner_claims_in_block_and_comparison_shapes():
    blocks = {
        "id": "ch6-observer-variance",
        "claim": "I&I smaller variance",
        "thesis_tuning": {"vel_est_err_std_ii": [0.05, 0.05, 0.05], "holds": False},
        "matched_tuning": {"vel_est_err_std_ii": [0.01, 0.01, 0.01], "holds": True},
    }
    comparisons = {
        "id": "ch7-l1-smoother",
        "claim": "L1 smoother",
        "metric": "tv_tau",
        "comparisons": [
            {"comparison": "thesis-style", "ii": "ii-adaptive", "l1": "l1-adaptive", "holds": True},
            {"comparison": "equal poles", "ii": "ii-adaptive", "l1": "l1-adaptive-matched", "holds": False},
        ],
    }
    runs = {"ii-adaptive": {"status": "ok"}, "l1-adaptive": {"status": "ok"}, "l1-adaptive-matched": {}}
    results = evaluate_claims(
        [_out("ch6-observers", {}, {"claims": [blocks]}), _out("ch7-adaptive", runs, {"claims": [comparisons]})]
    )
    by_id = {r.id: r for r in results}
    assert "ch6-variance" not in by_id and "ch7-smoothness" not in by_id
    ch6 = by_id["ch6-observer-variance"]
    assert [t.label for t in ch6.tunings] == ["thesis", "matched", EACH_TUNED, EACH_TUNED_DOUBLED]
    assert ch6.verdict == "depends on tuning"
    ch7 = by_id["ch7-l1-smoother"]
    assert [t.label for t in ch7.tunings] == ["thesis-style", "equal poles", EACH_TUNED, EACH_TUNED_DOUBLED]
    assert [t.holds for t in ch7.tunings] == [True, False, None, None]  # matched is covered
    assert ch7.detail == "holds at thesis-style, refuted at equal poles; not run: each controller's own tuning"


def test_every_chapter_5_to_7_claim_has_the_each_tuned_tuning():
    for claim in builtin_claims():
        labels = [t.label for t in claim.tunings] or ["thesis", *(t.label for t in claim.run_tunings)]
        if claim.id.startswith(("ch5", "ch6", "ch7")):
            assert labels[-2:] == [EACH_TUNED, EACH_TUNED_DOUBLED], claim.id
            for label, suffix in ((EACH_TUNED, "-tuned"), (EACH_TUNED_DOUBLED, "-tuned-2x")):
                refs = [r for t in claim.tunings if t.label == label for r in (*t.claimed, *t.versus)]
                refs += [r for t in claim.run_tunings if t.label == label for group in t.runs for r in group]
                assert refs and all(v.endswith(suffix) or s.endswith(suffix) for s, v in refs), claim.id
        else:
            assert EACH_TUNED not in labels and EACH_TUNED_DOUBLED not in labels, claim.id


def test_chapter5_matched_backstepping_has_the_ii_error_poles():
    """Small-angle backstepping error system (Z̄1, Z2): [[−Γ1, 1], [−1, −Γ2]]; I&I: poles −μ, −γ = −8, −20."""
    for name in ("ch5-nominal", "ch5-uncertain-below", "ch5-uncertain-above", "ch5-stability-map"):
        scn = load_scenario(name)
        bs = scn.validate("backstepping-matched", {})
        ii = scn.validate("ii", {})
        assert bs.inner.controller == "backstepping"
        for axis in range(3):
            g1, g2 = bs.inner.Gamma1[axis], bs.inner.Gamma2[axis]
            poles = np.sort(np.linalg.eigvals(np.array([[-g1, 1.0], [-1.0, -g2]])).real)
            np.testing.assert_allclose(poles, sorted([-ii.inner.mu[axis], -ii.inner.gamma[axis]]), rtol=1e-12)
        others = {k: v for k, v in bs.to_dict()["inner"].items() if k not in ("Gamma1", "Gamma2")}
        assert others == {k: v for k, v in scn.validate("backstepping", {}).to_dict()["inner"].items()
                          if k not in ("Gamma1", "Gamma2")}  # fmt: skip
