"""iicontrol: Immersion and Invariance control for quadrotor UAVs and directional drilling.

Reference implementation of the I&I attitude controller, I&I observers and I&I
adaptive control of Koesdwiady (2013), with the corrections of SPEC.md, beside
backstepping, Luenberger and L1 adaptive baselines.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__version__ = "0.1.0"

# Compiled kernels are cached outside the checkout (DESIGN principle 4).
os.environ.setdefault("NUMBA_CACHE_DIR", str(Path.home() / ".cache" / "iicontrol" / "numba"))
if "numba" in sys.modules:  # numba read its configuration before us: tell it directly
    sys.modules["numba"].config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]


def __getattr__(name: str):
    if name in ("run", "run_scenario", "list_scenarios", "load_scenario"):
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'iicontrol' has no attribute {name!r}")
