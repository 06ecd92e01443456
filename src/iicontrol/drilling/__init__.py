"""Directional drilling (thesis chapter 8): EFFSZM plant with delays, I&I and L1 adaptive control.

Modules: :mod:`.model` (plant (8.1), C_f readings), :mod:`.adaptive_ii`
((8.3)-(8.13) made implementable), :mod:`.adaptive_l1` ((8.20)-(8.28)),
:mod:`.signals` (random parameters, references), :mod:`.kernel` (compiled
closed loop), :mod:`.config` (validated configuration of one variant),
:mod:`.simulate` (one run → Result), :mod:`.l1_condition` ((8.29)).
Scenario files are loaded by :mod:`iicontrol.scenarios.registry`, figures drawn
by :mod:`iicontrol.plots.drilling`; nothing here imports either.
"""

from ..compile_cache import configure_numba_cache

configure_numba_cache()  # before any compiled module of this package is imported
