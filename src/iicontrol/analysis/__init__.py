"""Analysis tools: Theorem 5.2 (corrected), A* bisection and stability maps, parameter sweeps.

Modules:
    robustness: the corrected ultimate bound of Theorem 5.2 ((5.45)-(5.58), docs/errata.md chapter 5).
    stability: the stability criterion, ``A*`` by bisection, stability maps (thesis 5.4.2).
    sweep: parameter grids as chunked batches, local and Dask executors, resume.
"""

from __future__ import annotations

__all__ = ["robustness", "stability", "sweep"]
