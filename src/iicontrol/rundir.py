"""Output directories as one unit: ownership marker, one writer at a time, publish by one rename.

The life cycle is described for users in ``docs/run-directories.md``; this module implements it for every
command that writes a folder (``run``, ``reproduce``, ``sweep``, ``tune``).

**Marker.** Every folder iicontrol writes holds :data:`MARKER` (``.iicontrol-run.json``): ``kind`` (one of
:data:`KINDS`), ``iicontrol`` (the package version), ``created`` (UTC, ISO 8601), for a unit published whole
``files`` (relative path -> ``size``, ``sha256`` and, for Parquet, ``rows`` and ``columns``) and the caller's
fields (``scenario``, ``variants``). A folder without the marker is the program's own only when it has the
layout an earlier version wrote (:func:`inspect`); any other existing, non-empty folder is never modified:
:func:`inspect` refuses it with a one-line :class:`~iicontrol.errors.ConfigError`.

**API** (the writers: :func:`iicontrol.io.staged_output`, ``experiments``, ``analysis.sweep``, ``analysis.tune``):

- :func:`check_output_path` before any work: the path can be written (not a file, not under ``/proc``,
  ``/sys`` or ``/dev``, names not too long, the nearest existing folder writable).
- :class:`DirectoryLock`: one writer at a time (``fcntl.flock`` on ``.NAME.lock`` beside the folder);
  ``wait=True`` blocks until the other writer is done, ``wait=False`` refuses at once.
- :func:`remove_stale`: temporaries ``.NAME.tmp-PID-*`` beside a folder whose process is dead.
- :func:`inspect` -> :class:`Existing` (kind, marker, the program's files, the user's files) or None.
- :func:`staging_directory`: a fresh ``.NAME.tmp-PID-*`` sibling, removed if the block fails.
- :func:`carry_entry`: hard-link (or copy) a file or folder into the staging directory.
- :func:`write_marker` and :func:`publish`: the marker, then one atomic exchange (``renameat2``) or rename.
- :func:`claim_directory`: a folder written in place piece by piece (sweeps, a reproduction tree, a study):
  checked, locked (``wait=False``), created with its marker.
- :func:`verify_files`: a published unit's files against its marker (size and SHA-256); :func:`run_problem`:
  that and every JSON and Parquet file readable as written (what a reader checks before reusing a run).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import hashlib
import json
import os
import re
import shutil
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from .errors import ConfigError
from .version import __version__

MARKER = ".iicontrol-run.json"
KINDS = ("run", "reproduce", "sweep", "tune")
SPECIAL_ROOTS = ("/proc", "/sys", "/dev")
NAME_MAX, PATH_MAX = 255, 4096
SUFFIX_ROOM = 40  # bytes a temporary sibling adds to a name (``.NAME.tmp-PID-XXXXXXXX``)
LEGACY_TMP_AGE_S = 600.0  # earlier versions' staging folders (no process id) go when untouched this long

RUN_TOP_FILES = frozenset({"summary.json", "fingerprint.json", "table.parquet", "table.csv", "tradeoff.parquet"})
VARIANT_FILES = frozenset(
    {"config.toml", "metrics.json", "timeseries.parquet", "timeseries.csv", "timeseries.mat", "timeseries.units.csv"}
)
REPRODUCE_TOP_FILES = frozenset(
    {"summary.csv", "summary.md", "provenance.json", "errors.txt", "report.html", "tuning.json"}
)
FIGURE_SUFFIXES = (".png", ".svg")
_CHUNK = re.compile(r"chunk-\d{5}\.parquet")


def temp_prefix(name: str) -> str:
    """Prefix of this process's temporaries beside ``name``: ``.NAME.tmp-PID-``."""
    return f".{name}.tmp-{os.getpid()}-"


