"""Where each block lives in the compiled closed-loop vectors, derived from the block list.

The quadrotor closed loop is one joint state advanced by one integrator (docs/model.md,
Closed-loop wiring). Its blocks (:data:`BLOCKS`) declare their states, parameter records,
integer options and log columns beside their laws (:class:`~iicontrol.sim.blocks.Block`);
this module lays them out one after the other and nothing else:

* :data:`S`: start of each block in the joint state (``S.PLANT``, ``S.TD``, ``S.CTRL``,
  ``S.OBS``), :data:`STATE_SIZE`;
* :data:`P`: start of each block's parameter view in the parameter vector (``prm[P.outer:]``
  is what the outer loop's law reads, with its own offsets), :data:`PARAM_SIZE`;
* :data:`O`: each integer option (``opt[O.controller]``), :data:`OPT_SIZE`;
* :data:`C`: each log column (``log[C.tau_p]``), :data:`COLUMNS`, :data:`LOG_SIZE`;
* :data:`M`: each in-loop metric accumulator, :data:`METRIC_SIZE`.

They are NamedTuples of ints, so compiled code reads them as constants. The joint state
keeps plant, differentiator and controller first and the observer last: the step loop
integrates only the blocks in use.
"""

from __future__ import annotations

from ..sim.blocks import Block, Quantity, index
from .actuation import ACTUATION
from .controllers.registry import CONTROLLER, LOG_SLOTS, ROWS
from .differentiator import DIFFERENTIATOR
from .limits import RUN
from .model import PLANT, X
from .observers import OBSERVER
from .params import NOMINAL
from .position import OUTER
from .references import ATTITUDE_REFERENCE, REFERENCE
from .sensor import SENSOR
from .uncertainty import DISTURBANCE, UNCERTAINTY
from .wind import WIND

#: Every block of the closed loop, in layout order.
BLOCKS: tuple[Block, ...] = (
    PLANT,
    DIFFERENTIATOR,
    CONTROLLER,
    OBSERVER,
    REFERENCE,
    ATTITUDE_REFERENCE,
    OUTER,
    ACTUATION,
    SENSOR,
    DISTURBANCE,
    WIND,
    UNCERTAINTY,
    NOMINAL,
    RUN,
)
_STATE_KEYS = {"plant": "PLANT", "differentiator": "TD", "controller": "CTRL", "observer": "OBS"}

# --------------------------------------------------------------------------- joint state
_STATE_FIELDS = [(_STATE_KEYS[b.name], b.n_states) for b in BLOCKS if b.n_states]
#: Start of each block in the joint state.
S = index("StateIndex", _STATE_FIELDS)
STATE_SIZE = sum(n for _, n in _STATE_FIELDS)
CTRL_SIZE = CONTROLLER.n_states
OBS_SIZE = OBSERVER.n_states
TD_SIZE = DIFFERENTIATOR.n_states
PLANT_SIZE = PLANT.n_states
#: Plant sub-blocks: position, velocity, attitude (Euler 3 or quaternion 4), body rates.
POS = S.PLANT + X.x
VEL = S.PLANT + X.vx
ATT = S.PLANT + X.att0
RATE = S.PLANT + X.p
TD = S.TD
CTRL = S.CTRL
OBS = S.OBS

# --------------------------------------------------------------------------- parameters and options
#: Start of each block's parameter view.
P = index("ParamIndex", ((b.name, b.n_params) for b in BLOCKS))
PARAM_SIZE = sum(b.n_params for b in BLOCKS)
#: Each integer option.
O = index("OptionIndex", ((o.name, o.size) for b in BLOCKS for o in b.options))  # noqa: E741
OPT_SIZE = sum(b.n_options for b in BLOCKS)

# --------------------------------------------------------------------------- logged columns
#: Every log column with its unit and description, in row order (``t`` first).
LOG_QUANTITIES: tuple[Quantity, ...] = (Quantity("t", "s", "time"),) + tuple(q for b in BLOCKS for q in b.logs)
COLUMNS: tuple[str, ...] = tuple(q.name for q in LOG_QUANTITIES)
#: Each log column.
C = index("ColumnIndex", ((name, 1) for name in COLUMNS))
LOG_SIZE = len(COLUMNS)
N_CTRL_LOG = LOG_SLOTS
#: Block of each log column (for filtering the output columns).
COLUMN_BLOCK: dict[str, str] = {"t": "time"} | {q.name: b.name for b in BLOCKS for q in b.logs}
#: Names of the controller log slots, per controller (unlisted slots are dropped).
CONTROLLER_LOG_NAMES: dict[str, tuple[str, ...]] = {r.name: r.log_names for r in ROWS}

# --------------------------------------------------------------------------- in-loop metrics
#: Accumulators of the in-loop metrics (docs/model.md, Metrics), in slot order.
METRIC_ACCUMULATORS: tuple[Quantity, ...] = (
    Quantity("pos_err_sq_int", "m^2 s", "∫ |η1d − η1|² dt (trapezoid rule)"),
    Quantity("pos_err_sq_int_after_10", "m^2 s", "∫ |η1d − η1|² dt over t >= 10 s"),
    Quantity("pos_err_max_20_30", "m", "max |η1d − η1| over 20 s <= t <= 30 s (−1: none)"),
    Quantity("att_err_sq_int", "rad^2 s", "∫ |η2d − η2|² dt"),
    Quantity("effort_tau", "N^2 m^2 s", "∫ |τ|² dt"),
    Quantity("effort_thrust", "N^2 s", "∫ u_T² dt"),
    Quantity("tv_tau", "N m", "total variation Σ |Δτ| of the applied torque"),
    Quantity("rotor_force_min", "N", "smallest commanded rotor force"),
    Quantity("rotor_force_max", "N", "largest commanded rotor force"),
    Quantity("clipped_steps", "-", "step points with a clipped rotor force"),
    Quantity("vel_n", "-", "samples of the velocity-estimate error (t >= 5 s)"),
    Quantity("vel_mean_x", "m/s", "running mean of the velocity-estimate error, x"),
    Quantity("vel_mean_y", "m/s", "running mean of the velocity-estimate error, y"),
    Quantity("vel_mean_z", "m/s", "running mean of the velocity-estimate error, z"),
    Quantity("vel_m2_x", "m^2/s^2", "running sum of squared deviations of the velocity-estimate error, x"),
    Quantity("vel_m2_y", "m^2/s^2", "running sum of squared deviations of the velocity-estimate error, y"),
    Quantity("vel_m2_z", "m^2/s^2", "running sum of squared deviations of the velocity-estimate error, z"),
    Quantity("pos_err_max_last_10", "m", "max |η1d − η1| over the last 10 s"),
    Quantity("att_err_max_last_10", "rad", "max |η2d − η2| over the last 10 s"),
    Quantity("pos_err_max", "m", "max |η1d − η1|"),
    Quantity("t_end", "s", "time of the last step point"),
    Quantity("status", "-", "exit status code (iicontrol.sim.status.ExitStatus)"),
    Quantity("diverged_at", "s", "time of divergence (NaN: none)"),
    Quantity("steps", "-", "index of the last step point"),
    Quantity("rows", "-", "time-series rows written"),
    Quantity("att_err_max", "rad", "max |η2d − η2|"),
)
#: Each metric accumulator.
M = index("MetricIndex", ((q.name, 1) for q in METRIC_ACCUMULATORS))
METRIC_SIZE = len(METRIC_ACCUMULATORS)
