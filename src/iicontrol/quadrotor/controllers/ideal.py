"""The ideal inner loop (``ideal``): the attitude follows its command exactly (docs/model.md, Ideal inner loop).

``η2 := η2d`` at every instant, so the outer loop's thrust acts along J1(η2d) e3 and the
attitude and body rates of the plant are frozen. It isolates the outer loop (5.33)-(5.43)
from any inner-loop dynamics. No torque, no states, no gains.
"""

from __future__ import annotations

from numba import njit

from ...sim.blocks import Param, Quantity
from .interface import ZERO3, ZERO_AUX

GAINS: tuple[Param, ...] = ()
STATES: tuple[Quantity, ...] = ()
LOGS: tuple[Quantity, ...] = ()


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def output(g, nom, xc, dxc, att):
    """Engine hook: no torque (the engine freezes the attitude instead)."""
    return ZERO3, ZERO_AUX
