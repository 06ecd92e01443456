"""Directional drilling (thesis chapter 8): EFFSZM plant with delays, I&I and L1 adaptive control.

Modules: :mod:`.model` (plant (8.1), C_f readings), :mod:`.adaptive_ii`
(SPEC 3.11), :mod:`.adaptive_l1` (SPEC 3.12), :mod:`.signals` (random
parameters, references), :mod:`.kernel` (compiled closed loop), :mod:`.config`
(scenario TOML), :mod:`.simulate` (one run → Result), :mod:`.scenario`,
:mod:`.figures`, :mod:`.tables`. Heavy modules are imported lazily.
"""
