"""Interactive 3D trajectory views of the quadrotor scenarios (plotly, bundled inline).

Optional: needs the ``plotly`` extra (``pip install iicontrol[plotly]``). The
library's JavaScript is embedded once in the report (``plotly.offline.get_plotlyjs()``),
so the view works offline; each view is a small JSON of the decimated paths
(at most :data:`MAX_POINTS` per run). 3D plots need WebGL: where the browser has
none, the page shows a note and the static ``path_3d`` figure stays the view.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from .collect import ScenarioOutput, read_timeseries

MAX_POINTS = 1500
"""Points per path in the interactive view."""

_COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf")
_COLUMNS = ("t", "x", "y", "z", "x_ref", "y_ref", "z_ref")


def plotly_js() -> str | None:
    """Return the plotly.js bundle as a string, or None when plotly is not installed."""
    try:
        from plotly.offline import get_plotlyjs
    except ImportError:
        return None
    return get_plotlyjs()


def _decimate(values: np.ndarray, n: int) -> list[float | None]:
    values = np.asarray(values, dtype=float)
    if values.size > n:
        idx = np.unique(np.linspace(0, values.size - 1, n).round().astype(int))
        values = values[idx]
    return [round(float(v), 6) if math.isfinite(v) else None for v in values]


def trajectory_figure(out: ScenarioOutput) -> dict[str, Any] | None:
    """Return plotly figure data (``data``, ``layout``) of a quadrotor scenario's paths (None: no series)."""
    if out.plant != "quadrotor":
        return None
    traces: list[dict[str, Any]] = []
    reference_done = False
    for i, variant in enumerate(out.variants):
        path = out.timeseries_path(variant)
        if path is None:
            continue
        cols = read_timeseries(path, _COLUMNS)
        if not cols or not all(c in cols for c in ("x", "y", "z")):
            continue
        if not reference_done and all(c in cols for c in ("x_ref", "y_ref", "z_ref")):
            traces.append(_trace("reference", cols, ("x_ref", "y_ref", "z_ref"), "#000000", dash="dash"))
            reference_done = True
        status = out.metrics.get(variant, {}).get("status", "ok")
        label = variant if status == "ok" else f"{variant} ({status})"
        traces.append(_trace(label, cols, ("x", "y", "z"), _COLOURS[i % len(_COLOURS)]))
    if not traces:
        return None
    layout = {
        "title": {"text": f"{out.name}: 3D path (drag to rotate)"},
        "scene": {
            "xaxis": {"title": {"text": "x [m]"}},
            "yaxis": {"title": {"text": "y [m]"}},
            "zaxis": {"title": {"text": "z [m]"}},
            "aspectmode": "data",
        },
        "margin": {"l": 0, "r": 0, "t": 40, "b": 0},
        "legend": {"x": 0, "y": 1},
        "height": 520,
    }
    return {"data": traces, "layout": layout}


def _trace(name: str, cols: dict[str, Any], keys: tuple[str, str, str], colour: str, dash: str = "solid"):
    return {
        "type": "scatter3d",
        "mode": "lines",
        "name": name,
        "x": _decimate(cols[keys[0]], MAX_POINTS),
        "y": _decimate(cols[keys[1]], MAX_POINTS),
        "z": _decimate(cols[keys[2]], MAX_POINTS),
        "line": {"color": colour, "width": 4, "dash": dash},
    }


def figure_json(figure: dict[str, Any]) -> str:
    """JSON text safe to place inside a ``<script>`` element."""
    text = json.dumps(figure, separators=(",", ":"), allow_nan=False)
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")
