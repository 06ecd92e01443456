"""`iicontrol reproduce`: output layout, summaries, skipping unchanged runs, failures, CLI, claims table.

Every run here is a short version (``sim.duration`` well under a second) of a shipped
scenario; the full reproduction is never run by the tests.
"""

from __future__ import annotations

import csv
import json
import math
import shutil
from pathlib import Path

import pytest

import iicontrol.experiments.reproduce as reproduce_module
from iicontrol.cli import main
from iicontrol.errors import ConfigError, UnknownNameError
from iicontrol.experiments.reproduce import parse_chapters, reproduce, select_scenarios
from iicontrol.report.claim_types import Claim, Tuning
from iicontrol.report.claims import evaluate_claim, evaluate_claims, verdict_of
from iicontrol.report.collect import ScenarioOutput, read_scenario, variants_by_run

SHORT = {"sim.duration": 0.5}


def _csv_rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce") / "out"
    outcome = reproduce(out, scenarios=["ch5-nominal"], overrides=SHORT)
    return out, outcome


# --------------------------------------------------------------------------- layout and summaries
def test_writes_run_directories_summaries_and_report(reproduced):
    out, outcome = reproduced
    assert [r.state for r in outcome.runs] == ["ran"]
    scn = out / "ch5-nominal"
    for variant in ("ii", "backstepping"):
        for name in ("config.toml", "timeseries.parquet", "metrics.json"):
            assert (scn / variant / name).is_file()
    assert (scn / "summary.json").is_file() and (scn / "fingerprint.json").is_file()
    assert sorted(p.stem for p in (scn / "figures").glob("*.png")) == sorted(
        ["path_3d", "path_xy", "euler_angles", "control_inputs", "position_error", "rotor_forces"]
    )
    for name in ("summary.csv", "summary.md", "report.html", "provenance.json"):
        assert (out / name).is_file()
    assert not (out / "errors.txt").exists()
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no staging left behind


def test_the_runner_gets_the_reproduce_bar_as_its_progress_argument(tmp_path, monkeypatch):
    seen: list = []

    def fake_run_scenario(name, *, overrides, out, fmt, progress):
        seen.append(progress)
        with progress(name, 4) as bar:  # what a runner does with its progress factory
            task = bar.add_task(name, total=4)
            bar.update(task, description=f"{name} / ii")
            bar.advance(task, 4)
        raise RuntimeError("stop here")  # recorded as this scenario's error; the bar's use is what is tested

    monkeypatch.setattr(reproduce_module, "run_scenario", fake_run_scenario)
    outcome = reproduce(tmp_path / "out", scenarios=["ch5-nominal"], overrides=SHORT, progress=True, report=False)
    assert len(seen) == 1 and callable(seen[0])
    assert [r.error for r in outcome.runs] == ["RuntimeError: stop here"]
    assert reproduce(tmp_path / "quiet", scenarios=["ch5-nominal"], report=False).runs[0].error
    assert seen[1:] == [None]  # no bar: the runner shows nothing


def test_summary_csv_has_one_row_per_run_with_the_run_metrics(reproduced):
    out, _ = reproduced
    rows = _csv_rows(out / "summary.csv")
    assert [(r["scenario"], r["variant"], r["status"]) for r in rows] == [
        ("ch5-nominal", "ii", "ok"),
        ("ch5-nominal", "backstepping", "ok"),
    ]
    for row in rows:
        metrics = json.loads((out / "ch5-nominal" / row["variant"] / "metrics.json").read_text())
        assert float(row["pos_err_rms"]) == metrics["pos_err_rms"]
        assert float(row["tv_tau"]) == metrics["tv_tau"]
        assert float(row["wall_s"]) > 0 and row["cached"] == "false" and row["error"] == ""
    # a metric whose window the short run does not reach is absent, not zero (docs/model.md, Metrics)
    assert "pos_err_max_20_30" not in rows[0]


def test_summary_md_and_provenance(reproduced):
    out, _ = reproduced
    text = (out / "summary.md").read_text()
    assert "| ch5-nominal | ii | ok |" in text and "| ch5-nominal | backstepping | ok |" in text
    assert "## Thesis claims" in text and "## Wall time per scenario" in text
    prov = json.loads((out / "provenance.json").read_text())
    import iicontrol

    assert prov["package_version"] == iicontrol.__version__
    assert prov["cores"] >= 1 and prov["numba"] and prov["git_commit"]
    assert prov["reran"] == ["ch5-nominal"] and prov["failed"] == []


