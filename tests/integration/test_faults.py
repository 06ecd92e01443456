"""Kill points: a writer killed anywhere while writing leaves the complete old run or the complete new one.

``strace -f -p PID -e inject=SYSCALL:signal=SIG:when=N`` stops a real ``iicontrol run`` at the N-th call of
SYSCALL (rename, the publishing exchange ``renameat2``, link, mkdir, unlinkat, rmdir, openat, the lock's
flock) with SIGKILL or SIGINT, and injects ENOSPC into its writes (docs/run-directories.md). The run adds
the variant ``backstepping`` to a directory holding an ``ii`` run and the user's own ``figures/fig1.pdf``
and ``ii/notes.md``, so every kill point is in the merge: kept variant, carried user files, rebuilt
summary, marker, exchange. After each kill the directory must equal, file by file, either the old run or
the complete new one, and the next run must finish the job and clear the leftovers.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from writers import TINY, WriterServer, serve, strace_usable, tree

from iicontrol import rundir
from iicontrol.rundir import MARKER

pytestmark = pytest.mark.skipif(not strace_usable(), reason="needs strace with ptrace permitted")

OLD = ["run", "ch5-nominal", "--variant", "ii", *TINY]
NEW = ["run", "ch5-nominal", "--variant", "backstepping", *TINY]
USER_FILES = {"figures/fig1.pdf": b"%PDF-1.4 the user's figure\n", "ii/notes.md": b"# the user's notes\n"}
SIGKILL_ON = ("rename", "renameat2", "link", "mkdir", "unlinkat", "rmdir", "unlink", "flock")
SIGINT_ON = ("rename", "renameat2", "link")
BATCH = 4
STALE = re.compile(r"\.out\.(tmp-\d+-.+|old-\d+-.+|lock)|\.iicontrol-probe-\d+-.+")
"""What a killed writer may leave beside ``out`` (removed by the next run): staging, lock file, write probe."""


def _count_calls(trace: Path, pid: int) -> dict[str, int]:
    """System calls of the writer's main thread in an ``strace -f`` log, by name."""
    counts: dict[str, int] = {}
    for line in trace.read_text().splitlines():
        match = re.match(rf"{pid}\s+([a-z0-9_]+)\(", line)
        if match:
            counts[match.group(1)] = counts.get(match.group(1), 0) + 1
    return counts


def _calls_into_staging(trace: Path, pid: int, name: str) -> dict[str, list[int]]:
    """1-based indices of the writer's ``openat`` and ``write`` calls that touch its staging folder."""
    fds: dict[str, str] = {}
    index = {"openat": 0, "write": 0}
    found: dict[str, list[int]] = {"openat": [], "write": []}
    for line in trace.read_text().splitlines():
        match = re.match(rf"{pid}\s+(openat|write)\((.*)\)\s+=\s+(-?\d+)", line)
        if not match:
            continue
        call, args, ret = match.groups()
        index[call] += 1
        if call == "openat":
            path = args.split('"')[1] if '"' in args else ""
            fds[ret] = path
            if f".{name}.tmp-" in path:
                found[call].append(index[call])
        elif f".{name}.tmp-" in fds.get(args.split(",")[0], ""):
            found[call].append(index[call])
    return found


@pytest.fixture(scope="module")
def writer_server(tmp_path_factory):
    """The warmed writer server of this module."""
    yield from serve(tmp_path_factory)


