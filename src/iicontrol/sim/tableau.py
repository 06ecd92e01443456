"""Explicit Runge-Kutta Butcher tableaus that check their own order conditions.

Each scheme declares its order; :meth:`Tableau.check` verifies the row-sum
condition ``c_i = Σ_j a_ij`` and the order conditions up to the declared order
(order 4: the eight conditions of Butcher's trees up to four nodes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError


@dataclass(frozen=True)
class Tableau:
    """An explicit Runge-Kutta scheme.

    Attributes:
        name: Scheme name (``rk4``, ``heun``, ``euler``).
        a: Stage matrix, shape (s, s), strictly lower triangular.
        b: Weights, shape (s,).
        c: Nodes, shape (s,).
        order: Declared order of accuracy.

    """

    name: str
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    order: int

    @property
    def stages(self) -> int:
        """Number of stages s."""
        return len(self.b)

    def order_residuals(self) -> dict[str, float]:
        """Residuals of the row-sum and order conditions up to the declared order."""
        a, b, c = self.a, self.b, self.c
        res = {
            "row_sum": float(np.max(np.abs(a.sum(axis=1) - c))),
            "explicit": float(np.max(np.abs(np.triu(a)))),
        }
        res["order1"] = abs(b.sum() - 1.0)
        if self.order >= 2:
            res["order2"] = abs(b @ c - 1 / 2)
        if self.order >= 3:
            res["order3a"] = abs(b @ c**2 - 1 / 3)
            res["order3b"] = abs(b @ a @ c - 1 / 6)
        if self.order >= 4:
            res["order4a"] = abs(b @ c**3 - 1 / 4)
            res["order4b"] = abs((b * c) @ a @ c - 1 / 8)
            res["order4c"] = abs(b @ a @ c**2 - 1 / 12)
            res["order4d"] = abs(b @ a @ a @ c - 1 / 24)
        return res

    def check(self, tol: float = 1e-14) -> Tableau:
        """Return self if every order condition holds to ``tol``; raise otherwise."""
        bad = {k: v for k, v in self.order_residuals().items() if v > tol}
        if bad:
            raise AssertionError(f"tableau {self.name} violates {bad}")
        return self


TABLEAUS: dict[str, Tableau] = {
    "euler": Tableau("euler", np.zeros((1, 1)), np.array([1.0]), np.array([0.0]), 1),
    "heun": Tableau(
        "heun", np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([0.5, 0.5]), np.array([0.0, 1.0]), 2
    ),
    "rk4": Tableau(
        "rk4",
        np.array([[0, 0, 0, 0], [0.5, 0, 0, 0], [0, 0.5, 0, 0], [0, 0, 1.0, 0]], dtype=np.float64),
        np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6]),
        np.array([0.0, 0.5, 0.5, 1.0]),
        4,
    ),
}


def get_tableau(name: str) -> Tableau:
    """Look up a scheme by name; ConfigError names the allowed ones."""
    try:
        return TABLEAUS[name]
    except KeyError:
        raise ConfigError(
            f"sim.integrator: unknown scheme {name!r}; allowed: {', '.join(TABLEAUS)}"
        ) from None
