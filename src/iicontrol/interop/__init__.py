"""Interfaces that users of this field expect: python-control systems and a Gymnasium environment.

* :mod:`iicontrol.interop.control`: the plant (docs/model.md, Quadrotor plant; 12-state Euler
  form) and the full compiled closed loop as :class:`control.NonlinearIOSystem` objects, for ``control.linearize``,
  ``control.input_output_response`` and interconnection with python-control systems.
* :mod:`iicontrol.interop.gym_env`: ``gymnasium.make("iicontrol/QuadrotorTrack-v0")``, a
  tracking task on the same plant (torque or attitude commands); :mod:`iicontrol.interop.vector_env`:
  its vector environment (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``), both
  stepped by the compiled batch step of :mod:`iicontrol.interop.env_kernel`.

Neither python-control nor Gymnasium is imported by ``import iicontrol.interop``; each is imported
by the submodule (or the function) that needs it, so the package imports without them.
"""

from __future__ import annotations

__all__ = ["ENV_ID"]

#: Gymnasium id of the tracking environment (registered by :mod:`iicontrol.interop.gym_env`).
ENV_ID = "iicontrol/QuadrotorTrack-v0"
