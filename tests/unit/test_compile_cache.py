"""``import iicontrol`` has no side effects; the compiled kernels' cache is keyed by version and sources."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from iicontrol import compile_cache


def test_import_iicontrol_touches_no_environment_and_no_numba() -> None:
    code = (
        "import os, sys; before = dict(os.environ); import iicontrol, iicontrol.api, iicontrol.cli; "
        "print(dict(os.environ) == before, 'numba' in sys.modules, 'pandas' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "False", "False"]


def test_a_compiled_subpackage_sets_numba_cache_dir_without_the_environment() -> None:
    code = (
        "import os, sys; import iicontrol.sim.tableau, numba; from iicontrol import compile_cache as c; "
        "print('NUMBA_CACHE_DIR' in os.environ, numba.config.CACHE_DIR == str(c.cache_dir()))"
    )
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env)
    assert out.stdout.split() == ["False", "True"]


def test_the_fingerprint_is_hashed_once_per_set_of_file_stamps(tmp_path: Path, monkeypatch) -> None:
    first = compile_cache.source_fingerprint(tmp_path)
    index = json.loads((tmp_path / compile_cache.INDEX_FILE).read_text())
    assert list(index.values()) == [first] and len(first) == 16

    def no_hashing(*_args):
        raise AssertionError("sources hashed again although their stamps did not change")

    monkeypatch.setattr(compile_cache, "_content_hash", no_hashing)
    assert compile_cache.source_fingerprint(tmp_path) == first
    assert compile_cache.cache_dir(tmp_path) == tmp_path / "numba" / f"{compile_cache.__version__}-{first}"


def test_an_unwritable_cache_folder_only_costs_the_hashing(tmp_path: Path) -> None:
    blocked = tmp_path / "file"
    blocked.write_text("not a folder")
    assert compile_cache.source_fingerprint(blocked) == compile_cache.source_fingerprint(tmp_path)


@pytest.mark.parametrize("package", compile_cache.COMPILED_PACKAGES)
def test_every_compiled_subpackage_is_fingerprinted(package: str) -> None:
    root = Path(compile_cache.__file__).parent
    assert any(p.is_relative_to(root / package) for p in compile_cache.compiled_sources())
