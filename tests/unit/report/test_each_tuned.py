"""The each-tuned tuning in the report: the doubled-budget check and the statement of the rule."""

from __future__ import annotations

from pathlib import Path

from iicontrol.report.claim_types import EACH_TUNED, EACH_TUNED_DOUBLED
from iicontrol.report.claims import evaluate_claims
from iicontrol.report.collect import ScenarioOutput
from iicontrol.report.each_tuned import doubled_outputs, tuning_section


def _out(name: str, metrics: dict[str, dict]) -> ScenarioOutput:
    return ScenarioOutput(name=name, path=Path(name), meta={"plant": "quadrotor"}, metrics=metrics)


def _tuning(ii_2x: float, bs_2x: float) -> dict:
    """A ``tuning.json`` with one chapter 5 study per controller and the doubled robustness records."""
    return {
        "statement": "each controller tuned with scipy differential evolution, 48 candidates",
        "budget": 48, "doubled_budget": 96,
        "studies": [
            {"scenario": "ch5-nominal", "variant": "ii", "objective": "pos_err_rms", "horizon": 5.0,
             "params": [{"key": "inner.mu", "low": 0.8, "high": 80.0, "log": True, "thesis": 8.0}],
             "tuned": {"inner.mu": 23.5}, "tuned_doubled": {"inner.mu": 31.25},
             "training_objective": {"thesis": 0.03, "tuned": 0.02, "tuned_doubled": 0.019},
             "heldout_seed": 10000, "metrics_thesis": {"status": "ok", "tv_tau": 5.0},
             "metrics": {"status": "ok", "tv_tau": 1.0}, "metrics_doubled": {"status": "ok", "tv_tau": ii_2x}},
            {"scenario": "ch5-nominal", "variant": "backstepping", "error": "no feasible candidate"},
            {"scenario": "ch6-observers", "variant": "luenberger", "objective": "vel_est_err_std",
             "metrics_doubled": "not a mapping"},
        ],
        "robustness": {"doubled": {
            "ch5-uncertain-above": {"A_star": 1.5, "metrics": {"ii": {"status": "ok"},
                                                               "backstepping": {"status": "diverged",
                                                                                "diverged_at": 4.0}}},
            "ch5-stability-map": {"ii": {"stable": 200, "smallest_unstable_A_at_m1": None},
                                  "backstepping": {"stable": 100, "smallest_unstable_A_at_m1": 2.0}},
        }},
    }  # fmt: skip


def test_doubled_outputs_carry_the_doubled_budget_metrics_under_the_check_names():
    outputs = {o.name: o for o in doubled_outputs(Path("out"), _tuning(2.0, 3.0))}
    assert set(outputs) == {"ch5-nominal-tuned-2x", "ch5-uncertain-above-tuned-2x", "ch5-stability-map-tuned-2x"}
    assert outputs["ch5-nominal-tuned-2x"].metrics == {"ii": {"status": "ok", "tv_tau": 2.0}}
    assert outputs["ch5-stability-map-tuned-2x"].metrics["backstepping"]["stable"] == 100
    assert outputs["ch5-uncertain-above-tuned-2x"].metrics["backstepping"]["status"] == "diverged"
    assert doubled_outputs(Path("out"), {}) == [] and doubled_outputs(Path("out"), {"studies": "x"}) == []


def _chattering(ii_2x: float, bs_2x: float):
    outputs = [
        _out("ch5-nominal", {"ii": {"status": "ok", "tv_tau": 2.0}, "backstepping": {"status": "ok", "tv_tau": 4.0}}),
        _out("ch5-nominal-tuned", {"ii": {"status": "ok", "tv_tau": 1.0},
                                   "backstepping": {"status": "ok", "tv_tau": 3.0}}),  # fmt: skip
    ]
    tuning = _tuning(ii_2x, bs_2x)
    tuning["studies"][1] = {"scenario": "ch5-nominal", "variant": "backstepping",
                            "metrics_doubled": {"status": "ok", "tv_tau": bs_2x}}  # fmt: skip
    claims = evaluate_claims(outputs, checks=doubled_outputs(Path("out"), tuning))
    return next(c for c in claims if c.id == "ch5-chattering"), claims


def test_an_each_tuned_result_that_survives_the_doubled_budget_says_so():
    claim, _ = _chattering(0.9, 3.5)  # ii still below backstepping at twice the budget
    check = claim.tuning(EACH_TUNED_DOUBLED)
    assert check is not None and check.state == "holds"
    assert [s.run for s in check.sides] == ["ch5-nominal-tuned-2x/ii", "ch5-nominal-tuned-2x/backstepping"]
    assert claim.verdict == "confirmed" and claim.budget_check == "survives a doubled budget (holds again)"
    assert "twice the budget" not in claim.detail  # the check is not a tuning of the verdict


def test_an_each_tuned_result_that_flips_at_the_doubled_budget_leaves_the_verdict_and_says_what_it_would_be():
    claim, _ = _chattering(5.0, 3.5)  # reversed at twice the budget
    assert claim.tuning(EACH_TUNED).state == "holds" and claim.tuning(EACH_TUNED_DOUBLED).state == "fails"
    assert claim.verdict == "confirmed"  # thesis and each tuned hold; the check never enters the verdict
    assert claim.budget_check == (
        "does not survive a doubled budget (holds, then refuted; the verdict would read depends on tuning)"
    )


def test_claims_without_an_each_tuned_measurement_have_no_budget_check():
    _, claims = _chattering(0.9, 3.5)
    region = next(c for c in claims if c.id == "ch5-robustness-region")
    assert region.tuning(EACH_TUNED).state == "not run" and region.budget_check == ""
    accuracy = next(c for c in claims if c.id == "ch5-nominal-accuracy")  # each tuned measured, metric missing
    assert accuracy.budget_check == ""


def test_the_stability_region_claim_reads_the_stable_point_counts_at_tuned_and_doubled_gains():
    tuned = _out("ch5-stability-map-tuned", {"ii": {"status": "ok", "stable": 180},
                                             "backstepping": {"status": "ok", "stable": 150}})  # fmt: skip
    thesis = _out("ch5-stability-map", {"ii": {"status": "ok", "stable": 120},
                                        "backstepping": {"status": "ok", "stable": 90}})  # fmt: skip
    claims = evaluate_claims([thesis, tuned], checks=doubled_outputs(Path("out"), _tuning(1.0, 1.0)))
    region = next(c for c in claims if c.id == "ch5-robustness-region")
    assert region.tuning(EACH_TUNED).text == "ii: 180 > backstepping: 150 (holds)"
    assert region.tuning(EACH_TUNED_DOUBLED).text == "ii: 200 > backstepping: 100 (holds)"
    assert region.verdict == "confirmed" and region.budget_check.startswith("survives")
    above = next(c for c in claims if c.id == "ch5-uncertain-above")
    assert above.tuning(EACH_TUNED_DOUBLED).state == "holds"  # ii ok, backstepping diverged
    assert above.tuning(EACH_TUNED).state == "not run" and above.budget_check == ""


def test_the_tuning_section_states_the_rule_and_every_tuned_gain():
    text = tuning_section(_tuning(1.0, 1.0))
    assert "Each controller tuned with scipy differential evolution, 48 candidates." in text
    assert "inner.mu: 8 → 23.5 (twice the budget: 31.25)" in text
    assert "ch5-nominal/backstepping" in text and "not tuned: no feasible candidate" in text
    assert "held-out seed 10000, full length" in text
    assert tuning_section({}) == ""
