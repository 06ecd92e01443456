"""The chapter 5 robustness claims at each controller's tuned gains (the "each tuned" step of ``reproduce``).

The gains tuned on ``ch5-nominal`` (:mod:`iicontrol.experiments.tuning`) are taken to the uncertain
scenarios, on the held-out seed:

- ``ch5-uncertain-below`` / ``ch5-uncertain-above``: ``A*`` is searched again (docs/model.md, Stability
  criterion and A*; the scenario's ``[uncertain]`` settings) for the tuned ``a_star_controller``, and both
  tuned controllers run at ``amplitude_factor · A*``; written as ``<scenario>-tuned``;
- ``ch5-stability-map``: the map's whole amplitude × frequency grid at each tuned controller's gains:
  the number of stable points and the smallest unstable amplitude at the default frequencies
  (multiplier 1; None: stable up to the map's largest amplitude), read off the grid exactly as for the
  thesis gains; written as ``ch5-stability-map-tuned`` (``stable``, ``smallest_unstable_A_at_m1`` per
  variant).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from ..io import staged_output, write_json
from ..scenarios.registry import load_scenario

UNCERTAIN = ("ch5-uncertain-below", "ch5-uncertain-above")
MAP = "ch5-stability-map"
CONTROLLERS = ("ii", "backstepping")


def uncertain_tuned(name: str, tuned: Mapping[str, dict[str, Any]], seed_offset: int) -> tuple[dict, dict]:
    """Run ``name`` at the tuned gains: ``A*`` of the tuned reference controller, both at the scenario's factor.

    Args:
        name: ``ch5-uncertain-below`` or ``ch5-uncertain-above``.
        tuned: Variant -> overrides of its tuned gains.
        seed_offset: Added to the scenario's seed (the held-out seed).

    Returns:
        ``(results, summary_extra)``: variant -> Result, and ``A_star``, ``amplitude``, ``amplitude_factor``.

    """
    from ..analysis.stability import find_a_star, uncertainty_overrides, vary
    from ..quadrotor.simulate import simulate

    scn = load_scenario(name)
    opts = scn.options()
    configs = {}
    for v in CONTROLLERS:
        seed = int(scn.resolve(v).get("sim", {}).get("seed", 0)) + seed_offset
        configs[v] = scn.validate(v, {**tuned[v], "sim.seed": seed})
    ref = opts.a_star_controller
    search = find_a_star(
        configs.get(ref, configs["backstepping"]), controller=ref, a_min=opts.a_min, a_max=opts.a_max,
        rel_tol=opts.rel_tol, coarse=opts.coarse, per_round=opts.per_round,
    )  # fmt: skip
    a_star = search.a_star
    amplitude = opts.fallback if a_star is None else opts.amplitude_factor * a_star
    runs = [vary(c, uncertainty_overrides(c, amplitude)) for c in configs.values()]
    results = dict(zip(configs, simulate(runs, list(configs)), strict=True))
    extra = {"A_star": a_star, "amplitude": amplitude, "amplitude_factor": opts.amplitude_factor,
             "a_star_controller": ref}  # fmt: skip
    for res in results.values():
        res.metrics.update(extra)
    return results, extra


def map_tuned(tuned: Mapping[str, dict[str, Any]], seed_offset: int) -> dict[str, dict[str, Any]]:
    """Run the stability map's grid at each controller's tuned gains: stable-point count, boundary at m = 1.

    Every point of the map's amplitude × frequency-multiplier grid (the scenario's
    ``[stability_map]`` settings) is run at the tuned gains on the held-out seed, as the map itself
    is run at the thesis gains, so both columns of the report count the same grid.

    Returns:
        Variant -> ``runs``, ``stable`` (number of stable grid points), ``smallest_unstable_A_at_m1``
        and ``smallest_unstable_A_any_m`` (None: every tested amplitude was stable).

    """
    import numpy as np

    from ..analysis.stability import map_counts, stability_map

    scn = load_scenario(MAP)
    opts = scn.options()
    configs = {}
    for v in CONTROLLERS:
        seed = int(scn.resolve(v).get("sim", {}).get("seed", 0)) + seed_offset
        configs[v] = scn.validate(v, {**tuned[v], "sim.seed": seed})
    amplitudes = np.geomspace(opts.amplitude_min, opts.amplitude_max, opts.n_amplitudes).tolist()
    table = stability_map(configs, amplitudes=amplitudes, multipliers=list(opts.frequency_multipliers))
    counts = map_counts(table)
    return {v: {"status": "ok", **counts[v]} for v in CONTROLLERS}


def write_robustness(out: Path, tuned: Mapping[str, dict[str, Any]], seed_offset: int, fmt: str,
                     chosen: set[str]) -> dict[str, Any]:  # fmt: skip
    """Write ``<scenario>-tuned`` for the robustness scenarios in ``chosen``; return what ``tuning.json`` records."""
    from .common import summarise

    record: dict[str, Any] = {}
    for name in UNCERTAIN:
        if name not in chosen:
            continue
        results, extra = uncertain_tuned(name, tuned, seed_offset)
        summary = summarise(f"{name}-tuned", results, {**extra, "tuned_from": "ch5-nominal"})
        with staged_output(out / f"{name}-tuned") as tmp:
            for v, res in results.items():
                res.config.setdefault("scenario", {})["name"] = f"{name}-tuned"
                res.write_into(tmp / v, fmt=fmt)
            write_json(tmp / "summary.json", summary)
        record[name] = {**extra, "status": {v: r.metrics["status"] for v, r in results.items()}}
    if MAP in chosen:
        per_variant = map_tuned(tuned, seed_offset)
        with staged_output(out / f"{MAP}-tuned") as tmp:
            write_json(tmp / "summary.json", {"scenario": f"{MAP}-tuned", "variants": per_variant,
                                              "tuned_from": "ch5-nominal"})  # fmt: skip
        record[MAP] = per_variant
    return record


def doubled_robustness(tuned: Mapping[str, dict[str, Any]], seed_offset: int, chosen: set[str]) -> dict[str, Any]:
    """Return the same quantities at the doubled budget's gains (recorded in ``tuning.json`` only).

    The report reads them from there to say whether each each-tuned verdict survives a doubled
    budget (:mod:`iicontrol.report.each_tuned`): per uncertain scenario its ``A_star``, ``amplitude``
    and every variant's ``metrics``; for the map, :func:`map_tuned`'s record.
    """
    record: dict[str, Any] = {}
    for name in UNCERTAIN:
        if name in chosen:
            results, extra = uncertain_tuned(name, tuned, seed_offset)
            record[name] = {**extra, "status": {v: r.metrics["status"] for v, r in results.items()},
                            "metrics": {v: r.metrics for v, r in results.items()}}  # fmt: skip
    if MAP in chosen:
        record[MAP] = map_tuned(tuned, seed_offset)
    return record
