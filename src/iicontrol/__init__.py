"""iicontrol: Immersion and Invariance control for quadrotor UAVs and directional drilling.

Reference implementation of the I&I attitude controller, I&I observers and I&I
adaptive control of Koesdwiady (2013), with the corrections of docs/errata.md, beside
backstepping, Luenberger and L1 adaptive baselines.

``import iicontrol`` is cheap and has no side effects: :func:`run`, :func:`run_scenario`,
:func:`list_scenarios`, :func:`load_scenario`, :func:`simulate`, :func:`make_config`,
:func:`bound`, :func:`sweep` and :func:`tune` (from :mod:`iicontrol.api`) load on first use,
and the compiled kernels' cache is set up when the first compiled module is imported
(:mod:`iicontrol.compile_cache`).
"""

from __future__ import annotations

from .version import __version__

_API = ("run", "run_scenario", "list_scenarios", "load_scenario", "simulate", "make_config", "bound", "sweep", "tune")
"""Functions of :mod:`iicontrol.api` available as ``iicontrol.<name>`` (loaded on first use)."""

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    if name in _API:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'iicontrol' has no attribute {name!r}")
