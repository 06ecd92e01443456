"""Where numba caches the compiled kernels: one folder per package version and compiled-source fingerprint.

Numba keys a cached function on its own source file only, so an edit in a module it calls
would otherwise reuse a stale kernel. The kernels are therefore cached (outside the checkout)
under ``~/.cache/iicontrol/numba/<version>-<fingerprint>`` (``$XDG_CACHE_HOME/iicontrol/...``
when that variable is set), where the fingerprint hashes every module of the compiled
subpackages (:data:`COMPILED_PACKAGES`). When that folder cannot be created or written (a
read-only home, a file where the folder should be), the cache goes to a private folder in the
temporary directory (:func:`writable_folder`), never into the installed package, where numba
would otherwise put it.

:func:`configure_numba_cache` runs when the first compiled subpackage is imported (each calls
it from its ``__init__``), never on ``import iicontrol``. It sets ``numba.config.CACHE_DIR``
(an environment variable ``NUMBA_CACHE_DIR`` set by the user wins and is left alone). Hashing
the sources happens once per set of source files: the fingerprint is remembered in
``~/.cache/iicontrol/fingerprints.json`` under a key made of the version and every file's path,
modification time and size, so later imports only look at the files' metadata.

It also registers a listener on numba's ``numba:compile`` event (fired when a kernel is compiled,
not when it is loaded from the cache): :func:`compile_seconds` is the time this process has spent
compiling, and :func:`watch_compiles` lets the command line say that it is compiling.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import stat
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from .version import __version__

COMPILED_PACKAGES = ("sim", "adaptive", "quadrotor", "drilling", "interop")
"""Subpackages whose modules hold (or feed) compiled code."""
CACHE_ROOT = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "iicontrol"
"""Folder of the compiled-kernel cache, the fingerprint index and the logs of internal errors."""
INDEX_FILE = "fingerprints.json"
MAX_INDEX_ENTRIES = 32

_configured = False
_compile_seconds = 0.0
_compile_watchers: list[Callable[[str, float], None]] = []


def compiled_sources() -> list[Path]:
    """Every module of :data:`COMPILED_PACKAGES`, sorted."""
    root = Path(__file__).resolve().parent
    return sorted(p for name in COMPILED_PACKAGES for p in (root / name).rglob("*.py"))


def _stamp(files: list[Path], root: Path) -> str:
    """Key of the index: version and every file's relative path, modification time and size."""
    digest = hashlib.sha256(__version__.encode())
    for file in files:
        info = file.stat()
        digest.update(f"{file.relative_to(root).as_posix()}:{info.st_mtime_ns}:{info.st_size};".encode())
    return digest.hexdigest()


def _content_hash(files: list[Path], root: Path) -> str:
    digest = hashlib.sha256()
    for file in files:
        digest.update(file.relative_to(root).as_posix().encode())
        digest.update(file.read_bytes())
    return digest.hexdigest()[:16]


def source_fingerprint(cache_root: Path = CACHE_ROOT) -> str:
    """Hash of the compiled subpackages' sources (16 hex digits), computed once per set of file stamps.

    Args:
        cache_root: Folder of the fingerprint index.

    """
    root = Path(__file__).resolve().parent
    files = compiled_sources()
    stamp = _stamp(files, root)
    index = cache_root / INDEX_FILE
    try:
        known = json.loads(index.read_text(encoding="utf-8"))
        if not isinstance(known, dict):
            known = {}
    except (OSError, ValueError):
        known = {}
    if isinstance(known.get(stamp), str):
        return known[stamp]
    fingerprint = _content_hash(files, root)
    entries = [(k, v) for k, v in known.items() if k != stamp][-(MAX_INDEX_ENTRIES - 1) :]
    _write_index(index, dict([*entries, (stamp, fingerprint)]))
    return fingerprint


def _write_index(index: Path, data: dict[str, str]) -> None:
    """Replace the index atomically; a read-only cache folder only costs the hashing next time."""
    with contextlib.suppress(OSError):
        index.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{index.name}.tmp-", dir=index.parent)
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                json.dump(data, fh)
            os.replace(tmp, index)
        except BaseException:
            with contextlib.suppress(OSError):
                os.remove(tmp)
            raise


def cache_dir(cache_root: Path = CACHE_ROOT) -> Path:
    """Folder of the compiled kernels of this version and sources (not created here)."""
    return cache_root / "numba" / f"{__version__}-{source_fingerprint(cache_root)}"


def writable_folder(preferred: Path, name: str) -> Path:
    """Return ``preferred``, created, if a file can be written in it; else a private temporary folder.

    The fallback is ``<tmp>/iicontrol-<uid>/<name>`` when that folder belongs to this user and
    nobody else can write to it (numba loads pickled code from its cache), else a new folder made
    by :func:`tempfile.mkdtemp`.

    Args:
        preferred: The folder wanted (e.g. :func:`cache_dir`).
        name: Name of the fallback below the private temporary folder (e.g. ``numba/<version>-<hash>``).

    Raises:
        OSError: Only when not even a new temporary folder can be made.

    """
    if _is_writable(preferred):
        return preferred
    uid = os.getuid() if hasattr(os, "getuid") else None
    private = Path(tempfile.gettempdir()) / f"iicontrol-{uid if uid is not None else 'user'}"
    with contextlib.suppress(OSError):
        private.mkdir(mode=0o700, exist_ok=True)
        info = private.lstat()
        owned = uid is None or info.st_uid == uid
        if stat.S_ISDIR(info.st_mode) and owned and not info.st_mode & (stat.S_IWGRP | stat.S_IWOTH):
            fallback = private / name
            if _is_writable(fallback):
                return fallback
    return Path(tempfile.mkdtemp(prefix="iicontrol-"))


def _is_writable(folder: Path) -> bool:
    """Create ``folder`` if needed and tell whether a file can be written in it."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            return True
    except OSError:
        return False


def configure_numba_cache() -> None:
    """Point numba's cache at :func:`cache_dir`, or a private temporary folder if that is not writable.

    Runs once per process; ``NUMBA_CACHE_DIR`` set by the user wins and is left alone.
    """
    global _configured
    if _configured:
        return
    _configured = True
    _install_compile_timer()
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    import numba

    preferred = cache_dir()
    numba.config.CACHE_DIR = str(writable_folder(preferred, f"numba/{preferred.name}"))


def compile_seconds() -> float:
    """Wall seconds this process has spent compiling kernels (0 when every kernel came from the cache)."""
    return _compile_seconds


def watch_compiles(callback: Callable[[str, float], None]) -> Callable[[], None]:
    """Call ``callback("start", s)`` when a kernel compilation starts and ``callback("end", s)`` when it ends.

    ``s`` is :func:`compile_seconds` at that moment; nested compilations (callees) count once.
    Returns the function that stops the calls.
    """
    _compile_watchers.append(callback)
    return lambda: _compile_watchers.remove(callback)


def _install_compile_timer() -> None:
    from numba.core import event

    class CompileTimer(event.Listener):
        depth = 0
        started = 0.0

        def on_start(self, ev) -> None:
            if self.depth == 0:
                self.started = time.perf_counter()
                for watcher in _compile_watchers:
                    watcher("start", _compile_seconds)
            self.depth += 1

        def on_end(self, ev) -> None:
            global _compile_seconds
            self.depth -= 1
            if self.depth == 0:
                _compile_seconds += time.perf_counter() - self.started
                for watcher in _compile_watchers:
                    watcher("end", _compile_seconds)

    event.register("numba:compile", CompileTimer())
