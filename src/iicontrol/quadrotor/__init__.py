"""The quadrotor: plant, references, outer loop, inner loops and observers (thesis ch. 4-7)."""

from ..compile_cache import configure_numba_cache

configure_numba_cache()  # before any compiled module of this package is imported