# --------------------------------------------------------------------------- skipping, force, changes
def test_rerun_with_unchanged_inputs_is_skipped(reproduced):
    out, first = reproduced
    series = out / "ch5-nominal" / "ii" / "timeseries.parquet"
    before = series.stat().st_mtime_ns
    again = reproduce(out, scenarios=["ch5-nominal"], overrides=SHORT, report=False)
    assert [r.state for r in again.runs] == ["cached"]
    assert series.stat().st_mtime_ns == before
    rows = _csv_rows(out / "summary.csv")
    assert {r["cached"] for r in rows} == {"true"}
    assert float(rows[0]["wall_s"]) == pytest.approx(first.runs[0].wall_s)


def test_changed_config_reruns(reproduced, tmp_path):
    out = tmp_path / "out"
    shutil.copytree(reproduced[0], out)
    changed = reproduce(out, scenarios=["ch5-nominal"], overrides={"sim.duration": 0.6}, report=False)
    assert [r.state for r in changed.runs] == ["ran"]
    assert json.loads((out / "ch5-nominal" / "ii" / "metrics.json").read_text())["t_end"] == pytest.approx(
        0.6
    )


def test_force_reruns_an_unchanged_scenario(reproduced, tmp_path, monkeypatch):
    out = tmp_path / "out"
    shutil.copytree(reproduced[0], out)
    calls: list[str] = []

    def fake_run(name, out_dir, overrides, fmt, progress=None):
        calls.append(name)
        return 0.25, None, None

    monkeypatch.setattr(reproduce_module, "_run_one", fake_run)
    assert [
        r.state for r in reproduce(out, scenarios=["ch5-nominal"], overrides=SHORT, report=False).runs
    ] == ["cached"]
    assert calls == []
    forced = reproduce(out, scenarios=["ch5-nominal"], overrides=SHORT, force=True, report=False)
    assert calls == ["ch5-nominal"] and [r.state for r in forced.runs] == ["ran"]
    assert json.loads((out / "ch5-nominal" / "fingerprint.json").read_text())["wall_s"] == 0.25


@pytest.mark.slow
def test_parallel_jobs_give_the_same_numbers(reproduced, tmp_path):
    out, _ = reproduced
    par = reproduce(
        tmp_path / "par",
        scenarios=["ch5-nominal", "ch5-robustness-bound"],
        overrides=SHORT,
        jobs=2,
        report=False,
    )
    assert [r.state for r in par.runs] == ["ran", "ran"], [r.error for r in par.runs]
    for variant in ("ii", "backstepping"):
        serial = json.loads((out / "ch5-nominal" / variant / "metrics.json").read_text())
        parallel = json.loads((tmp_path / "par" / "ch5-nominal" / variant / "metrics.json").read_text())
        assert parallel == serial  # same config + seed = same numbers, whatever the executor (random streams)


# --------------------------------------------------------------------------- failures and bad input
def test_a_scenario_that_cannot_run_is_recorded_and_the_cli_exits_1(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["reproduce", "--scenario", "ch5-nominal", "--out", str(out), "--set", "inner.mu=-1.0"])
    assert code == 1
    rows = _csv_rows(out / "summary.csv")
    assert len(rows) == 1 and rows[0]["status"] == "error" and "inner.mu" in rows[0]["error"]
    assert "ch5-nominal" in (out / "errors.txt").read_text()
    assert (out / "report.html").is_file()
    assert not (out / "ch5-nominal" / "fingerprint.json").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--chapters", "4"], "--chapters"),
        (["--chapters", "five"], "--chapters"),
        (["--jobs", "0"], "--jobs"),
        (["--scenario", "no-such-scenario"], "--scenario"),
        (["--format", "xlsx"], "--format"),
    ],
)
def test_cli_bad_arguments_exit_2(tmp_path, capsys, args, message):
    code = main(["reproduce", "--out", str(tmp_path / "out"), *args])
    assert code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out" / "summary.csv").exists()


def test_report_command_rebuilds_and_rejects_empty_dirs(reproduced, tmp_path, capsys):
    out, _ = reproduced
    target = tmp_path / "again.html"
    assert main(["report", str(out), "--output", str(target), "--static"]) == 0
    assert "scn-ch5-nominal" in target.read_text()
    (tmp_path / "empty").mkdir()
    assert main(["report", str(tmp_path / "empty")]) == 2
    assert "no scenario outputs" in capsys.readouterr().err
    assert main(["report", str(tmp_path / "missing")]) == 2