@pytest.fixture(scope="module")
def runs(writer_server: WriterServer, tmp_path_factory):
    """The old run (with the user's files), the complete new run, and the kill points of the new run."""
    root = tmp_path_factory.mktemp("faults")
    old = root / "old"
    assert writer_server.run([*OLD, "--out", str(old)]).code == 0
    for rel, data in USER_FILES.items():
        (old / rel).write_bytes(data)
    new = root / "new"
    shutil.copytree(old, new, copy_function=shutil.copy2)
    trace = root / "trace.txt"
    [done] = writer_server.traced([([*NEW, "--out", str(new)], ["-o", str(trace), "-e", "trace=all"])])
    assert done.code == 0, done.stderr
    pid = int(re.match(r"(\d+)", trace.read_text()).group(1))
    counts = _count_calls(trace, pid)
    points = [(call, n, "KILL") for call in SIGKILL_ON for n in range(1, counts.get(call, 0) + 1)]
    points += [(call, n, "INT") for call in SIGINT_ON for n in range(1, counts.get(call, 0) + 1)]
    staging = _calls_into_staging(trace, pid, "new")
    opens = staging["openat"]
    points += [("openat", n, "KILL") for n in sorted({opens[0], opens[len(opens) // 2], opens[-1]})]
    return {"root": root, "old": old, "old_tree": tree(old), "new_tree": tree(new), "points": points,
            "writes": staging["write"], "counts": counts}  # fmt: skip


def _without_marker_time(directory: Path, snapshot: dict[str, str]) -> dict[str, str]:
    """A tree snapshot with the marker's creation time left out (everything else must be equal)."""
    out = dict(snapshot)
    if MARKER in out:
        marker = json.loads((directory / MARKER).read_text())
        marker.pop("created", None)
        out[MARKER] = json.dumps(marker, sort_keys=True)
    return out


def _state(out: Path, runs: dict) -> str:
    """``old`` or ``new``: which complete run ``out`` holds (fails on anything else).

    Where the file system has no atomic exchange, a kill between the two renames of the fallback leaves
    ``out`` missing and the complete old run aside (``.out.old-PID-*``), which the next writer puts back.
    """
    if not out.exists():
        [aside] = out.parent.glob(".out.old-*")
        assert tree(aside) == runs["old_tree"]
        return "old"
    now = tree(out)
    if now == runs["old_tree"]:
        return "old"
    reference = runs["root"] / "new"
    assert _without_marker_time(out, now) == _without_marker_time(reference, runs["new_tree"]), "a mixture"
    return "new"


def _fresh_copy(runs: dict, label: str) -> Path:
    folder = runs["root"] / label
    folder.mkdir()
    out = folder / "out"
    shutil.copytree(runs["old"], out, copy_function=shutil.copy2)
    return out


def test_every_kill_point_leaves_the_old_or_the_new_run(writer_server: WriterServer, runs: dict) -> None:
    points = runs["points"]
    assert len(points) >= 30
    seen = {"old": 0, "new": 0}
    for start in range(0, len(points), BATCH):
        batch = points[start : start + BATCH]
        outs = [_fresh_copy(runs, f"{call}-{n}-{sig}") for call, n, sig in batch]
        jobs = [
            ([*NEW, "--out", str(out)], ["-e", f"trace={call}", "-e", f"inject={call}:signal={sig}:when={n}"])
            for (call, n, sig), out in zip(batch, outs, strict=True)
        ]
        for (call, n, sig), out, outcome in zip(batch, outs, writer_server.traced(jobs), strict=True):
            where = f"{sig} at {call} #{n}"
            if sig == "KILL":
                assert outcome.signal == signal.SIGKILL, where
            else:
                assert outcome.code in (0, 130), f"{where}: {outcome}"
            seen[_state(out, runs)] += 1
            left = sorted(p.name for p in out.parent.iterdir() if p.name != "out")
            if sig == "INT":
                assert left == [], f"{where}: an interrupted run cleans up after itself: {left}"
            else:
                assert all(STALE.fullmatch(name) for name in left), f"{where}: {left}"
    assert seen["old"] and seen["new"]  # the points cover both sides of the publishing exchange


@pytest.mark.parametrize("point", [("mkdir", 8), ("link", 3), ("renameat2", 1), ("rename", -1)])
def test_the_next_run_finishes_after_a_kill(writer_server: WriterServer, runs: dict, point) -> None:
    call, n = point
    if n < 0:
        n = runs["counts"][call]  # the last one: publishing where the exchange is unsupported
    if runs["counts"].get(call, 0) < n:
        pytest.skip(f"this run makes no {call} call number {n}")
    out = _fresh_copy(runs, f"again-{call}-{n}")
    job = ([*NEW, "--out", str(out)], ["-e", f"trace={call}", "-e", f"inject={call}:signal=KILL:when={n}"])
    [killed] = writer_server.traced([job])
    assert killed.signal == signal.SIGKILL
    assert writer_server.run([*NEW, "--out", str(out)]).code == 0
    assert _state(out, runs) == "new"
    assert sorted(p.name for p in out.parent.iterdir()) == ["out"]  # stale staging of the dead writer removed


def test_out_of_disk_space_while_writing_is_one_line_and_keeps_the_old_run(
    writer_server: WriterServer, runs: dict
) -> None:
    writes = runs["writes"]
    for n in sorted({writes[0], writes[len(writes) // 2], writes[-1]}):
        out = _fresh_copy(runs, f"enospc-{n}")
        job = ([*NEW, "--out", str(out)], ["-e", "trace=write", "-e", f"inject=write:error=ENOSPC:when={n}"])
        [outcome] = writer_server.traced([job])
        assert outcome.code == 2, outcome
        lines = outcome.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"error: --out: cannot write {out}: No space left on device")
        assert _state(out, runs) == "old"
        assert sorted(p.name for p in out.parent.iterdir()) == ["out"]


@pytest.mark.slow  # the installed console script with real figures; the forked writers above cover the kill points
def test_a_real_command_interrupted_at_the_publishing_exchange(runs: dict) -> None:
    """The installed ``iicontrol`` (figures drawn), SIGINT on entering the exchange: the new run is published whole."""
    script = Path(sys.executable).with_name("iicontrol")
    out = _fresh_copy(runs, "real")
    done = subprocess.run(
        ["strace", "-f", "-o", os.devnull, "-e", "trace=renameat2", "-e", "inject=renameat2:signal=INT:when=1",
         str(script), *NEW, "--out", str(out)],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert done.returncode in (0, 130), done.stderr
    marker = json.loads((out / MARKER).read_text())
    assert rundir.verify_files(out, marker) is None
    assert {"ii/metrics.json", "backstepping/metrics.json", "summary.json"} <= set(marker["files"])
    assert any(rel.startswith("figures/") and rel.endswith(".png") for rel in marker["files"])
    assert not set(USER_FILES) & set(marker["files"])  # the user's files stay the user's
    for rel, data in USER_FILES.items():
        assert (out / rel).read_bytes() == data
    assert set(json.loads((out / "summary.json").read_text())["variants"]) == {"ii", "backstepping"}
    assert sorted(p.name for p in out.parent.iterdir()) == ["out"]
