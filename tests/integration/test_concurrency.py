"""Two writers at once: runs into one ``--out`` are serialised by the lock, sweeps into one folder refused.

Writers are forked from a warmed command line (``_writer_server.py``); the test holds a folder's lock
while both start, so that both are certainly inside their write at the same time (docs/run-directories.md).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import pandas as pd
import pytest
from writers import TINY, WriterServer, serve

from iicontrol import rundir


@pytest.fixture(scope="module")
def writer_server(tmp_path_factory):
    """The warmed writer server of this module."""
    yield from serve(tmp_path_factory)


def _wait_for_staging(out: Path, count: int) -> None:
    """Wait until ``count`` writers have staged their run beside ``out`` (they then wait for the lock)."""
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline:
        staged = [p for p in out.parent.glob(f".{out.name}.tmp-*") if (p / "summary.json").is_file()]
        if len(staged) >= count:
            return
        time.sleep(0.05)
    raise AssertionError(f"the writers did not stage their runs beside {out}")


def test_two_runs_into_one_out_at_once_both_end_up_in_it(writer_server: WriterServer, tmp_path: Path) -> None:
    out = tmp_path / "both"
    with rundir.DirectoryLock(out, wait=False):
        first = writer_server.fork(["run", "ch5-nominal", "--variant", "ii", *TINY, "--out", str(out)])
        second = writer_server.fork(["run", "ch5-nominal", "--variant", "backstepping", *TINY, "--out", str(out)])
        _wait_for_staging(out, 2)
    assert [writer_server.wait(*first).code, writer_server.wait(*second).code] == [0, 0]
    summary = json.loads((out / "summary.json").read_text())
    assert set(summary["variants"]) == {"ii", "backstepping"}
    marker = rundir.read_marker(out)
    assert rundir.verify_files(out, marker) is None
    assert {"ii/metrics.json", "backstepping/metrics.json"} <= set(marker["files"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["both"]  # no staging or lock file left


def test_two_runs_that_differ_cannot_both_land_in_one_out(writer_server: WriterServer, tmp_path: Path) -> None:
    out = tmp_path / "one"
    argv = {
        "ii": ["run", "ch5-nominal", "--variant", "ii", *TINY, "--out", str(out)],
        "backstepping": ["run", "ch5-nominal", "--variant", "backstepping", "--set", "sim.duration=0.3",
                         "--out", str(out)],
    }  # fmt: skip
    with rundir.DirectoryLock(out, wait=False):
        started = {name: writer_server.fork(a) for name, a in argv.items()}
        _wait_for_staging(out, 2)
    outcomes = {name: writer_server.wait(*child) for name, child in started.items()}
    assert sorted(o.code for o in outcomes.values()) == [0, 2]
    winner = next(name for name, o in outcomes.items() if o.code == 0)
    loser = next(o for o in outcomes.values() if o.code == 2)
    assert len(loser.stderr.strip().splitlines()) == 1 and "sim.duration" in loser.stderr
    assert set(json.loads((out / "summary.json").read_text())["variants"]) == {winner}
    assert rundir.verify_files(out, rundir.read_marker(out)) is None


SWEEP = ["sweep", "ch5-nominal", "--variant", "ii", "--grid", "inner.mu=6,8", *TINY, "--chunk-size", "1"]


def test_a_second_sweep_into_a_folder_in_use_is_refused(writer_server: WriterServer, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    with rundir.DirectoryLock(out, wait=False):
        refused = writer_server.run([*SWEEP, "--out", str(out)])
    assert refused.code == 2
    assert refused.stderr.strip().splitlines() == [
        f"error: --out: {out} is being written by another iicontrol process (pid {os.getpid()}); "
        "wait for it to finish or choose another folder"
    ]
    assert not out.exists()
    assert writer_server.run([*SWEEP, "--out", str(out)]).code == 0


def test_two_sweeps_at_once_leave_one_complete_table(writer_server: WriterServer, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    children = [writer_server.fork([*SWEEP, "--out", str(out)]) for _ in range(2)]
    outcomes = [writer_server.wait(*child) for child in children]
    assert 0 in [o.code for o in outcomes] and all(o.code in (0, 2) for o in outcomes)
    for o in outcomes:
        if o.code == 2:
            assert "is being written by another iicontrol process" in o.stderr
    table = pd.read_parquet(out / "results.parquet")
    assert table["run"].tolist() == [0, 1] and table["inner.mu"].tolist() == [6, 8]
    assert json.loads((out / "sweep.json").read_text())["status"] == "complete"
