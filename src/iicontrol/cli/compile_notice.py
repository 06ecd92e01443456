"""Tell the user on standard error when the kernels are being compiled (first run on a fresh cache) and for how long.

Numba compiles the simulation kernels on the first run after an install or an edit of the
compiled sources and caches them (``iicontrol.compile_cache``); later runs load them in well
under a second. The notice costs nothing when no kernel is compiled: it never imports numba.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Iterator

from .. import compile_cache


@contextlib.contextmanager
def compile_notice() -> Iterator[None]:
    """Print one line when the first compilation starts and one with its total time when the command ends."""
    started = []

    def watcher(kind: str, seconds: float) -> None:
        if kind == "start" and not started:
            started.append(seconds)
            print(
                "iicontrol: compiling the simulation kernels (first run only: later runs load them from the cache)...",
                file=sys.stderr,
                flush=True,
            )

    stop = compile_cache.watch_compiles(watcher)
    try:
        yield
    finally:
        stop()
        if started:
            print(f"iicontrol: compiled the kernels in {compile_cache.compile_seconds():.1f} s", file=sys.stderr)