def test_api_rejects_bad_arguments(tmp_path):
    with pytest.raises(ConfigError, match="--jobs"):
        reproduce(tmp_path, jobs=0)
    with pytest.raises(ConfigError, match="chapter 9 has no scenarios"):
        reproduce(tmp_path, chapters="9")
    with pytest.raises(UnknownNameError, match="unknown scenario"):
        reproduce(tmp_path, scenarios=["nope"])


# --------------------------------------------------------------------------- selection
def test_chapter_selection():
    assert parse_chapters("5, 6,6") == [5, 6]
    assert parse_chapters(None) is None
    ch5 = select_scenarios([5])
    assert ("ch5-nominal", 5) in ch5 and all(c == 5 for _, c in ch5)
    assert all(name.startswith("ch8-") and c == 8 for name, c in select_scenarios([8]))
    assert [n for n, _ in select_scenarios(names=["ch5-offset", "ch5-nominal"])] == [
        "ch5-nominal",
        "ch5-offset",
    ]


# --------------------------------------------------------------------------- claims table
def _out(name: str, metrics: dict[str, dict], summary: dict | None = None) -> ScenarioOutput:
    return ScenarioOutput(name=name, path=Path(name), metrics=metrics, summary=summary or {})


@pytest.mark.parametrize(
    ("holds", "n", "verdict"),
    [
        ([True, True], 2, "confirmed"),
        ([False, False], 2, "refuted"),
        ([True, False], 2, "depends on tuning"),
        ([False, True], 2, "depends on tuning"),
        ([True, None], 2, "partial"),
        ([None, None], 2, "not run"),
        ([True], 1, "confirmed"),
        ([False], 1, "refuted"),
        (["tie", "tie"], 2, "no difference"),
        (["holds", "tie"], 2, "depends on tuning"),
        (["reversed", "tie"], 2, "depends on tuning"),
        (["tie", None], 2, "partial"),
    ],
)
def test_verdict_rules(holds, n, verdict):
    assert verdict_of(holds, n) == verdict


CHATTER = Claim(
    id="t",
    text="a chatters less than b",
    thesis="x",
    metric="tv_tau",
    tunings=(
        Tuning("thesis", (("s", "a"),), (("s", "b"),)),
        Tuning("matched", (("s", "a-matched"),), (("s", "b-matched"),)),
    ),
)


def test_ordering_claim_confirmed_refuted_and_matched_fallback():
    both = _out("s", {"a": {"tv_tau": 1.0}, "b": {"tv_tau": 2.0}, "a-matched": {"tv_tau": 1.5}})
    result = evaluate_claim(CHATTER, {"s": both})
    assert result.verdict == "confirmed"  # matched: a-matched (1.5) against b's thesis run (2.0)
    assert [s.run for s in result.tuning("matched").sides] == ["s/a-matched", "s/b"]
    reversed_ = _out("s", {"a": {"tv_tau": 3.0}, "b": {"tv_tau": 2.0}, "b-matched": {"tv_tau": 1.0}})
    assert evaluate_claim(CHATTER, {"s": reversed_}).verdict == "refuted"
    only_thesis = _out("s", {"a": {"tv_tau": 1.0}, "b": {"tv_tau": 2.0}})
    assert evaluate_claim(CHATTER, {"s": only_thesis}).verdict == "partial"
    assert evaluate_claim(CHATTER, {}).verdict == "not run"


def test_values_within_one_percent_tie():
    close = _out("s", {"a": {"tv_tau": 1.000}, "b": {"tv_tau": 1.005}, "a-matched": {"tv_tau": 0.996}})
    result = evaluate_claim(CHATTER, {"s": close})
    assert [t.outcome for t in result.tunings] == ["tie", "tie"] and result.verdict == "no difference"
    assert "equal within 1%" in result.tunings[0].text


def test_divergence_outranks_the_metric():
    # a diverged run loses whatever its metric; of two diverged runs the later one wins
    out = _out(
        "s",
        {
            "a": {"tv_tau": 9.0, "status": "ok"},
            "b": {"tv_tau": 0.1, "status": "diverged", "diverged_at": 3.0},
        },
    )
    assert evaluate_claim(CHATTER, {"s": out}).tunings[0].holds is True
    out = _out(
        "s",
        {"a": {"status": "diverged", "diverged_at": 2.0}, "b": {"status": "diverged", "diverged_at": 5.0}},
    )
    assert evaluate_claim(CHATTER, {"s": out}).tunings[0].holds is False


