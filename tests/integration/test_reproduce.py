"""`iicontrol reproduce`: output layout, summaries, skipping unchanged runs, failures, CLI (claims: tests/unit/report).

Every run here is a short version (``sim.duration`` well under a second) of a shipped
scenario; the full reproduction is never run by the tests.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
from pathlib import Path

import pytest

import iicontrol.experiments.reproduce as reproduce_module
from iicontrol.cli import main
from iicontrol.errors import ConfigError, UnknownNameError
from iicontrol.experiments.reproduce import parse_chapters, reproduce, select_scenarios
from iicontrol.report.collect import read_scenario, variants_by_run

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
    assert (scn / "flight.gif").read_bytes()[:6] == b"GIF89a"  # the flight animation (0.5 s at 3x: 2 frames)
    assert sorted(p.stem for p in (scn / "figures").glob("*.png")) == sorted(
        ["path_3d", "path_xy", "euler_angles", "control_inputs", "position_error", "rotor_forces"]
    )
    for name in ("summary.csv", "summary.md", "report.html", "provenance.json"):
        assert (out / name).is_file()
    assert 'src="ch5-nominal/flight.gif"' in (out / "report.html").read_text(encoding="utf-8")  # the animation
    assert not (out / "errors.txt").exists()
    assert [p.name for p in out.iterdir() if p.name.startswith(".")] == [".iicontrol-run.json"]  # no staging left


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
        ("ch5-nominal", "backstepping-matched", "ok"),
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


@pytest.mark.slow
def test_parallel_jobs_compile_the_kernels_when_the_cache_is_empty(tmp_path):
    """A fresh machine: the worker processes compile the kernels themselves (numba rereads its settings then)."""
    import subprocess
    import sys

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "empty-kernel-cache")}
    args = ["reproduce", "--scenario", "ch5-robustness-bound", "--scenario", "ch6-observers", "--jobs", "2",
            "--set", "sim.duration=0.5", "--no-report", "--out", str(tmp_path / "out")]  # fmt: skip
    done = subprocess.run([sys.executable, "-m", "iicontrol.cli", *args], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert not (tmp_path / "out" / "errors.txt").exists()
    assert {r["status"] for r in _csv_rows(tmp_path / "out" / "summary.csv")} == {"ok"}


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


# --------------------------------------------------------------------------- reading run directories
def test_column_oriented_variants_are_transposed(tmp_path):
    table = {"status": {"run 1": "ok", "run 2": "diverged"}, "b": {"run 1": 1.5, "run 2": None}}
    assert variants_by_run(table) == {
        "run 1": {"status": "ok", "b": 1.5},
        "run 2": {"status": "diverged", "b": None},
    }
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "summary.json").write_text(json.dumps({"variants": table}))
    assert read_scenario(tmp_path / "x").variants == ["run 1", "run 2"]
