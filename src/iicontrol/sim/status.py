"""Exit status of a simulated element: one enum, a message per member, shared by every engine.

A run whose physics fails (docs/model.md, Exit status) stops that batch element with one of
these codes and keeps its data up to that point. The integer values are written to metrics
files and returned by compiled kernels (numba compares an ``IntEnum`` member like an
``int``), so they never change:

====  ====================  =============================================================
code  member                used by
====  ====================  =============================================================
0     ``OK``                every engine: ran to the end
1     ``NON_FINITE``        every engine: a state or logged value is NaN or infinite
2     ``PITCH_LIMIT``       quadrotor: ``|θ|`` reached the Euler singularity limit
3     ``POSITION_ERROR``    quadrotor: position error above the limit
4     ``ROTOR_FORCE``       quadrotor: a commanded rotor force above the limit
5     ``THRUST_DIRECTION``  quadrotor: ``U'3 <= 0``, no thrust direction (5.41)
6     ``STATE_BOUND``       environments: the state left the observation box
7     ``TRACKING``          drilling: tracking error above the limit
8     ``SINGULAR``          drilling: the C_f formula reached its singularity
====  ====================  =============================================================

Messages may hold ``str.format`` fields that the engine fills in (:meth:`ExitStatus.describe`).
"""

from __future__ import annotations

from enum import IntEnum


class ExitStatus(IntEnum):
    """Why a batch element stopped (``OK``: it reached the end)."""

    OK = 0
    NON_FINITE = 1
    PITCH_LIMIT = 2
    POSITION_ERROR = 3
    ROTOR_FORCE = 4
    THRUST_DIRECTION = 5
    STATE_BOUND = 6
    TRACKING = 7
    SINGULAR = 8

    @property
    def message(self) -> str | None:
        """The reason as a sentence template (``None`` for ``OK``)."""
        return _MESSAGES[self]

    def describe(self, **context: object) -> str | None:
        """Return the reason with the template fields filled from ``context`` (``None`` for ``OK``)."""
        text = _MESSAGES[self]
        return None if text is None else text.format(**context)


_MESSAGES: dict[ExitStatus, str | None] = {
    ExitStatus.OK: None,
    ExitStatus.NON_FINITE: "non-finite state",
    ExitStatus.PITCH_LIMIT: "pitch |theta| >= limit (Euler singularity)",
    ExitStatus.POSITION_ERROR: "position error exceeds limit",
    ExitStatus.ROTOR_FORCE: "rotor force exceeds limit",
    ExitStatus.THRUST_DIRECTION: "commanded U'3 <= 0 (thrust direction cannot be extracted, (5.41))",
    ExitStatus.STATE_BOUND: "state bound exceeded (velocity error or body rate outside the observation box)",
    ExitStatus.TRACKING: "|H - H_ref| > {limit:g} m",
    ExitStatus.SINGULAR: "C_f singularity of the {cf!r} reading: K_anis reached {ks} (|C_f| > {thr:g} "
    "or the sign of its denominator changed)",
}
