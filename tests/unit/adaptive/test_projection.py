"""Smooth projection operator, corrected (3.27) (docs/model.md, Projection operator), checked by its properties.

With ``f(θ) = ((1 + ε)‖θ‖² − θmax²)/(ε θmax²)`` of (3.25), ``Ω0 = {f ≤ 0}`` (radius ``θmax/sqrt(1 + ε)``) and
``Ω1 = {f ≤ 1}`` (radius ``θmax``), the operator must:

* be the identity on Ω0, and wherever the update does not point outward (``θᵀy ≤ 0``);
* satisfy (3.28): ``(θ − θ*)ᵀ(Proj(θ, y) − y) ≤ 0`` for every ``θ*`` in Ω0 (F17);
* only remove outward motion: change ``y`` along θ alone, never reverse its outward part inside the boundary
  layer ``0 < f < 1``, and never let ``‖θ‖`` grow on or outside ``‖θ‖ = θmax`` (so Ω1 is invariant);
* be smooth at the inner boundary: ``‖Proj(θ, y) − y‖ ≤ max(f(θ), 0) ‖y‖``;
* keep an integrated estimate in its ball or interval under a persistent outward push.

The interval form (the drilling ``ω̂``) is the scalar operator on ``[lo, hi]`` seen as the ball of radius
``(hi − lo)/2`` around its centre, and is checked by the same properties in those terms.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iicontrol.adaptive.projection import project3, project_interval, project_into, project_scalar, projection

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
vec3 = st.lists(finite, min_size=3, max_size=3)
unit3 = st.lists(st.floats(-1, 1), min_size=3, max_size=3)
theta_maxes = st.floats(0.1, 100)
epsilons = st.floats(0.01, 1.0)


def f_3_25(theta: np.ndarray, theta_max: float, eps: float) -> float:
    """The convex function (3.25)."""
    return ((1 + eps) * float(theta @ theta) - theta_max**2) / (eps * theta_max**2)


def _direction(d) -> np.ndarray:
    d = np.array(d, dtype=float)
    norm = np.linalg.norm(d)
    return d / norm if norm > 1e-6 else np.array([1.0, 0.0, 0.0])  # tiny d: its norm loses digits


def _tol(*vectors) -> float:
    return 1e-9 * (1 + math.prod(1 + float(np.linalg.norm(v)) for v in vectors))


@settings(max_examples=200, deadline=None)
@given(direction=unit3, radius=st.floats(0, 1 - 1e-9), y=vec3, theta_max=theta_maxes, eps=epsilons)
def test_identity_on_omega0(direction, radius, y, theta_max, eps):
    # strictly inside: on the boundary f = 0 rounds to ±1e-16 and the (smooth) correction to ~1e-16 |y|
    theta = _direction(direction) * radius * theta_max / math.sqrt(1 + eps)
    assert f_3_25(theta, theta_max, eps) < 0
    np.testing.assert_array_equal(projection(theta, y, theta_max, eps), np.array(y))


@settings(max_examples=200, deadline=None)
@given(theta=vec3, y=vec3, theta_max=theta_maxes, eps=epsilons)
def test_identity_when_the_update_does_not_point_outward(theta, y, theta_max, eps):
    theta, y = np.array(theta), np.array(y)
    sq = float(theta @ theta)
    # θᵀ inward = θᵀy − |θᵀy| − 0.1 ‖θ‖² <= −0.1 ‖θ‖²: clearly not outward, whatever the rounding
    inward = y - (abs(float(theta @ y)) / sq + 0.1) * theta if sq > 0 else y
    np.testing.assert_array_equal(projection(theta, inward, theta_max, eps), inward)


@settings(max_examples=200, deadline=None)
@given(theta=vec3, y=vec3, direction=unit3, radius=st.floats(0, 1), theta_max=theta_maxes, eps=epsilons)
def test_property_3_28_for_points_of_omega0(theta, y, direction, radius, theta_max, eps):
    theta_star = _direction(direction) * radius * theta_max / math.sqrt(1 + eps)  # θ* in Ω0
    theta, y = np.array(theta), np.array(y)
    proj = projection(theta, y, theta_max, eps)
    assert float((theta - theta_star) @ (proj - y)) <= _tol(theta, y)


@settings(max_examples=200, deadline=None)
@given(direction=unit3, scale=st.floats(0.5, 3.0), y=vec3, theta_max=theta_maxes, eps=epsilons)
def test_only_outward_motion_is_removed(direction, scale, y, theta_max, eps):
    theta = _direction(direction) * scale * theta_max
    y = np.array(y)
    proj = projection(theta, y, theta_max, eps)
    f = f_3_25(theta, theta_max, eps)
    u = theta / np.linalg.norm(theta)
    # the change is along θ: the tangential part of y is kept
    np.testing.assert_allclose(proj - (proj @ u) * u, y - (y @ u) * u, rtol=0, atol=_tol(y))
    outward, kept = float(y @ u), float(proj @ u)
    if outward > 0 and 0 < f < 1:  # boundary layer: slowed, not reversed
        assert -_tol(y) <= kept <= outward + _tol(y)
    if f >= 1:  # on or outside ‖θ‖ = θmax: the norm does not grow (Ω1 is invariant)
        assert kept <= _tol(y)
    # smooth: the correction vanishes with f at the inner boundary of the layer
    assert np.linalg.norm(proj - y) <= max(f, 0.0) * np.linalg.norm(y) * (1 + 1e-9) + _tol(y)


@settings(max_examples=200, deadline=None)
@given(theta=vec3, y=vec3, theta_max=theta_maxes, eps=epsilons)
def test_scalar_and_three_vector_forms_agree_with_the_vector_form(theta, y, theta_max, eps):
    full = projection(theta, y, theta_max, eps)
    np.testing.assert_allclose(project3(*theta, *y, theta_max, eps), full, rtol=1e-12, atol=_tol(y) * 1e-3)
    one = projection([theta[0]], [y[0]], theta_max, eps)[0]
    got = project_scalar(theta[0], y[0], theta_max, eps)
    # the forms round y − y f differently: allow a few ulps of |y| + |Proj| (and of the subnormals)
    assert got == pytest.approx(one, rel=1e-12, abs=1e-12 * (abs(y[0]) + abs(one)) + 1e-300)


intervals = st.tuples(st.floats(0.1, 5), st.floats(0.5, 20))


@settings(max_examples=200, deadline=None)
@given(interval=intervals, position=st.floats(-2.0, 2.0), y=finite, frac=st.floats(-1, 1), eps=epsilons)
def test_interval_projection_properties(interval, position, y, frac, eps):
    lo, width = interval
    hi = lo + width
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    theta = centre + position * half  # position ±1: the interval's ends
    proj = project_interval(theta, y, lo, hi, eps)
    inner = half / math.sqrt(1 + eps)
    f = ((1 + eps) * (theta - centre) ** 2 - half**2) / (eps * half**2)
    tol = 1e-9 * (1 + abs(y))
    if abs(theta - centre) <= inner * (1 - 1e-12) or (theta - centre) * y <= 0:
        assert proj == y  # identity inside the inner interval and for updates towards the centre
    star = centre + frac * inner  # a point of the inner interval
    assert (theta - star) * (proj - y) <= tol * (1 + abs(theta - star))  # (3.28)
    if theta >= hi:
        assert proj <= tol  # never moves further above hi
    if theta <= lo:
        assert proj >= -tol  # never moves further below lo
    assert abs(proj - y) <= max(f, 0.0) * abs(y) * (1 + 1e-9) + tol


def _integrate(theta0, push, theta_max, eps, gamma, steps, h):
    theta = np.array(theta0, dtype=float)
    out = np.empty_like(theta)
    norms = []
    for k in range(steps):
        # RK4 on θ' = Γ Proj(θ, y(t)) with an outward, rotating push
        def f(th, t):
            project_into(th, push(t, th), theta_max, eps, out)
            return gamma * out.copy()

        t = k * h
        k1 = f(theta, t)
        k2 = f(theta + 0.5 * h * k1, t + 0.5 * h)
        k3 = f(theta + 0.5 * h * k2, t + 0.5 * h)
        k4 = f(theta + h * k3, t + h)
        theta = theta + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        norms.append(np.linalg.norm(theta))
    return np.array(norms)


@pytest.mark.parametrize("eps", [0.1, 0.5])
def test_estimates_stay_in_the_ball_under_an_outward_push(eps):
    theta_max = 2.0

    def push(t, th):
        # outward plus a rotation, so that the estimate slides along the boundary
        return 5.0 * th / (np.linalg.norm(th) + 1e-12) + np.array([-th[1], th[0], 0.3]) * 3.0 * math.sin(t)

    norms = _integrate([0.5, 0.2, -0.1], push, theta_max, eps, gamma=10.0, steps=4000, h=1e-3)
    assert norms.max() <= theta_max * (1 + 1e-5)  # RK4 with h = 1e-3 s: the set is kept to 1e-5
    assert norms[-1] > theta_max / math.sqrt(1 + eps)  # it did reach the boundary layer


def test_interval_estimate_stays_in_its_interval():
    lo, hi, eps = 0.5, 20.0, 0.1
    w = 1.0
    h = 1e-3
    trace = []
    for k in range(20000):
        y = 50.0 * (1.0 if (k // 5000) % 2 == 0 else -1.0)  # push up, then down, ...
        w = w + h * 5.0 * project_interval(w, y, lo, hi, eps)
        trace.append(w)
    trace = np.array(trace)
    assert trace.min() >= lo - 1e-6 and trace.max() <= hi + 1e-6
    assert trace.max() > hi - 1.0 and trace.min() < lo + 1.0


def test_numpy_wrapper_rejects_bad_arguments():
    with pytest.raises(ValueError, match="theta_max must be > 0"):
        projection([1.0], [1.0], 0.0, 0.1)
    with pytest.raises(ValueError, match="eps must be > 0"):
        projection([1.0], [1.0], 1.0, 0.0)
    with pytest.raises(ValueError, match="theta and y must be 1-D of equal shape"):
        projection([1.0, 2.0], [1.0], 1.0, 0.1)
