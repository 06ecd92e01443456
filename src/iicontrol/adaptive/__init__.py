"""Tools shared by the adaptive laws of both plants (projection, L1 norms)."""

from ..compile_cache import configure_numba_cache

configure_numba_cache()  # before any compiled module of this package is imported
