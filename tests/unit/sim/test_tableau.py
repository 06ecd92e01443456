"""Butcher tableaus and the shared RK stage routines: order conditions, stability, empirical order against expm."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import expm

from iicontrol.errors import ConfigError
from iicontrol.sim.rk import combine, stage_state
from iicontrol.sim.tableau import TABLEAUS, get_tableau

ORDERS = {"euler": 1, "heun": 2, "rk4": 4}


@pytest.mark.parametrize("name", sorted(TABLEAUS))
def test_tableau_invariants(name):
    tab = get_tableau(name).check()
    assert tab.order == ORDERS[name]
    a, b, c = tab.a, tab.b, tab.c
    assert a.shape == (tab.stages, tab.stages)
    assert np.all(np.triu(a) == 0.0)  # explicit
    np.testing.assert_allclose(a.sum(axis=1), c, atol=1e-15)  # row-sum condition
    assert b.sum() == pytest.approx(1.0, abs=1e-15)
    assert c[0] == 0.0


@pytest.mark.parametrize("name", sorted(TABLEAUS))
def test_stability_polynomial_is_the_truncated_exponential(name):
    """R(z) = 1 + z bᵀ(I − zA)⁻¹1 equals Σ_{k≤p} z^k/k! for an explicit scheme with s = p stages."""
    tab = get_tableau(name)
    for z in (-0.7, 0.3, -2.0 + 1.0j, 0.5j):
        r = 1 + z * tab.b @ np.linalg.solve(np.eye(tab.stages) - z * tab.a, np.ones(tab.stages))
        taylor = sum(z**k / math.factorial(k) for k in range(tab.order + 1))
        assert abs(r - taylor) < 1e-14


def test_broken_tableau_is_rejected():
    rk4 = get_tableau("rk4")
    broken = replace(rk4, b=np.array([1 / 6, 1 / 3, 1 / 3, 1 / 6 + 1e-6]))
    with pytest.raises(AssertionError, match="order1"):
        broken.check()
    wrong_nodes = replace(rk4, c=np.array([0.0, 0.5, 0.4, 1.0]))
    with pytest.raises(AssertionError, match="row_sum"):
        wrong_nodes.check()


def test_unknown_scheme_names_the_field():
    with pytest.raises(
        ConfigError, match=r"sim\.integrator: unknown scheme 'rk5'; allowed: euler, heun, rk4"
    ):
        get_tableau("rk5")


def _integrate(tab, a_mat: np.ndarray, y0: np.ndarray, t_end: float, n: int) -> np.ndarray:
    """Fixed-step integration of y' = Ay with the engines' compiled stage routines (iicontrol.sim.rk)."""
    h = t_end / n
    y = y0.copy()
    k = np.zeros((tab.stages, y0.size))
    acc = np.zeros(y0.size)
    for _ in range(n):
        k[0] = a_mat @ y
        for s in range(1, tab.stages):
            stage_state(y, k, tab.a, s, h, y.size, acc)
            k[s] = a_mat @ acc
        combine(y, k, tab.b, h, y.size, acc)
    return y


@pytest.mark.parametrize("name", sorted(TABLEAUS))
def test_stage_routines_keep_their_summation_order_and_leave_unused_components(name):
    """X_s = x + h (Σ_j a_sj k_j), j in order, over the first n components; the rest untouched."""
    tab = get_tableau(name)
    rng = np.random.default_rng(3)
    x, k, h, n = rng.normal(size=7), rng.normal(size=(tab.stages, 7)), 1e-3, 5
    for s in range(1, tab.stages):
        acc = np.full(7, 42.0)
        stage_state(x, k, tab.a, s, h, n, acc)
        for i in range(n):
            total = 0.0
            for j in range(s):
                total += tab.a[s, j] * k[j, i]
            assert acc[i] == x[i] + h * total
        assert np.all(acc[n:] == 42.0)
    y = x.copy()
    combine(y, k, tab.b, h, n, np.zeros(7))
    for i in range(n):
        total = 0.0
        for j in range(tab.stages):
            total += tab.b[j] * k[j, i]
        assert y[i] == x[i] + h * total
    assert np.all(y[n:] == x[n:])


@pytest.mark.parametrize("name", sorted(TABLEAUS))
def test_empirical_order_on_linear_system(name):
    """Global error at t = 1 on y' = Ay (a damped oscillator plus a decay) scales like h^p."""
    a_mat = np.array([[0.0, 1.0, 0.0], [-4.0, -0.4, 0.0], [0.0, 0.0, -1.5]])
    y0 = np.array([1.0, 0.0, 2.0])
    exact = expm(a_mat) @ y0
    tab = get_tableau(name)
    ns = np.array([40, 80, 160])
    errors = np.array([np.linalg.norm(_integrate(tab, a_mat, y0, 1.0, n) - exact) for n in ns])
    slopes = -np.diff(np.log(errors)) / np.diff(np.log(ns))
    np.testing.assert_allclose(slopes, ORDERS[name], atol=0.1)
