"""iicontrol: Immersion and Invariance control for quadrotor UAVs and directional drilling.

Reference implementation of the I&I attitude controller, I&I observers and I&I
adaptive control of Koesdwiady (2013), with the corrections of SPEC.md, beside
backstepping, Luenberger and L1 adaptive baselines.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path

__version__ = "0.1.0"

_COMPILED_SOURCES = ("quadrotor", "drilling", "adaptive", "sim", "scenarios")


def _compiled_source_fingerprint() -> str:
    """Hash of every module holding compiled code.

    Numba keys a cached function on its own file only, so a change in a callee
    module would otherwise reuse a stale kernel; one cache folder per source
    fingerprint rules that out.
    """
    root = Path(__file__).parent
    digest = hashlib.sha256()
    for entry in _COMPILED_SOURCES:
        path = root / entry
        files = sorted(path.rglob("*.py")) if path.is_dir() else [path]
        for file in files:
            digest.update(file.relative_to(root).as_posix().encode())
            digest.update(file.read_bytes())
    return digest.hexdigest()[:16]


# Compiled kernels are cached outside the checkout (DESIGN principle 4).
if "NUMBA_CACHE_DIR" not in os.environ:
    os.environ["NUMBA_CACHE_DIR"] = str(
        Path.home() / ".cache" / "iicontrol" / "numba" / f"{__version__}-{_compiled_source_fingerprint()}"
    )
if "numba" in sys.modules:  # numba read its configuration before us: tell it directly
    sys.modules["numba"].config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]


def __getattr__(name: str):
    if name in ("run", "run_scenario", "list_scenarios", "load_scenario"):
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'iicontrol' has no attribute {name!r}")
