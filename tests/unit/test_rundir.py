"""The run-directory life cycle's pieces (iicontrol.rundir, docs/run-directories.md), without simulating."""

from __future__ import annotations

import json
import os
import threading
import time
from pathlib import Path

import pytest

from iicontrol import rundir
from iicontrol.errors import ConfigError, OutputError
from iicontrol.io import staged_output


def _legacy_run(folder: Path, variants=("ii",)) -> Path:
    """A run directory as an earlier version wrote it (no marker)."""
    for v in variants:
        (folder / v / "figures").mkdir(parents=True)
        (folder / v / "config.toml").write_text("[sim]\nduration = 1.0\n")
        (folder / v / "metrics.json").write_text('{"status": "ok"}')
        (folder / v / "timeseries.parquet").write_bytes(b"PAR1")
        (folder / v / "figures" / "path_3d.png").write_bytes(b"png")
    (folder / "figures").mkdir(exist_ok=True)
    (folder / "figures" / "path_xy.svg").write_text("<svg/>")
    (folder / "summary.json").write_text(json.dumps({"scenario": "ch5-nominal", "variants": {v: {} for v in variants}}))
    return folder


def test_check_output_path_accepts_new_and_existing_folders(tmp_path):
    assert rundir.check_output_path(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert not (tmp_path / "a").exists()  # nothing created
    assert rundir.check_output_path(tmp_path) == tmp_path


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda t: (t / "f").write_text("x") and t / "f", "exists and is not a directory"),
        (lambda t: (t / "f").write_text("x") and t / "f" / "sub", "is not a directory"),
        (lambda t: Path("/proc/self/iicontrol"), "is under /proc, a special file system"),
        (lambda t: Path("/dev/iicontrol"), "is under /dev, a special file system"),
        (lambda t: t / ("x" * 216), "is 216 bytes long; at most 215 allowed"),
    ],
)
def test_check_output_path_refuses_unusable_paths(tmp_path, make, message):
    with pytest.raises(ConfigError, match=message):
        rundir.check_output_path(make(tmp_path))


def test_inspect_tells_the_programs_folders_from_the_users(tmp_path):
    assert rundir.inspect(tmp_path / "missing") is None
    (tmp_path / "empty").mkdir()
    assert rundir.inspect(tmp_path / "empty") is None
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("x")
    with pytest.raises(ConfigError, match=r"was not written by iicontrol \(no \.iicontrol-run\.json\)"):
        rundir.inspect(mine)
    legacy = _legacy_run(tmp_path / "legacy")
    (legacy / "figures" / "fig1.pdf").write_text("user")
    (legacy / "ii" / "notes.md").write_text("user")
    found = rundir.inspect(legacy)
    assert found.kind == "run" and found.marker is None and found.scenario == "ch5-nominal"
    assert found.user_entries() == ["figures/fig1.pdf", "ii/notes.md"]
    assert "ii/figures/path_3d.png" in found.program and "summary.json" in found.program


def test_earlier_versions_sweep_and_reproduce_trees_are_recognised(tmp_path):
    sweep = tmp_path / "sweep"
    (sweep / "chunks").mkdir(parents=True)
    (sweep / "sweep.json").write_text('{"fingerprint": "abc", "status": "running"}')
    (sweep / "chunks" / "chunk-00000.parquet").write_bytes(b"PAR1")
    assert rundir.inspect(sweep).kind == "sweep"
    assert rundir.inspect(sweep).program == {"sweep.json", "chunks/chunk-00000.parquet"}
    tree = tmp_path / "out"
    tree.mkdir()
    _legacy_run(tree / "ch5-nominal")
    assert rundir.inspect(tree).kind == "reproduce"  # a folder of run directories
    (tree / "summary.csv").write_text("scenario\n")
    (tree / "provenance.json").write_text("{}")
    assert rundir.inspect(tree).kind == "reproduce"


