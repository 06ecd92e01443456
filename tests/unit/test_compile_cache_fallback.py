"""An unusable cache folder sends the compiled kernels to a private temporary folder, never into the package.

CI runs as root, so ``chmod`` cannot make a folder unwritable: the tests put a file where the
folder should be.
"""

from __future__ import annotations

import os
import stat
import subprocess
import sys
from pathlib import Path

from iicontrol import compile_cache

PACKAGE = Path(compile_cache.__file__).resolve().parent


def test_a_writable_folder_is_used_as_it_is(tmp_path: Path) -> None:
    wanted = tmp_path / "cache" / "numba"
    assert compile_cache.writable_folder(wanted, "numba") == wanted and wanted.is_dir()


def test_a_file_in_the_way_gives_a_private_temporary_folder(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("TMPDIR", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    monkeypatch.setattr(compile_cache.tempfile, "tempdir", None)  # re-read TMPDIR
    blocker = tmp_path / "home-cache"
    blocker.write_text("a file, not a folder")
    got = compile_cache.writable_folder(blocker / "iicontrol" / "numba", "numba/x")
    private = tmp_path / "tmp" / f"iicontrol-{os.getuid()}"
    assert got == private / "numba" / "x" and got.is_dir()
    assert stat.S_IMODE(private.stat().st_mode) == 0o700
    assert blocker.read_text() == "a file, not a folder"


def test_a_shared_temporary_folder_is_not_trusted(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    monkeypatch.setattr(compile_cache.tempfile, "tempdir", None)
    shared = tmp_path / f"iicontrol-{os.getuid()}"
    shared.mkdir()
    shared.chmod(0o777)  # others could plant pickled kernels here
    blocker = tmp_path / "file"
    blocker.write_text("")
    got = compile_cache.writable_folder(blocker / "numba", "numba")
    assert got.parent == tmp_path and got.name.startswith("iicontrol-") and got != shared
    assert not (shared / "numba").exists()


def test_numba_caches_outside_the_package_when_the_home_cache_is_a_file(tmp_path: Path) -> None:
    home = tmp_path / "home"
    home.mkdir()
    (home / ".cache").write_text("not a folder")
    temporary = tmp_path / "tmp"
    temporary.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(HOME=str(home), TMPDIR=str(temporary))
    code = (
        "import numba, iicontrol.sim.history as h; "
        "print(numba.config.CACHE_DIR); print(h.hermite._cache._cache_path)"
    )  # importing compiles nothing: the cache path is fixed when the function is declared
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    cache_dir, kernel_path = (Path(line) for line in out.stdout.split())
    assert cache_dir.is_relative_to(temporary) and kernel_path.is_relative_to(cache_dir)
    assert not kernel_path.resolve().is_relative_to(PACKAGE)
    assert (home / ".cache").read_text() == "not a folder"
