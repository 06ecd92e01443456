"""Provenance of a reproduction: package version, git commit, machine, library versions.

``iicontrol reproduce`` stores :func:`collect_provenance` in ``out/provenance.json``
and uses :func:`package_version` and :func:`git_commit` in the fingerprint that
decides whether a scenario is rerun; the report prints them beside the seeds
and step sizes of every run (read from the run directories' ``config.toml``).
"""

from __future__ import annotations

import os
import platform
import subprocess
import sys
from datetime import UTC, datetime
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

from ..version import __version__

_SOURCE_DIR = Path(__file__).resolve().parent.parent


def package_version() -> str:
    """Version of the iicontrol package (``iicontrol.__version__``)."""
    return str(__version__)


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(_SOURCE_DIR), *args], capture_output=True, text=True, timeout=10, check=False
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


@cache
def git_commit() -> str:
    """``git rev-parse HEAD`` of the checkout the package runs from, or ``"unknown"``."""
    return _git("rev-parse", "HEAD") or "unknown"


def git_dirty() -> bool | None:
    """Whether tracked files differ from the commit (None when not in a git checkout)."""
    status = _git("status", "--porcelain", "--untracked-files=no")
    return None if status is None else bool(status)


def cpu_model() -> str:
    """Processor model name (``/proc/cpuinfo`` on Linux, else :func:`platform.processor`)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.lower().startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "not installed"


def collect_provenance(**extra: Any) -> dict[str, Any]:
    """Provenance record: versions, commit, machine and the current UTC time.

    Args:
        **extra: Further entries (e.g. ``jobs``, ``chapters``, ``wall_s``).

    Returns:
        JSON-serialisable mapping.

    """
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    record: dict[str, Any] = {
        "package_version": package_version(),
        "git_commit": git_commit(),
        "git_dirty": git_dirty(),
        "created_utc": datetime.now(UTC).replace(microsecond=0).isoformat(),
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": cpu_model(),
        "cores": cores,
        "numba": _version("numba"),
        "numpy": _version("numpy"),
        "scipy": _version("scipy"),
        "plotly": _version("plotly"),
    }
    record.update(extra)
    return record
