"""One table of every quantity a run writes: time-series columns and metrics, with units and thesis references.

Merged from the declarations beside the code that produces each quantity:

- quadrotor columns: the block declarations (:func:`iicontrol.quadrotor.quantities.column_quantities`);
- quadrotor metrics: :data:`iicontrol.quadrotor.simulate.METRICS`;
- drilling columns and metrics: :mod:`iicontrol.drilling.quantities`;
- the metrics and summary entries the scenario runners add (:data:`RUNNER_METRICS`, declared here
  because the runners sit above the report).

The report, ``summary.md``, ``iicontrol show`` and ``docs/quantities.md`` read it
(:func:`quantities_markdown` writes that page; ``python -m iicontrol.report.quantities
docs/quantities.md`` regenerates it). Units are SI, written as plain text (``N m``, ``m^2``);
``-`` marks a dimensionless number, a count, a flag or a text.
"""

from __future__ import annotations

import functools
import re
import sys
from collections.abc import Mapping
from pathlib import Path

from ..io import atomic_file
from ..sim.blocks import Quantity

PLANTS = ("quadrotor", "drilling")

#: Metrics and summary entries that the quadrotor scenario runners add, by the runner that writes them.
RUNNER_METRICS: dict[str, tuple[Quantity, ...]] = {
    "uncertain (ch5-uncertain-below, ch5-uncertain-above)": (
        Quantity("A_star", "-", "smallest relative amplitude A of k_r(t), I_R(t) at which the A* controller is not "
                 "stable (docs/model.md, Stability criterion and A*)", "5.4.2"),
        Quantity("amplitude", "-", "relative amplitude A of k_r(t), I_R(t) the variants ran at", "5.4.2, (5.45)"),
        Quantity("amplitude_factor", "-", "amplitude / A*", "5.4.2"),
    ),
    "stability_map (ch5-stability-map, per variant)": (
        Quantity("runs", "-", "grid points run (amplitude x frequency multiplier)"),
        Quantity("smallest_unstable_A_at_m1", "-", "smallest tested amplitude that is not stable at the default "
                 "frequencies (multiplier 1; None: every tested amplitude was stable)", "5.4.2"),
        Quantity("smallest_unstable_A_any_m", "-", "smallest tested amplitude that is not stable at any multiplier",
                 "5.4.2"),
    ),
    "robustness_bound (ch5-robustness-bound, per amplitude)": (
        Quantity("certified", "-", "Theorem 5.2 (corrected) certifies this amplitude", "Theorem 5.2"),
        Quantity("alpha_norm", "1/s", "δ1 = max ‖α‖₂ over the uncertainty box", "(5.47), (5.52)"),
        Quantity("b", "rad, rad/s (norm of e)", "corrected ultimate bound of ‖e‖, e = (η2 − η2d, η̇2 − X2)",
                 "(5.58)"),
        Quantity("limsup_e", "rad, rad/s (norm of e)", "simulated max ‖e‖₂ over the last part of the run", "(5.58)"),
    ),
    "k_sensitivity (ch5-k-sensitivity, per run)": (
        Quantity("k", "N s^2/rad^2", "rotor thrust coefficient of the plant in f_i = k Ω_i² (assumed)", "(4.14)"),
        Quantity("k_factor", "-", "k / 3.13e-5 N s^2/rad^2"),
        Quantity("d_y", "m", "yaw lever c_d/k of the mixer", "(4.15)"),
        Quantity("pos_err_max_20_30_change", "-", "relative change of pos_err_max_20_30 from the k = 3.13e-5 run"),
        Quantity("hover_rotor_speed", "rad/s", "rotor speed at hover sqrt(m g/(4 k))", "(4.14)"),
    ),
    "adaptive (ch7-adaptive)": (
        Quantity("estimates_final", "see the *_hat columns", "final estimates the control law uses, by name", "7.3"),
        Quantity("true_final", "see the *_true columns", "true values at the final time, where one exists", "7.3"),
        Quantity("estimate_err_rms_after_10", "as the estimate", "RMS of estimate − true over t >= 10 s, by name"),
        Quantity("tau_max", "N m", "largest |τ_i| over the run and the axes", "7.3"),
        Quantity("l1_condition", "-", "L1 design condition product ‖G‖_L1 L (must be < 1)", "(7.21)-(7.22)"),
        Quantity("l1_check", "-", "details of the L1 condition and whether the run stayed inside its rate set"),
        Quantity("pred_err_max", "rad/s", "largest predictor error |x̂ − x|", "(7.25)"),
    ),
}  # fmt: skip

_AXIS = re.compile(r"^(?P<base>.+)_(?P<axis>[xyz])$")


@functools.cache
def plant_table(plant: str) -> dict[str, Quantity]:
    """Return every column and metric of ``plant`` (``quadrotor`` or ``drilling``) by name.

    Raises:
        KeyError: For another plant name.

    """
    if plant == "quadrotor":
        from ..quadrotor.quantities import column_quantities
        from ..quadrotor.simulate import METRICS

        table = column_quantities()
        metrics = list(METRICS) + [q for group in RUNNER_METRICS.values() for q in group]
    elif plant == "drilling":
        from ..drilling import quantities as dq

        table = dq.column_quantities()
        metrics = list(dq.METRICS)
    else:
        raise KeyError(f"plant {plant!r}: allowed {', '.join(PLANTS)}")
    for q in metrics:
        table.setdefault(q.name, q)
    return table


