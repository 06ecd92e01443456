"""Run directories as one unit (docs/run-directories.md): user files kept, runs never mixed, folders not
iicontrol's never touched, unusable ``--out`` refused before simulating, disk errors one line, what
``reproduce`` and sweep resume reuse checked first.

Figures are replaced by a stub that records which variants each comparison set was drawn from.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
from pathlib import Path

import pandas as pd
import pytest

import iicontrol.analysis.sweep.plan as sweep_plan
import iicontrol.experiments.reproduce as reproduce_module
from iicontrol import rundir
from iicontrol.analysis.sweep import run_sweep
from iicontrol.analysis.sweep.plan import MAX_RUNS, plan_sweep
from iicontrol.cli import main
from iicontrol.errors import ConfigError
from iicontrol.experiments.reproduce import reproduce

TINY = ["--set", "sim.duration=0.2"]
II = ["run", "ch5-nominal", "--variant", "ii", *TINY]
BS = ["run", "ch5-nominal", "--variant", "backstepping", *TINY]


@pytest.fixture
def drawn(monkeypatch) -> list[list[str]]:
    """Stub the figures; return the variant lists the comparison figures were drawn from."""
    import iicontrol.experiments.common as common
    import iicontrol.plots.runs as runs

    calls: list[list[str]] = []

    def stub(results, figures_dir, *_args):
        Path(figures_dir).mkdir(parents=True, exist_ok=True)
        (Path(figures_dir) / "figure.txt").write_text("figure\n")
        return []

    def comparison(_scn, results, figures_dir, _title):
        calls.append(list(results))
        return stub(results, figures_dir)

    monkeypatch.setattr(runs, "draw_run_figures", stub)
    monkeypatch.setattr(common, "draw_comparison", comparison)
    return calls


def tree(root: Path) -> dict[str, bytes | None]:
    return {p.relative_to(root).as_posix(): (None if p.is_dir() else p.read_bytes()) for p in sorted(root.rglob("*"))}


def one_error_line(capsys) -> str:
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    return lines[0]


@pytest.fixture
def ii_run(tmp_path, drawn) -> Path:
    """An ``ii`` run with the user's ``figures/fig1.pdf`` and ``ii/notes.md`` in it."""
    out = tmp_path / "out"
    assert main([*II, "--out", str(out)]) == 0
    (out / "figures" / "fig1.pdf").write_bytes(b"%PDF the user's figure")
    (out / "ii" / "notes.md").write_text("the user's notes")
    return out


# --------------------------------------------------------------------------- user files and merging
def test_rerun_and_added_variant_keep_the_user_files_and_rebuild_the_summary(ii_run, drawn, capsys):
    out = ii_run
    assert main([*II, "--out", str(out)]) == 0
    assert main([*BS, "--out", str(out)]) == 0
    assert (out / "figures" / "fig1.pdf").read_bytes() == b"%PDF the user's figure"
    assert (out / "ii" / "notes.md").read_text() == "the user's notes"
    assert set(json.loads((out / "summary.json").read_text())["variants"]) == {"ii", "backstepping"}
    assert drawn[-1] == ["ii", "backstepping"]  # comparison figures drawn from every variant in the directory
    marker = rundir.read_marker(out)
    assert rundir.verify_files(out, marker) is None
    assert "figures/fig1.pdf" not in marker["files"] and "ii/notes.md" not in marker["files"]
    assert main([*BS, "--force", "--out", str(out)]) == 0  # --force: the whole directory, user files still kept
    assert not (out / "ii" / "metrics.json").exists() and (out / "ii" / "notes.md").is_file()
    assert (out / "figures" / "fig1.pdf").is_file()
    assert set(json.loads((out / "summary.json").read_text())["variants"]) == {"backstepping"}


def test_a_variant_with_another_configuration_is_refused_naming_the_key(ii_run, capsys):
    before = tree(ii_run)
    argv = ["run", "ch5-nominal", "--variant", "backstepping", "--set", "sim.duration=0.3", "--out", str(ii_run)]
    assert main(argv) == 2
    line = one_error_line(capsys)
    assert "holds variant 'ii' run with sim.duration = 0.2, this run has sim.duration = 0.3" in line
    assert "--force" in line and "--out" in line
    assert tree(ii_run) == before


def test_result_save_keeps_the_user_files(tmp_path):
    from iicontrol.api import make_config, simulate

    [result] = simulate([make_config(**{"sim.duration": 0.2})], ["ii"])
    folder = tmp_path / "ii"
    result.save(folder)
    (folder / "notes.md").write_text("keep")
    result.save(folder)
    assert (folder / "notes.md").read_text() == "keep" and (folder / "metrics.json").is_file()


