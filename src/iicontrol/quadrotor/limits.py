"""Divergence rules and run length of a quadrotor element (docs/model.md, Exit status).

A run stops at the first step point where the state or the log row is not finite, the pitch
reaches the Euler singularity limit, the position error or a commanded rotor force exceeds
its limit, or ``U'3 <= 0`` (no thrust direction, (5.41)); the checks keep this order.
"""

from __future__ import annotations

from numba import njit

from ..sim.blocks import Block, Option, Param
from ..sim.status import ExitStatus

RUN = Block(
    "run",
    "run length, seed and divergence limits (docs/model.md, Exit status)",
    params=(
        Param("duration", "s", "simulated time", default=30.0, bound="positive"),
        Param("limit_theta", "rad", "pitch limit |θ| (Euler singularity)", default=1.5533430342749532,
              bound="positive"),
        Param("limit_position_error", "m", "position-error limit", default=100.0, bound="positive"),
        Param("limit_rotor_force", "N", "commanded rotor-force limit", default=100.0, bound="positive"),
    ),
    options=(Option("seed", "element seed of every random stream (docs/model.md, Random streams)"),),
)  # fmt: skip
#: Offsets within the run parameter view.
LL = RUN.param_offsets()


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def exit_status(bad, over_force, theta, e_pos, u3, lp):
    """Exit status at a step point from the checked quantities (the first rule that fires).

    Args:
        bad: Whether a state or logged value is not finite.
        over_force: Whether a commanded rotor force exceeds ``limit_rotor_force``.
        theta: Pitch, rad.
        e_pos: Position error, m.
        u3: U'3 of (5.38), m/s².
        lp: Run parameter view (offsets :data:`LL`).

    """
    if bad:
        return ExitStatus.NON_FINITE
    if abs(theta) >= lp[LL.limit_theta]:
        return ExitStatus.PITCH_LIMIT
    if e_pos > lp[LL.limit_position_error]:
        return ExitStatus.POSITION_ERROR
    if over_force:
        return ExitStatus.ROTOR_FORCE
    if u3 <= 0.0:
        return ExitStatus.THRUST_DIRECTION
    return ExitStatus.OK
