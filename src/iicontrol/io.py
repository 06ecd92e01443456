"""Atomic file and directory writing: nothing half-written is ever left behind.

Outputs are written under a temporary name in the destination's parent and
renamed into place when complete (``os.replace`` is atomic on one file system).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from .errors import ConfigError

_UMASK = os.umask(0)
os.umask(_UMASK)


def _public(path: Path | str, directory: bool = False) -> None:
    """Give a temporary file or directory the permissions a normal create would (umask applied)."""
    os.chmod(path, (0o777 if directory else 0o666) & ~_UMASK)


def ensure_writable_parent(path: Path) -> None:
    """Create ``path``'s parent if needed and check that it is writable.

    Raises:
        ConfigError: If the parent cannot be created or written to.

    """
    parent = Path(path).absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError(f"--out: cannot create directory {parent}: {exc.strerror}") from exc
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"--out: directory {parent} is not writable")


@contextlib.contextmanager
def _sibling_directory(path: Path) -> Iterator[Path]:
    """Yield a fresh temporary directory beside ``path``; remove it if the block fails."""
    ensure_writable_parent(path)
    tmp = Path(tempfile.mkdtemp(prefix=f".{path.name}.tmp-", dir=path.parent))
    _public(tmp, directory=True)
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


@contextlib.contextmanager
def atomic_directory(path: Path, *, replace: bool = True) -> Iterator[Path]:
    """Yield a temporary directory that becomes ``path`` when the block succeeds.

    On an exception the temporary directory is removed and ``path`` is left as
    it was. An existing ``path`` is replaced only when the block succeeds.
    """
    path = Path(path).absolute()
    with _sibling_directory(path) as tmp:
        yield tmp
    if path.exists():
        if not replace:
            shutil.rmtree(tmp, ignore_errors=True)
            raise ConfigError(f"output directory {path} already exists")
        old = path.with_name(f".{path.name}.old-{os.getpid()}")
        os.replace(path, old)
        os.replace(tmp, path)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(tmp, path)


@contextlib.contextmanager
def atomic_file(path: Path, mode: str = "w") -> Iterator[Any]:
    """Open a temporary file beside ``path``; rename it to ``path`` on success."""
    path = Path(path).absolute()
    ensure_writable_parent(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-", dir=path.parent)
    os.close(fd)
    _public(tmp)
    try:
        with open(tmp, mode) as fh:
            yield fh
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        raise


def atomic_write_path(path: Path) -> contextlib.AbstractContextManager[Path]:
    """Yield a temporary path to write (by any library); renamed to ``path`` on success."""

    @contextlib.contextmanager
    def _ctx() -> Iterator[Path]:
        target = Path(path).absolute()
        ensure_writable_parent(target)
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.tmp-", dir=target.parent, suffix=target.suffix)
        os.close(fd)
        _public(tmp)
        try:
            yield Path(tmp)
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.remove(tmp)
            raise

    return _ctx()


def _json_default(obj: Any) -> Any:
    import numpy as np

    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _finite_or_none(obj: Any) -> Any:
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite_or_none(v) for v in obj]
    return obj


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as indented JSON atomically; non-finite floats become null."""
    import numpy as np

    text = json.dumps(_finite_or_none(json.loads(json.dumps(data, default=_json_default))), indent=2)
    del np
    with atomic_file(path) as fh:
        fh.write(text + "\n")


def merge_directory(tmp: Path, out: Path) -> None:
    """Move every entry of the finished temporary directory ``tmp`` into ``out``.

    If ``out`` does not exist, ``tmp`` is renamed to it (one atomic step);
    otherwise each entry replaces its namesake in ``out`` atomically, leaving
    other entries (e.g. variants not rerun) alone.
    """
    tmp, out = Path(tmp), Path(out).absolute()
    if not out.exists():
        os.replace(tmp, out)
        return
    for child in sorted(tmp.iterdir()):
        target = out / child.name
        if target.is_dir() and child.is_dir():
            old = out / f".{child.name}.old-{os.getpid()}"
            os.replace(target, old)
            os.replace(child, target)
            shutil.rmtree(old, ignore_errors=True)
        else:
            if target.is_dir():
                shutil.rmtree(target)
            os.replace(child, target)
    shutil.rmtree(tmp, ignore_errors=True)


@contextlib.contextmanager
def staged_output(out: Path) -> Iterator[Path]:
    """Yield a temporary directory beside ``out``; merge it into ``out`` when the block succeeds."""
    out = Path(out).absolute()
    with _sibling_directory(out) as tmp:
        yield tmp
    merge_directory(tmp, out)
