"""Figures of the quadrotor (thesis chapters 5-7) and drilling (chapter 8) scenarios and of table-valued ones.

Modules (matplotlib is imported only when a figure is drawn, so importing this
package is cheap):

- :mod:`iicontrol.plots.quadrotor`: one function per figure type
  (``path_3d``, ``path_xy``, ``path_yz``, ``euler_angles``, ``control_inputs``,
  ``position_error``, ``estimation_error``, ``parameter_estimates``, ``rotor_forces``);
- :mod:`iicontrol.plots.sets`: the thesis figure sets (``chapter5_comparison``,
  ``chapter5_uncertain``, ``chapter6_observers``, ``chapter7_adaptive``);
- :mod:`iicontrol.plots.runs`: ``plot_run``, the figures of one run directory, and
  ``plot_results``, chosen columns of any runs overlaid (``Result.plot``, ``iicontrol plot``);
- :mod:`iicontrol.plots.animation`: flight videos (``animate_runs``, ``iicontrol animate``) and
  ``render_rgb_frame``, the same frame for the Gymnasium environment's ``rgb_array`` rendering;
- :mod:`iicontrol.plots.captions`: the thesis figure each figure reproduces (``caption``);
- :mod:`iicontrol.plots.maps`: ``stability_heatmap``, ``stability_boundaries``, ``tradeoff``,
  ``bound_vs_simulation``, ``k_sensitivity``;
- :mod:`iicontrol.plots.drilling`: the chapter 8 figures (``plot_drilling_comparison``,
  ``plot_drilling_run``, ``parameter_trace_figure``).

Every figure is written as PNG and SVG, atomically and deterministically. Each controller
has one colour in every figure and each run on a figure its own line style; long time series
get a second panel with the first 1.5 s (:mod:`iicontrol.plots._common`). The figures of a
set are drawn over the cores, one process per figure, with the same files as one after
another (:mod:`iicontrol.plots._parallel`).

The package draws anything with ``name``, ``config``, ``columns`` and ``metrics`` and imports
nothing of the simulators (``sim/``, ``quadrotor/``, ``drilling/``), so that
:meth:`iicontrol.sim.result.Result.plot` can call it without an import cycle.
"""

from __future__ import annotations

from typing import Any

_EXPORTS = {
    "path_3d": "quadrotor",
    "path_xy": "quadrotor",
    "path_yz": "quadrotor",
    "euler_angles": "quadrotor",
    "control_inputs": "quadrotor",
    "position_error": "quadrotor",
    "estimation_error": "quadrotor",
    "parameter_estimates": "quadrotor",
    "rotor_forces": "quadrotor",
    "chapter5_comparison": "sets",
    "chapter5_uncertain": "sets",
    "chapter6_observers": "sets",
    "chapter7_adaptive": "sets",
    "drilling_comparison": "sets",
    "draw_figures": "sets",
    "plot_run": "runs",
    "plot_results": "runs",
    "animate_runs": "animation",
    "render_rgb_frame": "animation",
    "caption": "captions",
    "stability_heatmap": "maps",
    "stability_boundaries": "maps",
    "tradeoff": "maps",
    "bound_vs_simulation": "maps",
    "k_sensitivity": "maps",
    "plot_drilling_comparison": "drilling",
    "plot_drilling_run": "drilling",
    "parameter_trace_figure": "drilling",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib

    return getattr(importlib.import_module(f"{__name__}.{module}"), name)


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