def pid_alive(pid: int) -> bool:
    """Whether process ``pid`` exists on this machine (``os.kill(pid, 0)``)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


# --------------------------------------------------------------------------- checks before any work
def check_output_path(path: str | Path, option: str = "--out") -> Path:
    """Check that ``path`` can be created or replaced, before anything is simulated; nothing is created.

    Returns:
        The absolute path (symbolic links resolved).

    Raises:
        ConfigError: One line naming ``option``, the path and the reason.

    """
    given = str(path)
    try:
        os.fsencode(given)
        absolute = Path(os.path.abspath(given))
        real = Path(os.path.realpath(absolute))
    except ValueError as exc:  # an embedded NUL, a name the file system encoding cannot write
        raise ConfigError(f"{option}: {given!r} is not a usable path ({exc})") from None
    for root in SPECIAL_ROOTS:
        if real == Path(root) or Path(root) in real.parents:
            raise ConfigError(f"{option}: {given} is under {root}, a special file system; choose a folder on disk")
    for part in absolute.parts[1:]:
        size = len(os.fsencode(part))
        if size > NAME_MAX - SUFFIX_ROOM:
            raise ConfigError(
                f"{option}: the name {part[:24]}... is {size} bytes long; at most {NAME_MAX - SUFFIX_ROOM} allowed"
            )
    if len(os.fsencode(str(real))) > PATH_MAX - 2 * SUFFIX_ROOM:
        limit = PATH_MAX - 2 * SUFFIX_ROOM
        raise ConfigError(f"{option}: the path {given[:40]}... is too long (at most {limit} bytes)")
    if real.exists() and not real.is_dir():
        raise ConfigError(f"{option}: {given} exists and is not a directory")
    ancestor = real.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise ConfigError(f"{option}: cannot create directory {real.parent}: {ancestor} is not a directory")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=f".iicontrol-probe-{os.getpid()}-", dir=ancestor))
    except OSError as exc:
        raise ConfigError(f"{option}: cannot create directory {real.parent}: {exc.strerror}") from None
    return real


# --------------------------------------------------------------------------- one writer at a time
class DirectoryLock:
    """Advisory lock of one output folder: ``fcntl.flock`` on ``.NAME.lock`` beside it.

    The lock file holds the writer's process id and is removed on release (a waiting writer that finds its
    file unlinked opens the new one). The kernel releases the lock of a killed process.

    Args:
        path: The output folder (need not exist; its parent is created).
        wait: Block until the other writer is done (True) or refuse at once (False).
        option: Option name for messages.

    Raises:
        ConfigError: With ``wait=False`` when another process holds the lock.

    """

    def __init__(self, path: str | Path, *, wait: bool, option: str = "--out") -> None:
        self.path = Path(path)
        self.lock_path = self.path.with_name(f".{self.path.name}.lock")
        self.wait, self.option = wait, option
        self.fd: int | None = None

    def __enter__(self) -> DirectoryLock:
        import fcntl

        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.lock_path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | (0 if self.wait else fcntl.LOCK_NB))
            except BlockingIOError:
                holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
                os.close(fd)
                raise ConfigError(
                    f"{self.option}: {self.path} is being written by another iicontrol process (pid {holder}); "
                    "wait for it to finish or choose another folder"
                ) from None
            except BaseException:
                os.close(fd)
                raise
            try:
                same = os.stat(self.lock_path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)  # the holder removed the file while we waited: lock the new one
        os.ftruncate(fd, 0)
        os.pwrite(fd, str(os.getpid()).encode(), 0)
        self.fd = fd
        return self

    def __exit__(self, *exc: object) -> None:
        if self.fd is not None:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(self.lock_path)
            os.close(self.fd)
            self.fd = None


def remove_stale(path: str | Path) -> list[Path]:
    """Remove the temporaries of dead processes beside ``path`` (and earlier versions' old staging folders).

    ``.NAME.tmp-PID-*``, ``.NAME.old-PID-*`` and write probes ``.iicontrol-probe-PID-*`` go when process PID
    is gone; a folder aside of a swap that was
    cut short (``.NAME.old-*`` while ``NAME`` is missing) is renamed back first. Call it holding the lock.

    Returns:
        The entries removed.

    """
    path = Path(path)
    parent, name = path.parent, path.name
    removed: list[Path] = []
    if not parent.is_dir():
        return removed
    fresh = re.compile(rf"\.{re.escape(name)}\.(tmp|old)-(\d+)-.+")
    legacy = re.compile(rf"\.{re.escape(name)}\.(tmp|old)-[A-Za-z0-9_]{{8}}(\.[A-Za-z0-9]+)?")
    probe = re.compile(r"\.iicontrol-probe-(\d+)-.+")
    now = time.time()
    for entry in sorted(parent.iterdir()):
        match = fresh.fullmatch(entry.name) or probe.fullmatch(entry.name)
        if match:
            dead = not pid_alive(int(match.group(match.lastindex)))
        elif legacy.fullmatch(entry.name):
            dead = now - entry.lstat().st_mtime > LEGACY_TMP_AGE_S
        else:
            continue
        if not dead:
            continue
        if entry.name.startswith(f".{name}.old-") and not path.exists() and entry.is_dir():
            os.rename(entry, path)  # swap cut short between its two renames: the old unit comes back
            continue
        _remove(entry)
        removed.append(entry)
    return removed


_TEMP_FILE = re.compile(r"\..+\.tmp-(\d+)-.+")


def stale_temporary(name: str) -> bool:
    """Whether ``name`` is a temporary file ``.*.tmp-PID-*`` of a process that is gone."""
    match = _TEMP_FILE.fullmatch(name)
    return bool(match) and not pid_alive(int(match.group(1)))


def remove_stale_inside(directory: str | Path) -> list[Path]:
    """Remove temporary files ``.*.tmp-PID-*`` of dead processes inside ``directory`` (chunk folders)."""
    removed = []
    directory = Path(directory)
    if directory.is_dir():
        for entry in sorted(directory.iterdir()):
            if stale_temporary(entry.name):
                _remove(entry)
                removed.append(entry)
    return removed


def _remove(entry: Path) -> None:
    if entry.is_dir() and not entry.is_symlink():
        shutil.rmtree(entry, ignore_errors=True)
    else:
        with contextlib.suppress(FileNotFoundError):
            entry.unlink()


# --------------------------------------------------------------------------- what is there
@dataclass
class Existing:
    """An existing output folder that is the program's own.

    Attributes:
        path: The folder.
        kind: One of :data:`KINDS`.
        marker: Content of the marker, or None for an output tree of an earlier version.
        program: Relative POSIX paths of the files the program wrote there.

    """

    path: Path
    kind: str
    marker: dict[str, Any] | None
    program: set[str] = field(default_factory=set)

    @property
    def scenario(self) -> str | None:
        """Scenario the folder holds (run folders), from the marker or ``summary.json``."""
        if self.marker and isinstance(self.marker.get("scenario"), str):
            return self.marker["scenario"]
        summary = read_json(self.path / "summary.json")
        value = summary.get("scenario") if isinstance(summary, dict) else None
        return value if isinstance(value, str) else None

    def user_entries(self) -> list[str]:
        """Relative paths of the files, links and empty folders the program did not write.

        Temporary files of dead writers (:func:`stale_temporary`) are the program's leftovers, not the user's.
        """
        found: list[str] = []
        for root, dirs, files in os.walk(self.path):
            rel_root = Path(root).relative_to(self.path)
            for name in files + [d for d in dirs if Path(root, d).is_symlink()]:
                rel = (rel_root / name).as_posix()
                if rel != MARKER and rel not in self.program and not stale_temporary(name):
                    found.append(rel)
            dirs[:] = [d for d in dirs if not Path(root, d).is_symlink()]
            if not dirs and not files and rel_root != Path("."):
                found.append(rel_root.as_posix())
        return sorted(found)


def read_json(path: Path) -> Any:
    """Return the parsed JSON of ``path``, or None when it is missing, unreadable or invalid."""
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def read_marker(path: str | Path) -> dict[str, Any] | None:
    """Return the marker of folder ``path`` (None when absent or not a marker of a known kind)."""
    data = read_json(Path(path) / MARKER)
    if isinstance(data, dict) and data.get("kind") in KINDS:
        return data
    return None


def _legacy_kind(path: Path) -> str | None:
    """Kind of an output tree written by an earlier version (no marker), from its layout; else None."""
    sweep = read_json(path / "sweep.json")
    if isinstance(sweep, dict) and "fingerprint" in sweep:
        return "sweep"
    if (path / "summary.csv").is_file() and isinstance(read_json(path / "provenance.json"), dict):
        return "reproduce"
    if (path / "metrics.json").is_file() and (path / "config.toml").is_file():
        return "run"  # one variant's folder (``Result.save``)
    summary = read_json(path / "summary.json")
    if isinstance(summary, dict) and isinstance(summary.get("scenario"), str):
        if (path / "table.parquet").is_file():
            return "run"
        names = summary.get("variants") if isinstance(summary.get("variants"), dict) else {}
        if any((path / v / "metrics.json").is_file() and (path / v / "config.toml").is_file() for v in names):
            return "run"
    children = [p for p in path.iterdir() if not p.name.startswith(".") and p.name not in REPRODUCE_TOP_FILES]
    if children and all(p.is_dir() and (read_marker(p) or _legacy_kind(p) in ("run", "sweep")) for p in children):
        return "reproduce"  # a folder of run directories (``out/`` of ``iicontrol run``'s default)
    return None


def _figures(directory: Path, prefix: str) -> set[str]:
    if not directory.is_dir():
        return set()
    return {f"{prefix}{p.name}" for p in directory.iterdir() if p.is_file() and p.suffix in FIGURE_SUFFIXES}


def pattern_files(path: Path, kind: str) -> set[str]:
    """Files of ``path`` that the layout of ``kind`` names (the program's files of a folder without a list)."""
    found: set[str] = set()
    if kind == "run":
        found |= {n for n in RUN_TOP_FILES | VARIANT_FILES if (path / n).is_file()}
        found |= _figures(path / "figures", "figures/")
        for sub in sorted(p for p in path.iterdir() if p.is_dir() and not p.is_symlink() and p.name != "figures"):
            if (sub / "metrics.json").is_file():
                found |= {f"{sub.name}/{n}" for n in VARIANT_FILES if (sub / n).is_file()}
                found |= _figures(sub / "figures", f"{sub.name}/figures/")
    elif kind == "reproduce":
        found |= {n for n in REPRODUCE_TOP_FILES if (path / n).is_file()}
    elif kind == "sweep":
        found |= {n for n in ("sweep.json", "results.parquet") if (path / n).is_file()}
        chunks = path / "chunks"
        if chunks.is_dir():
            found |= {f"chunks/{p.name}" for p in chunks.iterdir() if _CHUNK.fullmatch(p.name) and p.is_file()}
    return found


def inspect(path: str | Path, option: str = "--out") -> Existing | None:
    """Return what is at ``path``: None (missing or an empty folder) or the program's own folder.

    Raises:
        ConfigError: When ``path`` is a non-empty folder that is not the program's (no marker and not the
            layout of an earlier version), or not a folder.

    """
    path = Path(path)
    if not path.exists():
        return None
    if not path.is_dir():
        raise ConfigError(f"{option}: {path} exists and is not a directory")
    if not any(path.iterdir()):
        return None
    marker = read_marker(path)
    kind = marker["kind"] if marker else _legacy_kind(path)
    if kind is None:
        raise ConfigError(
            f"{option}: {path} exists and was not written by iicontrol (no {MARKER}); it is left untouched: "
            "choose another folder or move it away"
        )
    files = marker.get("files") if marker else None
    program = set(files) if isinstance(files, dict) else pattern_files(path, kind)
    if kind == "run":  # written by ``reproduce`` after the run was published: its fingerprint and animation
        program |= {name for name in ("fingerprint.json", "flight.gif") if (path / name).is_file()}
    return Existing(path, kind, marker, program)


# --------------------------------------------------------------------------- building and publishing
@contextlib.contextmanager
def staging_directory(path: str | Path) -> Iterator[Path]:
    """Yield a fresh temporary folder ``.NAME.tmp-PID-*`` beside ``path``; removed if the block raises."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=temp_prefix(path.name), dir=path.parent))
    os.chmod(tmp, 0o777 & ~_umask())
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def carry_entry(source: Path, target: Path) -> None:
    """Hard-link ``source`` (file, link or folder, recursively) to ``target``; copy where links fail."""
    if source.is_symlink():
        os.symlink(os.readlink(source), target)
    elif source.is_dir():
        target.mkdir(parents=True, exist_ok=True)
        shutil.copystat(source, target)
        for child in sorted(source.iterdir()):
            carry_entry(child, target / child.name)
    else:
        target.parent.mkdir(parents=True, exist_ok=True)
        try:
            os.link(source, target)
        except OSError:
            shutil.copy2(source, target)


def describe_files(directory: Path, exclude: set[str] = frozenset()) -> dict[str, dict[str, Any]]:
    """Relative path -> size, SHA-256 (and Parquet rows and columns) of every file under ``directory``."""
    out: dict[str, dict[str, Any]] = {}
    for root, _dirs, files in os.walk(directory):
        for name in sorted(files):
            full = Path(root, name)
            rel = full.relative_to(directory).as_posix()
            if rel == MARKER or rel in exclude or full.is_symlink():
                continue
            entry: dict[str, Any] = {"size": full.stat().st_size, "sha256": _sha256(full)}
            if name.endswith(".parquet"):
                import pyarrow.parquet as pq

                meta = pq.read_metadata(full)
                entry["rows"] = meta.num_rows
                entry["columns"] = list(meta.schema.names)
            out[rel] = entry
    return dict(sorted(out.items()))


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_marker(directory: Path, kind: str, *, files: dict[str, Any] | None = None, **fields: Any) -> None:
    """Write the marker into ``directory`` (atomically: a temporary file renamed)."""
    if kind not in KINDS:
        raise ValueError(f"unknown output kind {kind!r}; allowed: {', '.join(KINDS)}")
    data: dict[str, Any] = {
        "kind": kind,
        "iicontrol": __version__,
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        **fields,
    }
    if files is not None:
        data["files"] = files
    text = json.dumps(data, indent=2, default=str) + "\n"
    fd, tmp = tempfile.mkstemp(prefix=temp_prefix(MARKER), dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, Path(directory) / MARKER)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def _exchange(a: Path, b: Path) -> bool:
    """Swap ``a`` and ``b`` in one step (Linux ``renameat2(RENAME_EXCHANGE)``); False where unsupported."""
    if not sys.platform.startswith("linux"):
        return False
    libc = ctypes.CDLL(None, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is None:
        return False
    at_fdcwd, rename_exchange = -100, 2
    if renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def publish(tmp: Path, path: Path) -> None:
    """Put the finished folder ``tmp`` at ``path`` in one step; the old folder is deleted afterwards.

    An existing ``path`` is exchanged with ``tmp`` atomically and the old content (now at ``tmp``) removed;
    where the exchange is unsupported the old folder is renamed aside (``.NAME.old-PID-*``) first, and a kill
    between the two renames is undone by the next :func:`remove_stale`. Call it holding the lock.
    """
    tmp, path = Path(tmp), Path(path)
    if not path.exists() or (path.is_dir() and not any(path.iterdir())):
        os.replace(tmp, path)
        return
    if _exchange(tmp, path):
        shutil.rmtree(tmp, ignore_errors=True)
        return
    aside = Path(tempfile.mkdtemp(prefix=f".{path.name}.old-{os.getpid()}-", dir=path.parent))
    os.replace(path, aside)
    os.replace(tmp, path)
    shutil.rmtree(aside, ignore_errors=True)


def verify_files(path: Path, marker: dict[str, Any]) -> str | None:
    """First difference between ``path``'s files and the list in its marker (None: every file as written)."""
    files = marker.get("files")
    if not isinstance(files, dict):
        return f"{path / MARKER} lists no files"
    for rel, entry in files.items():
        full = path / rel
        try:
            if not full.is_file():
                return f"{full} is missing"
            if full.stat().st_size != entry.get("size"):
                return f"{full} has {full.stat().st_size} bytes, {entry.get('size')} were written"
            if _sha256(full) != entry.get("sha256"):
                return f"{full} changed after it was written (SHA-256 differs)"
        except OSError as exc:
            return f"{full} is unreadable ({exc.strerror})"
    return None


def run_problem(path: Path) -> str | None:
    """Why the published run directory ``path`` is not intact (None: it is), as a reader that reuses it checks.

    Every file as the marker lists it (:func:`verify_files`); ``summary.json`` and every ``metrics.json``
    parse as JSON objects (``summary.json`` with its ``variants``); every Parquet file reads with the rows and
    columns it was written with.
    """
    marker = read_marker(path)
    if marker is None or not isinstance(marker.get("files"), dict):
        return f"no file list ({MARKER})"
    problem = verify_files(path, marker)
    if problem:
        return problem
    if "summary.json" not in marker["files"]:
        return "no summary.json"
    for rel, entry in marker["files"].items():
        if rel == "summary.json" or rel.endswith("/metrics.json"):
            data = read_json(path / rel)
            if not isinstance(data, dict) or (rel == "summary.json" and not isinstance(data.get("variants"), dict)):
                return f"{path / rel} is not a valid {Path(rel).name}"
        elif rel.endswith(".parquet"):
            import pyarrow.parquet as pq

            try:
                meta = pq.read_metadata(path / rel)
            except (OSError, ValueError) as exc:
                return f"{path / rel} is unreadable ({exc})"
            if meta.num_rows != entry.get("rows") or list(meta.schema.names) != entry.get("columns"):
                return f"{path / rel} has {meta.num_rows} rows, {entry.get('rows')} were written"
    return None


@contextlib.contextmanager
def claim_directory(path: str | Path, kind: str, *, option: str = "--out", **fields: Any) -> Iterator[Existing | None]:
    """Hold folder ``path`` for a writer that fills it in place (a sweep, a reproduction tree, a study).

    Checks the path, takes the lock without waiting, removes stale temporaries, refuses a folder that is not
    the program's or holds another kind, and creates the folder with its marker when missing (an earlier
    version's tree gets its marker now). Yields what was there before (None: new).

    Raises:
        ConfigError: For an unusable path, a folder that is not the program's, of another kind, or in use.

    """
    path = check_output_path(path, option)
    with DirectoryLock(path, wait=False, option=option):
        remove_stale(path)
        remove_stale_inside(path)
        existing = inspect(path, option)
        if existing is not None and existing.kind != kind:
            raise ConfigError(
                f"{option}: {path} holds iicontrol {existing.kind} output, not {kind} output; choose another folder"
            )
        path.mkdir(parents=True, exist_ok=True)
        if existing is None or existing.marker is None:
            write_marker(path, kind, **fields)
        yield existing
