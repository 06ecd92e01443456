"""Generic simulation tools: tableaus, the closed-loop engine, delay history, results."""

from ..compile_cache import configure_numba_cache

configure_numba_cache()  # before any compiled module of this package is imported
