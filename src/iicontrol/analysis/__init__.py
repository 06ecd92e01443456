"""Analysis tools: Theorem 5.2 (corrected), A* bisection and stability maps, parameter sweeps.

Modules:
    robustness: the corrected ultimate bound of Theorem 5.2 (SPEC §1, (5.45)-(5.58)).
    stability: the SPEC 6.16 stability criterion, ``A*`` by bisection, stability maps.
    sweep: grids of SPEC 6.15, chunked batches, local and Dask executors, resume.
"""

from __future__ import annotations

__all__ = ["robustness", "stability", "sweep"]