def lookup(name: str, plant: str = "quadrotor") -> Quantity | None:
    """Return the quantity ``name`` of ``plant``, or None when it is not declared.

    Besides the declared names, a drilling window metric ``H_err_max_<lo>_<hi>`` (any
    ``sim.metrics_window``) and a per-axis metric split into ``<name>_x``, ``_y``, ``_z`` (the
    batch metrics tables) are found.
    """
    table = plant_table(plant if plant in PLANTS else "quadrotor")
    if name in table:
        return table[name]
    if plant == "drilling":
        from ..drilling.quantities import window_metric

        window = window_metric(name)
        if window is not None:
            return window
    axis = _AXIS.match(name)
    if axis and axis.group("base") in table:
        base = table[axis.group("base")]
        return base._replace(name=name, description=f"{base.description}, {axis.group('axis')} axis")
    return None


def unit_of(name: str, plant: str | None = "quadrotor") -> str:
    """Return the unit of ``name`` to print after a value: ``""`` for ``-``, unknown or unitless quantities.

    Args:
        name: Column or metric name.
        plant: ``quadrotor`` or ``drilling``; None: the first plant that declares ``name``.

    """
    q = None
    for candidate in (plant,) if plant is not None else PLANTS:
        q = lookup(name, candidate)
        if q is not None:
            break
    return "" if q is None or q.unit in ("", "-") else q.unit


def with_unit(text: str, unit: str) -> str:
    """Return ``text`` followed by ``unit`` (unchanged for an empty unit or a missing value ``—``)."""
    return f"{text} {unit}" if unit and text not in ("", "—") else text


def labelled(name: str, plant: str | None = "quadrotor") -> str:
    """Return a column header ``name [unit]`` (``name`` alone without a unit)."""
    unit = unit_of(name, plant)
    return f"{name} [{unit}]" if unit else name


def plant_of_config(config: Mapping[str, object]) -> str:
    """Return the plant of a resolved configuration (``config.toml``): drilling configs have ``sim.ds``."""
    scenario = config.get("scenario")
    if isinstance(scenario, Mapping) and scenario.get("plant") in PLANTS:
        return str(scenario["plant"])
    sim = config.get("sim")
    return "drilling" if isinstance(sim, Mapping) and "ds" in sim else "quadrotor"


# --------------------------------------------------------------------------- docs/quantities.md
def _cell(text: str) -> str:
    return (text or "").replace("|", "\\|")


def _rows(quantities: list[Quantity]) -> list[str]:
    lines = ["| name | unit | description | thesis |", "|---|---|---|---|"]
    for q in quantities:
        lines.append(f"| `{q.name}` | {_cell(q.unit)} | {_cell(q.description)} | {_cell(q.thesis_ref)} |")
    return lines


def quantities_markdown() -> str:
    """Return the text of ``docs/quantities.md``: every column and metric of both plants."""
    from ..drilling import quantities as dq
    from ..quadrotor.controllers.registry import ROWS
    from ..quadrotor.quantities import column_quantities
    from ..quadrotor.simulate import METRICS

    lines = [
        "# Quantities: every column and metric, with its unit",
        "",
        "Generated from the declarations in the code (`python -m iicontrol.report.quantities docs/quantities.md`);",
        "a test fails when it is out of date or when a run writes a column or metric that has no entry. Units are SI;",
        "`-` marks a dimensionless number, a count, a flag or a text. The *thesis* column gives the equation a",
        "quantity comes from and the thesis figures that plot it. The same table is written into every run",
        "directory: as field and schema metadata of `timeseries.parquet`, as `timeseries.units.csv` beside",
        "`timeseries.csv`, and as the `units` and `description` structs of `timeseries.mat`.",
        "",
        "## Quadrotor time series",
        "",
        "Columns of `timeseries.*` (docs/model.md, Run directories). Observer and sensor columns appear with an",
        "observer, disturbance columns with a disturbance, true-parameter columns for uncertain parameters.",
        "",
    ]
    every = column_quantities()
    slots = {q.name for row in ROWS for q in row.logs} | {new for row in ROWS for new, _ in row.true_columns}
    lines += _rows([q for name, q in every.items() if name not in slots])
    for row in ROWS:
        own = [every[q.name] for q in row.logs] + [every[new] for new, _ in row.true_columns]
        if own:
            lines += ["", f"Columns of `{row.name}` ({row.description}):", ""] + _rows(own)
    lines += ["", "## Quadrotor metrics", "", "Keys of `metrics.json` (docs/model.md, Quadrotor metrics).", ""]
    lines += _rows(list(METRICS))
    for runner, group in RUNNER_METRICS.items():
        lines += ["", f"Added by the runner `{runner}`:", ""] + _rows(list(group))
    lines += ["", "## Drilling time series", "", "The independent variable is the drilled distance `s` (m).", ""]
    lines += _rows(list(dq.COMMON_COLUMNS))
    for controller, columns in dq.CONTROLLER_COLUMNS.items():
        if columns:
            lines += ["", f"Columns of `{controller}`:", ""] + _rows(list(columns))
    lines += ["", "## Drilling metrics", "", "Keys of `metrics.json` (docs/model.md, Drilling metrics); the window",
              "metric is named after `sim.metrics_window` (`H_err_max_<lo>_<hi>`).", ""]  # fmt: skip
    lines += _rows(list(dq.METRICS))
    return "\n".join(lines) + "\n"


def write_quantities_doc(path: str | Path) -> Path:
    """Write :func:`quantities_markdown` to ``path`` atomically and return the path."""
    path = Path(path)
    with atomic_file(path) as fh:
        fh.write(quantities_markdown())
    return path


if __name__ == "__main__":  # python -m iicontrol.report.quantities docs/quantities.md
    write_quantities_doc(sys.argv[1] if len(sys.argv) > 1 else "docs/quantities.md")
