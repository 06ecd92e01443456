"""Constraints of a tuning that need no simulation: the velocity observers' settling time.

The observers' estimation error obeys linear dynamics when the model is exact
(docs/model.md, Velocity observers): the I&I observer's ``ż = −(λ + κ) z`` (F12), the
Luenberger observer's ``ė = (A − LC) e`` per axis with ``A − LC`` of characteristic
polynomial ``(s + p1)(s + p2)`` (F13), ``κ = k_t/m``. The *2 % settling time* is the last time
at which the velocity error after an initial velocity error ``v0`` (position error zero) is
larger than ``0.02 |v0|``: ``ln(50)/(λ + κ)`` for the I&I observer, from the matrix exponential
on a fine time grid for the Luenberger observer.
"""

from __future__ import annotations

import math

import numpy as np

SETTLING_BAND = 0.02
CONSTRAINTS = ("observer_settling_time",)
"""Names accepted by ``--max`` (quantity <= limit)."""


def ii_settling_time(lambda_: float, kappa: float) -> float:
    """2 % settling time of the I&I observer's error ``z0 e^(−(λ + κ)t)``, s."""
    return math.log(1.0 / SETTLING_BAND) / (lambda_ + kappa)


def luenberger_settling_time(p1: float, p2: float, kappa: float) -> float:
    """2 % settling time of the Luenberger observer's velocity error, initial state ``(0, v0)``, s.

    Args:
        p1: First pole magnitude (eigenvalue ``−p1``), 1/s.
        p2: Second pole magnitude, 1/s.
        kappa: ``k_t/m`` of the observer's model, 1/s.

    """
    from ...quadrotor.observers import luenberger_gains

    l1, l2 = luenberger_gains(p1, p2, kappa)
    closed = np.array([[-l1, 1.0], [-l2, -kappa]])
    slow = min(p1, p2)
    t = np.linspace(0.0, 12.0 / slow, 24001)
    eig, vec = np.linalg.eig(closed)
    coef = np.linalg.solve(vec, np.array([0.0, 1.0]))
    velocity = np.real((vec[1] * coef)[None, :] * np.exp(np.outer(t, eig))).sum(axis=1)
    outside = np.nonzero(np.abs(velocity) > SETTLING_BAND)[0]
    return 0.0 if outside.size == 0 else float(t[min(outside[-1] + 1, t.size - 1)])


def observer_settling_time(cfg) -> float:
    """2 % settling time of the configuration's observer (``observer.kind`` ``ii`` or ``luenberger``), s.

    Raises:
        ConfigError: When the configuration has no observer.

    """
    from ...errors import ConfigError

    obs = cfg.observer
    nominal = cfg.plant.params()._replace(**cfg.inner.nominal)
    kappa = (nominal.k_t if obs.k_t is None else obs.k_t) / nominal.m
    if obs.kind == "ii":
        return ii_settling_time(float(np.mean(obs.lambda_)), kappa)
    if obs.kind == "luenberger":
        return luenberger_settling_time(float(obs.poles[0]), float(obs.poles[1]), kappa)
    raise ConfigError("--max observer_settling_time: the configuration has no observer (observer.kind = none)")
