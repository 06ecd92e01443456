"""Chapter 6-8 claims and the k / C_f sensitivity tables, on real short runs of the shipped scenarios.

Each scenario runs in memory over a short horizon and is written as a run directory (data only,
no figures); the report reads the directories back. The expected verdicts are derived here from
the runs' own ``metrics.json`` with the rules of ``iicontrol.report.claims`` (1 % ties, divergence
first); the sensitivity tables are checked against the closed forms of the quantities they list
(k scaling, d_y = c_d/k, hover speed sqrt(m g/(4 k))) and against a direct run of the same case.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from iicontrol.api import make_config, run_scenario
from iicontrol.io import write_json
from iicontrol.report.claims import evaluate_claims
from iicontrol.report.collect import collect_outputs
from iicontrol.report.sensitivity import cf_sensitivity, k_sensitivity

RUNS = {
    "ch6-observers": {"sim.duration": 6.0, "observers.tradeoff_lambda": [5.0]},  # statistics over t >= 5 s
    "ch7-adaptive": {"sim.duration": 1.0, "adaptive.l1_gamma_sweep": [1e3]},
    "ch8-ii-case1": {"sim.duration": 6.0},
    "ch8-l1-case1": {"sim.duration": 6.0},
    "ch8-l1-nominal": {"sim.duration": 6.0},
    "ch5-k-sensitivity": {"sim.duration": 0.3},
    "ch8-cf-readings": {"sim.duration": 6.0, "cf_readings.cases": ["ch8-l1-nominal", "ch8-ii-case1"]},
}


def _write(outcome, out: Path) -> None:
    for variant, result in outcome.results.items():
        result.save(out / outcome.name / variant)
    for table in outcome.tables.values():
        (out / outcome.name).mkdir(parents=True, exist_ok=True)
        table.to_parquet(out / outcome.name / "table.parquet", index=False)
    write_json(out / outcome.name / "summary.json", outcome.summary)


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("claims") / "out"
    for name, overrides in RUNS.items():
        _write(run_scenario(name, overrides=overrides), root)
    return root


@pytest.fixture(scope="module")
def claims(out):
    return {c.id: c for c in evaluate_claims(collect_outputs(out))}


def _metrics(out: Path, scenario: str, variant: str) -> dict:
    return json.loads((out / scenario / variant / "metrics.json").read_text())


def _state(a: float, b: float, better: str = "lower") -> str:
    """Ordering outcome of claimed ``a`` against ``b`` (1 % tie)."""
    if abs(a - b) <= 0.01 * max(abs(a), abs(b)):
        return "tie"
    return "holds" if (a < b) == (better == "lower") else "fails"


def _verdict(states: list[str]) -> str:
    measured = [s for s in states if s in ("holds", "fails", "tie")]
    for state, verdict in (("holds", "confirmed"), ("fails", "refuted"), ("tie", "no difference")):
        if measured and all(s == state for s in measured):
            return verdict
    return "depends on tuning" if measured else "not run"


@pytest.mark.parametrize("case", [1])
@pytest.mark.parametrize(("key", "metric"), [("energy", "effort_F_pad"), ("magnitude", "F_pad_max")])
def test_chapter8_orderings_follow_the_runs(out, claims, key, metric, case):
    ii, l1 = _metrics(out, f"ch8-ii-case{case}", "ii-adaptive"), _metrics(out, f"ch8-l1-case{case}", "l1-adaptive")
    matched = _metrics(out, f"ch8-ii-case{case}", "matched")
    assert ii["status"] == l1["status"] == matched["status"] == "ok"
    states = [_state(ii[metric], l1[metric]), _state(matched[metric], l1[metric])]  # L1 keeps its thesis run
    claim = claims[f"ch8-{key}-case{case}"]
    assert [t.state for t in claim.tunings] == states
    assert claim.verdict == _verdict(states)
    unit = {"effort_F_pad": "N^2 m", "F_pad_max": "N"}[metric]
    assert f"ch8-ii-case{case}/ii-adaptive: {ii[metric]:.4g} {unit}" in claim.tunings[0].text


def test_chapter8_window_metric_is_not_comparable_before_the_window(claims):
    claim = claims["ch8-tracking-case1"]  # 6 m of drilling never reach s in [150, 200] m
    assert claim.verdict == "not comparable" and {t.state for t in claim.tunings} == {"not comparable"}
    assert claims["ch8-tracking-case2"].verdict == "not run"  # case 2 was not run


def test_chapter8_l1_condition_bound(out, claims):
    value = _metrics(out, "ch8-l1-nominal", "l1-adaptive")["l1_condition"]
    claim = claims["ch8-l1-condition"]
    assert claim.verdict == ("confirmed" if value < 1.0 else "refuted")
    assert claim.tunings[0].text == f"ch8-l1-nominal/l1-adaptive: {value:.4g} (bound 1: holds)"


def test_chapter6_variance_and_mean_follow_the_runs(out, claims):
    ii, lu = _metrics(out, "ch6-observers", "ii-observer"), _metrics(out, "ch6-observers", "luenberger")
    summary = json.loads((out / "ch6-observers" / "summary.json").read_text())
    matched = next(c for c in summary["claims"] if c["id"] == "ch6-observer-variance")["matched_tuning"]
    mean_std = lambda m: sum(m["vel_est_err_std"]) / 3  # noqa: E731 - the claim's metric: mean over the axes
    states = [_state(mean_std(ii), mean_std(lu)), _state(matched["claimed"]["value"], matched["versus"]["value"])]
    variance = claims["ch6-observer-variance"]
    assert [t.state for t in variance.tunings] == [*states, "not run", "not run"]  # + each tuned and its check
    assert variance.verdict == _verdict(states) and variance.source == "ch6-observers"
    assert f"{mean_std(ii):.4g} m/s" in variance.tunings[0].text
    worst = max(abs(v) for v in ii["vel_est_err_mean"])
    mean = claims["ch6-mean"]
    assert mean.tunings[0].state == ("holds" if worst < 0.01 else "fails")
    assert mean.verdict == ("confirmed" if worst < 0.01 else "refuted")


def test_chapter7_smoothness_and_tracking_follow_the_runs(out, claims):
    names = ("ii-adaptive", "l1-adaptive", "l1-adaptive-matched", "ii-adaptive-offset", "l1-adaptive-offset")
    tv = {v: _metrics(out, "ch7-adaptive", v)["tv_tau"] for v in names}
    summary = json.loads((out / "ch7-adaptive" / "summary.json").read_text())
    sweep = summary["claims"][0]["sensitivity_Gamma"]
    states = [
        _state(tv["l1-adaptive"], tv["ii-adaptive"]),
        _state(tv["l1-adaptive-matched"], tv["ii-adaptive"]),
        _state(tv["l1-adaptive-offset"], tv["ii-adaptive-offset"]),
        *(_state(r["tv_tau"], tv["ii-adaptive"]) for r in sweep if r["Gamma"] != 1e4),
    ]
    smooth = claims["ch7-l1-smoother"]
    assert [t.state for t in smooth.tunings][: len(states)] == states
    assert [(t.label, t.state) for t in smooth.tunings[-2:]] == [("each tuned", "not run"),
                                                                 ("each tuned, doubled budget", "not run")]
    assert smooth.verdict == _verdict(states)
    tracking = claims["ch7-tracking"]  # pos_err_max_20_30 needs runs of at least 30 s
    assert tracking.verdict == "not comparable"
    assert [t.label for t in tracking.tunings] == ["thesis", "matched", "each tuned", "each tuned, doubled budget"]


def _column(table, name: str) -> list[str]:
    index = next(i for i, c in enumerate(table.columns) if c == name or c.startswith(f"{name} ["))
    return [row[index] for row in table.rows]


def test_k_sensitivity_table(out):
    (table,) = k_sensitivity(collect_outputs(out))
    plant = make_config("ch5-k-sensitivity", "ii").plant
    k0, m, g, c_d = 3.13e-5, plant.m, plant.g, plant.c_d
    assert len(table.rows) == 2 * (3 * 2 - 1)  # variants x (factors x assumptions, the 1 k mismatch dropped)
    assert "k [N s^2/rad^2]" in table.columns and "hover_rotor_speed [rad/s]" in table.columns
    for factor, k, d_y, hover in zip(*(_column(table, c) for c in ("k_factor", "k", "d_y", "hover_rotor_speed")),
                                     strict=True):  # fmt: skip
        expected_k = k0 * float(factor)
        assert float(k) == pytest.approx(expected_k, rel=1e-3)
        assert float(d_y) == pytest.approx(c_d / expected_k, rel=1e-3)
        assert float(hover) == pytest.approx(math.sqrt(m * g / (4.0 * expected_k)), rel=1e-3)
    assert sorted(set(_column(table, "assumption"))) == ["baseline", "consistent", "mismatched"]


def test_cf_sensitivity_table_and_its_fallback(out, tmp_path):
    (table,) = cf_sensitivity(collect_outputs(out))
    assert table.source == "ch8-cf-readings" and "effort_F_pad [N^2 m]" in table.columns
    rows = {(r[0], r[1], r[2]): r for r in table.rows}
    assert {k[2] for k in rows} == {"regularized", "literal"}
    assert {(k[0], k[1]) for k in rows} == {("ch8-l1-nominal", "l1-adaptive"), ("ch8-ii-case1", "ii-adaptive"),
                                            ("ch8-ii-case1", "matched")}  # fmt: skip
    effort = table.columns.index("effort_F_pad [N^2 m]")
    direct = run_scenario("ch8-l1-nominal", overrides={"sim.duration": 6.0, "plant.cf_formula": "literal"})
    value = direct.results["l1-adaptive"].metrics["effort_F_pad"]
    assert float(rows[("ch8-l1-nominal", "l1-adaptive", "literal")][effort]) == pytest.approx(value, rel=1e-3)
    only_cases = [o for o in collect_outputs(out) if o.name != "ch8-cf-readings"]
    (fallback,) = cf_sensitivity(only_cases)  # no C_f scenario: the chapter 8 runs grouped by their reading
    assert fallback.title == "C_f reading of the chapter 8 runs"
    assert {r[2] for r in fallback.rows} == {"regularized"} and "Only reading regularized was run" in fallback.note
