"""Helpers of the fault and concurrency tests: a warmed command line that forks writers, tree snapshots."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import signal
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

SERVER = Path(__file__).with_name("_writer_server.py")
TINY = ["--set", "sim.duration=0.2"]
"""A horizon short enough that writing, not simulating, is what a writer spends its time on."""


@dataclass
class Outcome:
    """How a forked writer ended: the signal that killed it or its exit code, and its stderr."""

    signal: int | None
    code: int | None
    stderr: str


class WriterServer:
    """Client of ``_writer_server.py``: forks ``iicontrol`` writers from a warmed process."""

    def __init__(self, workdir: Path) -> None:
        self.workdir = workdir
        warm = ["run", "ch5-nominal", "--variant", "ii", *TINY, "--out", str(workdir / "warm")]
        env = {**os.environ, "NUMBA_NUM_THREADS": "1", "COLUMNS": "200"}
        self.proc = subprocess.Popen(
            [sys.executable, str(SERVER), json.dumps(warm)], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            text=True, env=env,
        )  # fmt: skip
        line = self.proc.stdout.readline().strip()
        if line != "ready":
            self.close()
            raise RuntimeError(f"writer server did not start (got {line!r})")
        self.count = 0

    def _ask(self, request: dict) -> dict:
        self.proc.stdin.write(json.dumps(request) + "\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def fork(self, argv: list[str], *, gate: bool = False) -> tuple[int, Path]:
        """Start a writer running ``iicontrol argv`` (with ``gate``: once :meth:`go` is called); return pid, stderr."""
        self.count += 1
        err = self.workdir / f"stderr-{self.count}.txt"
        return self._ask({"op": "fork", "argv": argv, "gate": gate, "stderr": str(err)})["pid"], err

    def go(self, pid: int) -> None:
        """Let a gated writer start."""
        self._ask({"op": "go", "pid": pid})

    def wait(self, pid: int, err: Path) -> Outcome:
        """Wait for writer ``pid``."""
        answer = self._ask({"op": "wait", "pid": pid})
        return Outcome(answer["signal"], answer["code"], err.read_text())

    def run(self, argv: list[str]) -> Outcome:
        """Run one writer to its end."""
        return self.wait(*self.fork(argv))

    def traced(self, jobs: list[tuple[list[str], list[str]]]) -> list[Outcome]:
        """Run writers at once, each under ``strace -f -p PID <options>``; return how each ended.

        Each writer waits on a pipe right after the fork and is let go once its tracer has attached, so the
        tracer counts every system call of the run. (A pipe rather than SIGSTOP/SIGCONT: a tracer attaching
        to a stopped process can leave it in a tracing stop that SIGCONT never ends.)
        """
        started = []
        for argv, options in jobs:
            pid, err = self.fork(argv, gate=True)
            tracer = subprocess.Popen(
                ["strace", "-f", "-o", os.devnull, *options, "-p", str(pid)],
                stderr=subprocess.PIPE, text=True,
            )  # fmt: skip
            line = tracer.stderr.readline()
            if "attached" not in line:
                tracer.kill()
                os.kill(pid, signal.SIGKILL)
                self.wait(pid, err)
                raise RuntimeError(f"strace did not attach: {line.strip()}")
            started.append((pid, err, tracer))
        for pid, _err, _tracer in started:
            self.go(pid)
        outcomes = [self.wait(pid, err) for pid, err, _ in started]
        for _pid, _err, tracer in started:
            tracer.wait(timeout=60)
            tracer.stderr.close()
        return outcomes

    def close(self) -> None:
        """Stop the server."""
        if self.proc.stdin:
            self.proc.stdin.close()
        self.proc.wait(timeout=60)


def serve(tmp_path_factory) -> Iterator[WriterServer]:
    """Body of a module-scoped fixture: a warmed writer server (compiled kernels and libraries loaded once)."""
    server = WriterServer(tmp_path_factory.mktemp("writers"))
    yield server
    server.close()


def strace_usable() -> bool:
    """Whether ``strace`` exists and may trace a child here (ptrace can be forbidden in containers)."""
    if shutil.which("strace") is None:
        return False
    done = subprocess.run(["strace", "-f", "-o", os.devnull, "true"], capture_output=True, timeout=30)
    return done.returncode == 0


def tree(root: Path) -> dict[str, str]:
    """Relative path -> ``dir``, ``link:<target>`` or the SHA-256 of the file, for everything under ``root``."""
    out: dict[str, str] = {}
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root).as_posix()
        if path.is_symlink():
            out[rel] = f"link:{os.readlink(path)}"
        elif path.is_dir():
            out[rel] = "dir"
        else:
            out[rel] = hashlib.sha256(path.read_bytes()).hexdigest()
    return out