def test_a_plain_file_where_the_variant_folder_goes_is_refused(ii_run, capsys):
    (ii_run / "backstepping").write_text("the user's file")
    before = tree(ii_run)
    assert main([*BS, "--out", str(ii_run)]) == 2
    assert "backstepping was not written by iicontrol" in one_error_line(capsys)
    assert tree(ii_run) == before


def test_another_scenarios_run_needs_force(ii_run, capsys):
    argv = ["run", "ch5-offset", "--variant", "ii", *TINY, "--out", str(ii_run)]
    assert main(argv) == 2
    assert "holds a run of scenario 'ch5-nominal', not 'ch5-offset'" in one_error_line(capsys)
    assert main([*argv, "--force"]) == 0
    assert json.loads((ii_run / "summary.json").read_text())["scenario"] == "ch5-offset"
    assert (ii_run / "ii" / "notes.md").is_file()


# --------------------------------------------------------------------------- folders that are not iicontrol's
def test_a_folder_iicontrol_did_not_write_is_never_touched(tmp_path, drawn, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "data.csv").write_text("1,2\n")
    assert main([*II, "--out", str(out)]) == 2
    assert "was not written by iicontrol" in one_error_line(capsys)
    assert tree(out) == {"data.csv": b"1,2\n"}


def test_an_earlier_versions_run_is_accepted_as_iicontrols(ii_run, drawn):
    (ii_run / rundir.MARKER).unlink()  # as an earlier version wrote it: no marker
    assert rundir.inspect(ii_run).kind == "run"
    assert main([*BS, "--out", str(ii_run)]) == 0
    assert (ii_run / "ii" / "notes.md").read_text() == "the user's notes"
    assert (ii_run / "figures" / "fig1.pdf").is_file()
    assert rundir.read_marker(ii_run)["kind"] == "run"


def test_stale_temporaries_of_dead_processes_are_removed(ii_run, drawn):
    dead = _dead_pid()
    stale = ii_run.parent / f".out.tmp-{dead}-abcdefgh"
    (stale / "ii").mkdir(parents=True)
    (stale / "ii" / "timeseries.parquet").write_bytes(b"x" * 1000)
    live = ii_run.parent / f".out.tmp-{os.getppid()}-abcdefgh"
    live.mkdir()
    legacy = ii_run.parent / ".out.tmp-k2j4h5g6"  # an earlier version's (no process id), untouched for an hour
    legacy.mkdir()
    os.utime(legacy, (0, 0))
    assert main([*II, "--out", str(ii_run)]) == 0
    assert not stale.exists() and not legacy.exists() and live.exists()


# --------------------------------------------------------------------------- unusable --out, disk errors
@pytest.mark.parametrize(
    ("out", "message"),
    [
        ("/proc/iicontrol-out", "is under /proc, a special file system"),
        ("/sys/kernel/iicontrol", "is under /sys, a special file system"),
        ("TMP/" + "n" * 240, "bytes long; at most 215 allowed"),
    ],
)
def test_an_unusable_out_is_refused_before_simulating(tmp_path, monkeypatch, capsys, out, message):
    import iicontrol.experiments.common as common

    def never(*_args, **_kwargs):
        raise AssertionError("simulated although --out cannot be written")

    monkeypatch.setattr(common, "simulate_configs", never)
    out = out.replace("TMP", str(tmp_path))
    assert main([*II, "--out", out]) == 2
    assert message in one_error_line(capsys)
    assert list(tmp_path.iterdir()) == []


def test_out_of_disk_space_is_one_line_and_keeps_the_old_run(ii_run, monkeypatch, capsys):
    before = tree(ii_run)
    real_replace = os.replace

    def full(src, dst, *args, **kwargs):
        if str(ii_run.parent) in str(dst) and "summary.json" in str(dst):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(dst))
        return real_replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", full)
    assert main([*BS, "--out", str(ii_run)]) == 2
    assert one_error_line(capsys).startswith(f"error: --out: cannot write {ii_run}: No space left on device")
    assert tree(ii_run) == before
    assert sorted(p.name for p in ii_run.parent.iterdir()) == ["out"]


# --------------------------------------------------------------------------- reproduce reuses only what checks out
@pytest.fixture
def reproduced(tmp_path, drawn) -> Path:
    out = tmp_path / "repro"
    outcome = reproduce(out, scenarios=["ch5-nominal"], overrides={"sim.duration": 0.2}, report=False)
    assert [r.state for r in outcome.runs] == ["ran"]
    return out


def _again(out: Path) -> str:
    outcome = reproduce(out, scenarios=["ch5-nominal"], overrides={"sim.duration": 0.2}, report=False)
    return outcome.runs[0].state


def test_reproduce_reuses_intact_outputs(reproduced):
    assert _again(reproduced) == "cached"