def test_bound_claim_and_null_as_infinity():
    bound = Claim(
        id="b",
        text="both accurate",
        thesis="x",
        metric="err",
        kind="bound",
        runs=((("s", "a"),), (("s", "b"),)),
        bound=0.01,
    )
    assert (
        evaluate_claim(bound, {"s": _out("s", {"a": {"err": 1e-3}, "b": {"err": 2e-3}})}).verdict
        == "confirmed"
    )
    assert (
        evaluate_claim(bound, {"s": _out("s", {"a": {"err": 1e-3}, "b": {"err": 0.2}})}).verdict == "refuted"
    )
    assert evaluate_claim(bound, {"s": _out("s", {"a": {"err": 1e-3}, "b": {}})}).verdict == "not comparable"
    robust = Claim(
        id="r",
        text="a tolerates more",
        thesis="x",
        metric="A",
        better="higher",
        null_value=math.inf,
        tunings=(Tuning("thesis", (("m", "a"),), (("m", "b"),)),),
    )
    res = evaluate_claim(robust, {"m": _out("m", {"a": {"A": None}, "b": {"A": 1.7}})})
    assert res.verdict == "confirmed" and res.tunings[0].sides[0].value == math.inf


def test_runner_claims_take_the_place_of_the_builtin_claim_they_name():
    documented = {  # the format of the claims module docstring, with a built-in claim's id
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
    }
    results = evaluate_claims([_out("ch6-observers", {}, {"claims": [documented]})])
    ids = [r.id for r in results]
    assert ids.count("ch6-variance") == 1 and "ch6-mean" in ids  # the other ch6 claim stays
    own = results[ids.index("ch6-variance")]
    assert own.source == "ch6-observers" and own.verdict == "refuted"  # reversed (0.05 > 0.002), fails
    assert own.tunings[0].sides[0].run == "ch6-observers/ii"


def test_runner_claims_in_block_and_comparison_shapes():
    blocks = {  # ch6 runner shape: <label>_tuning blocks with "holds"
        "id": "ch6-observer-variance",
        "claim": "I&I smaller variance",
        "thesis_tuning": {"vel_est_err_std_ii": [0.05, 0.05, 0.05], "holds": False},
        "matched_tuning": {"vel_est_err_std_ii": [0.01, 0.01, 0.01], "holds": True},
    }
    comparisons = {  # ch7 runner shape: a comparisons list naming the runs, with its own verdict
        "id": "ch7-l1-smoother",
        "claim": "L1 smoother",
        "comparisons": [
            {"comparison": "thesis-style", "ii": "ii-adaptive", "l1": "l1-adaptive", "holds": True},
            {"comparison": "equal poles", "ii": "ii-adaptive", "l1": "l1-adaptive-matched", "holds": False},
        ],
        "verdict": "depends on tuning",
    }
    runs = {"ii-adaptive": {"status": "ok"}, "l1-adaptive": {"status": "ok"}, "l1-adaptive-matched": {}}
    results = evaluate_claims(
        [
            _out("ch6-observers", {}, {"claims": [blocks]}),
            _out("ch7-adaptive", runs, {"claims": [comparisons]}),
        ]
    )
    by_id = {r.id: r for r in results}
    assert "ch6-variance" not in by_id and "ch7-smoothness" not in by_id  # replaced (replaced_by)
    ch6 = by_id["ch6-observer-variance"]
    assert [t.label for t in ch6.tunings] == ["thesis", "matched"] and ch6.verdict == "depends on tuning"
    ch7 = by_id["ch7-l1-smoother"]
    assert [t.holds for t in ch7.tunings] == [True, False]
    assert [s.run for s in ch7.tunings[1].sides] == [
        "ch7-adaptive/ii-adaptive",
        "ch7-adaptive/l1-adaptive-matched",
    ]


def test_column_oriented_variants_are_transposed(tmp_path):
    table = {"status": {"run 1": "ok", "run 2": "diverged"}, "b": {"run 1": 1.5, "run 2": None}}
    assert variants_by_run(table) == {
        "run 1": {"status": "ok", "b": 1.5},
        "run 2": {"status": "diverged", "b": None},
    }
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "summary.json").write_text(json.dumps({"variants": table}))
    assert read_scenario(tmp_path / "x").variants == ["run 1", "run 2"]
