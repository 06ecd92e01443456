"""The thesis's experiments: one runner per kind of scenario, and ``reproduce`` (every scenario at once).

Modules:
    common: the request and outcome of a runner, simulation of variants, run directories, progress.
    variants: the default runner (every variant simulated, saved and compared).
    robustness: chapter 5 (``uncertain``, ``stability_map``, ``robustness_bound``, ``k_sensitivity``).
    observers: chapter 6 (I&I vs Luenberger observers).
    adaptive: chapter 7 (I&I adaptive vs L1 adaptive) and the L1 design condition check.
    drilling: chapter 8 (the ``C_f`` readings table).
    registry: runner name -> function.
    reproduce: every shipped scenario, the summaries and the report.
"""