def test_staged_output_publishes_whole_and_keeps_the_users_files(tmp_path):
    out = _legacy_run(tmp_path / "run")
    (out / "ii" / "notes.md").write_text("user")
    with staged_output(out) as tmp:
        (tmp / "ii").mkdir()
        (tmp / "ii" / "metrics.json").write_text('{"status": "ok"}')
        (tmp / "summary.json").write_text('{"scenario": "ch5-nominal", "variants": {}}')
        assert not (out / rundir.MARKER).exists()  # nothing published before the block ends
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob("*")) == [
        ".iicontrol-run.json", "ii", "ii/metrics.json", "ii/notes.md", "summary.json",
    ]  # fmt: skip
    marker = rundir.read_marker(out)
    assert set(marker["files"]) == {"ii/metrics.json", "summary.json"}
    assert rundir.verify_files(out, marker) is None
    (out / "ii" / "metrics.json").write_text('{"status": "no"}')  # same size, other bytes
    assert "changed after it was written" in rundir.verify_files(out, marker)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_failing_block_leaves_the_old_folder_and_no_staging(tmp_path):
    out = _legacy_run(tmp_path / "run")
    before = sorted(p.as_posix() for p in out.rglob("*"))
    with pytest.raises(OutputError, match=r"cannot write .*: No space left on device"):
        with staged_output(out) as tmp:
            (tmp / "summary.json").write_text("{}")
            raise OSError(28, "No space left on device")
    with pytest.raises(RuntimeError):
        with staged_output(out):
            raise RuntimeError("boom")
    assert sorted(p.as_posix() for p in out.rglob("*")) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_the_lock_refuses_or_waits(tmp_path):
    out = tmp_path / "out"
    order: list[str] = []
    with rundir.DirectoryLock(out, wait=False):
        with pytest.raises(ConfigError, match=rf"is being written by another iicontrol process \(pid {os.getpid()}\)"):
            rundir.DirectoryLock(out, wait=False).__enter__()

        def second() -> None:
            with rundir.DirectoryLock(out, wait=True):
                order.append("second")

        waiter = threading.Thread(target=second)
        waiter.start()
        time.sleep(0.2)
        order.append("first done")
    waiter.join(timeout=30)
    assert order == ["first done", "second"]
    assert list(tmp_path.iterdir()) == []  # the lock file goes with the lock


def test_remove_stale_undoes_a_swap_cut_short_and_removes_dead_temporaries(tmp_path):
    dead = 4_000_000
    while rundir.pid_alive(dead):
        dead += 1
    aside = tmp_path / f".out.old-{dead}-abcdefgh"
    aside.mkdir()
    (aside / "summary.json").write_text("{}")
    staging = tmp_path / f".out.tmp-{dead}-abcdefgh"
    staging.mkdir()
    mine = tmp_path / f".out.tmp-{os.getpid()}-abcdefgh"
    mine.mkdir()
    rundir.remove_stale(tmp_path / "out")
    assert (tmp_path / "out" / "summary.json").is_file()  # the old unit is back in place
    assert not staging.exists() and mine.exists()


def test_publish_exchanges_an_existing_folder_in_one_step(tmp_path):
    old, new = tmp_path / "out", tmp_path / ".out.tmp-1-x"
    old.mkdir()
    (old / "a").write_text("old")
    new.mkdir()
    (new / "a").write_text("new")
    rundir.publish(new, old)
    assert (old / "a").read_text() == "new" and not new.exists()


def test_claim_directory_refuses_another_kind(tmp_path):
    out = _legacy_run(tmp_path / "run")
    with pytest.raises(ConfigError, match="holds iicontrol run output, not sweep output"):
        with rundir.claim_directory(out, "sweep"):
            pass
    with rundir.claim_directory(tmp_path / "new", "tune") as existing:
        assert existing is None
    assert rundir.read_marker(tmp_path / "new")["kind"] == "tune"


def test_publish_without_the_exchange_call_renames_aside_first(tmp_path, monkeypatch):
    monkeypatch.setattr(rundir, "_exchange", lambda _a, _b: False)  # a file system without RENAME_EXCHANGE
    old, new = tmp_path / "out", tmp_path / ".out.tmp-1-x"
    old.mkdir()
    (old / "a").write_text("old")
    new.mkdir()
    (new / "a").write_text("new")
    rundir.publish(new, old)
    assert (old / "a").read_text() == "new" and sorted(p.name for p in tmp_path.iterdir()) == ["out"]


@pytest.mark.parametrize("name", ["bad\0name", "bad\ud800name"])
def test_check_output_path_refuses_names_no_file_system_takes(tmp_path, name):
    with pytest.raises(ConfigError, match=r"is not a usable path"):
        rundir.check_output_path(tmp_path / name)