@pytest.mark.parametrize("damage", ["truncated parquet", "corrupt metrics", "missing file"])
def test_reproduce_reruns_damaged_outputs(reproduced, damage):
    variant = reproduced / "ch5-nominal" / "ii"
    if damage == "truncated parquet":
        data = (variant / "timeseries.parquet").read_bytes()
        (variant / "timeseries.parquet").write_bytes(data[: len(data) // 2])
    elif damage == "corrupt metrics":
        (variant / "metrics.json").write_text('{"status": "ok", ')
    else:
        (variant / "metrics.json").unlink()
    assert _again(reproduced) == "ran"
    assert json.loads((variant / "metrics.json").read_text())["status"] == "ok"
    assert _again(reproduced) == "cached"


def test_reproduce_reruns_outputs_of_another_package_version(reproduced, monkeypatch):
    monkeypatch.setattr(reproduce_module, "package_version", lambda: "99.0")
    assert _again(reproduced) == "ran"


def test_reproduce_refuses_a_folder_it_did_not_write(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("\\documentclass{book}")
    assert main(["reproduce", "--scenario", "ch5-nominal", "--out", str(out)]) == 2
    assert "was not written by iicontrol" in one_error_line(capsys)


# --------------------------------------------------------------------------- sweep resume checks its chunks
SWEEP = {"grid": ["inner.mu=6,8,10"], "variants": ["ii"], "overrides": {"sim.duration": 0.2}, "chunk_size": 1}


@pytest.fixture
def swept(tmp_path) -> tuple[Path, pd.DataFrame]:
    out = tmp_path / "sweep"
    return out, run_sweep("ch5-nominal", out=out, **SWEEP).table


@pytest.mark.parametrize("damage", ["stale chunk", "truncated chunk"])
def test_sweep_resume_recomputes_bad_chunks(swept, damage):
    out, table = swept
    chunk = out / "chunks" / "chunk-00001.parquet"
    if damage == "stale chunk":
        shutil.copyfile(out / "chunks" / "chunk-00000.parquet", chunk)  # duplicate run ids, one row short
    else:
        chunk.write_bytes(chunk.read_bytes()[:100])
    again = run_sweep("ch5-nominal", out=out, **SWEEP)
    assert again.chunks_run == [1] and again.chunks_skipped == [0, 2]
    pd.testing.assert_frame_equal(again.table, table, check_exact=True)


def test_the_package_version_is_part_of_the_sweep_fingerprint(swept, monkeypatch):
    out, _ = swept
    monkeypatch.setattr(sweep_plan, "__version__", "99.0")
    with pytest.raises(ConfigError, match=r"holds a different sweep"):
        run_sweep("ch5-nominal", out=out, **SWEEP)


def test_sweep_force_starts_over_and_keeps_the_users_files(swept):
    out, _ = swept
    (out / "notes.md").write_text("the user's notes")
    other = {**SWEEP, "grid": ["inner.mu=7"]}
    with pytest.raises(ConfigError, match=r"holds a different sweep .* --force replaces it"):
        run_sweep("ch5-nominal", out=out, **other)
    table = run_sweep("ch5-nominal", out=out, force=True, **other).table
    assert table["inner.mu"].tolist() == [7]
    assert sorted(p.name for p in (out / "chunks").iterdir()) == ["chunk-00000.parquet"]
    assert (out / "notes.md").read_text() == "the user's notes"


def test_out_of_disk_space_in_a_sweep_is_one_line(tmp_path, monkeypatch, capsys):
    out = tmp_path / "sweep"
    real_replace = os.replace

    def full(src, dst, *args, **kwargs):
        if "chunk-00001" in str(dst):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(dst))
        return real_replace(src, dst, *args, **kwargs)

    monkeypatch.setattr(os, "replace", full)
    argv = ["sweep", "ch5-nominal", "--variant", "ii", "--grid", "inner.mu=6,8", *TINY, "--chunk-size", "1"]
    assert main([*argv, "--out", str(out)]) == 2
    assert one_error_line(capsys).startswith(f"error: --out: cannot write {out}: No space left on device")
    assert sorted(p.name for p in (out / "chunks").iterdir()) == ["chunk-00000.parquet"]  # the finished chunk kept


def test_a_sweep_grid_is_sized_before_anything_is_allocated():
    with pytest.raises(ConfigError, match=rf"the sweep has 1000000000 runs .* at most {MAX_RUNS} allowed"):
        plan_sweep("ch5-nominal", ["inner.mu=1:2:1000", "inner.gamma=1:2:1000", "plant.m=0.4:0.6:1000"],
                   variants=["ii"])  # fmt: skip


def test_a_sweep_into_a_folder_it_did_not_write_is_refused(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "data.csv").write_text("1")
    with pytest.raises(ConfigError, match="was not written by iicontrol"):
        run_sweep("ch5-nominal", out=out, **SWEEP)


def _dead_pid() -> int:
    pid = 4_000_000
    while rundir.pid_alive(pid):
        pid += 1
    return pid
