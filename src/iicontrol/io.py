"""Atomic file writing, and output folders staged whole and published by one rename.

Files are written under a temporary name (``.NAME.tmp-PID-*``) in the destination's folder and
renamed into place when complete (``os.replace`` is atomic on one file system). A whole output folder
is built in a temporary sibling and published with :func:`staged_output`, which follows the life
cycle of :mod:`iicontrol.rundir` (docs/run-directories.md): marker, lock, the user's files carried
over, one atomic exchange. An ``OSError`` while writing (disk full, I/O error) becomes a one-line
:class:`~iicontrol.errors.OutputError`, with nothing half-written and the earlier folder intact.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from . import rundir
from .errors import ConfigError, OutputError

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
def atomic_file(path: Path, mode: str = "w") -> Iterator[Any]:
    """Open a temporary file beside ``path``; rename it to ``path`` on success."""
    path = Path(path).absolute()
    ensure_writable_parent(path)
    fd, tmp = tempfile.mkstemp(prefix=rundir.temp_prefix(path.name), dir=path.parent)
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
        fd, tmp = tempfile.mkstemp(prefix=rundir.temp_prefix(target.name), dir=target.parent, suffix=target.suffix)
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




Completion = Callable[[Path, "rundir.Existing | None"], None]
"""``complete(tmp, existing)``: adds kept entries of the earlier folder, rebuilds derived files (lock held)."""


@contextlib.contextmanager
def staged_output(
    out: Path | str,
    *,
    kind: str = "run",
    force: bool = False,
    complete: Completion | None = None,
    option: str = "--out",
) -> Iterator[Path]:
    """Yield a temporary folder beside ``out``; when the block succeeds, publish it as ``out`` whole.

    Holding the folder's lock (a second writer waits): stale temporaries of dead processes are removed;
    an existing ``out`` must be the program's (:func:`iicontrol.rundir.inspect`), of the same ``kind`` and,
    for runs, of the same scenario (``summary.json``) unless ``force``; the user's files in it are carried
    into the new folder (a user's file where the new folder writes is refused); ``complete`` runs; the
    marker is written; the new folder replaces the old one in one atomic exchange.

    Args:
        out: The output folder.
        kind: Marker kind (:data:`iicontrol.rundir.KINDS`).
        force: Replace an existing folder of another scenario or kind (the user's files are still kept).
        complete: Called as ``complete(tmp, existing)`` before publishing.
        option: Option name for messages.

    Raises:
        ConfigError: For an unusable ``out``, a folder that is not the program's, another scenario or kind.
        OutputError: For an ``OSError`` while writing; the earlier folder is left as it was.

    """
    target = rundir.check_output_path(out, option)
    try:
        with rundir.staging_directory(target) as tmp:
            yield tmp
            with rundir.DirectoryLock(target, wait=True, option=option):
                rundir.remove_stale(target)
                existing = rundir.inspect(target, option)
                scenario = _scenario_in(tmp)
                user: list[str] = []
                if existing is not None:
                    if not force:
                        _check_same_unit(existing, kind, scenario, option)
                    user = existing.user_entries()
                    _carry_user_entries(existing, user, tmp, option)
                if complete is not None:
                    complete(tmp, existing)
                fields = {"scenario": scenario} if scenario else {}
                files = rundir.describe_files(tmp, exclude=set(user))
                rundir.write_marker(tmp, kind, files=files, **fields)
                rundir.publish(tmp, target)
    except OSError as exc:
        raise OutputError(f"{option}: cannot write {target}: {os_reason(exc)}") from exc


def os_reason(exc: OSError) -> str:
    """Return the system's reason for ``exc`` in words, with the file it names (``No space left on device (PATH)``)."""
    reason = os.strerror(exc.errno) if exc.errno else (exc.strerror or str(exc))
    return f"{reason} ({exc.filename})" if exc.filename else reason


def _scenario_in(directory: Path) -> str | None:
    summary = rundir.read_json(directory / "summary.json")
    value = summary.get("scenario") if isinstance(summary, dict) else None
    return value if isinstance(value, str) else None


def _check_same_unit(existing: rundir.Existing, kind: str, scenario: str | None, option: str) -> None:
    if existing.kind != kind:
        raise ConfigError(
            f"{option}: {existing.path} holds iicontrol {existing.kind} output, not a {kind}; "
            "--force replaces the whole folder, or choose another folder"
        )
    old = existing.scenario
    if scenario and old and old != scenario:
        raise ConfigError(
            f"{option}: {existing.path} holds a run of scenario {old!r}, not {scenario!r}; "
            "--force replaces the whole folder, or choose another --out"
        )


def _carry_user_entries(existing: rundir.Existing, entries: list[str], tmp: Path, option: str) -> None:
    """Hard-link the user's files of ``existing`` into ``tmp`` at the same places; refuse where one is in the way."""
    for rel in entries:
        source, target = existing.path / rel, tmp / rel
        blocked = next((p for p in [target, *target.parents] if p != tmp and tmp in p.parents and
                        (p.is_symlink() or p.is_file())), None)  # fmt: skip
        if blocked is None and target.is_dir() and not (source.is_dir() and not source.is_symlink()):
            blocked = target
        if blocked is not None:
            raise ConfigError(
                f"{option}: {existing.path / rel} was not written by iicontrol and this run writes "
                f"{blocked.relative_to(tmp).as_posix()} there; move it away or choose another folder"
            )
        if source.is_dir() and not source.is_symlink():
            target.mkdir(parents=True, exist_ok=True)
        else:
            rundir.carry_entry(source, target)
