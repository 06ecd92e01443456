"""Smooth projection operator, corrected (3.27): F17 properties (hypothesis) and invariance of the set."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from iicontrol.adaptive.projection import project_interval, project_into, project_scalar, projection

finite = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)
vec3 = st.lists(finite, min_size=3, max_size=3)


@settings(max_examples=500, deadline=None)
@given(
    theta=vec3,
    y=vec3,
    direction=st.lists(st.floats(-1, 1), min_size=3, max_size=3),
    radius=st.floats(0, 1),
    theta_max=st.floats(0.1, 100),
    eps=st.floats(0.01, 1.0),
)
def test_f17_projection_never_moves_away_from_points_of_omega0(theta, y, direction, radius, theta_max, eps):
    d = np.array(direction)
    norm = np.linalg.norm(d)
    d = d / norm if norm > 0 else np.array([1.0, 0.0, 0.0])
    theta_star = d * radius * theta_max / math.sqrt(1 + eps)  # θ* in Ω0
    theta, y = np.array(theta), np.array(y)
    proj = projection(theta, y, theta_max, eps)
    value = float((theta - theta_star) @ (proj - y))
    assert value <= 1e-9 * (1 + np.linalg.norm(theta) * np.linalg.norm(y))


@settings(max_examples=300, deadline=None)
@given(theta=finite, y=finite, theta_max=st.floats(0.1, 100), eps=st.floats(0.01, 1.0), frac=st.floats(-1, 1))
def test_scalar_projection_matches_the_vector_form(theta, y, theta_max, eps, frac):
    out = np.empty(1)
    project_into(np.array([theta]), np.array([y]), theta_max, eps, out)
    f = ((1 + eps) * theta**2 - theta_max**2) / (eps * theta_max**2)
    tol = 1e-12 * (1 + abs(y) * (1 + abs(f)))  # the two forms round differently when y f ≈ y
    assert project_scalar(theta, y, theta_max, eps) == pytest.approx(out[0], rel=1e-12, abs=tol)
    star = frac * theta_max / math.sqrt(1 + eps)
    assert (theta - star) * (project_scalar(theta, y, theta_max, eps) - y) <= 1e-9 * (1 + abs(theta * y))


@settings(max_examples=300, deadline=None)
@given(
    theta=st.floats(-50, 50),
    y=finite,
    lo=st.floats(0.1, 5),
    width=st.floats(0.5, 20),
    eps=st.floats(0.01, 1.0),
)
def test_interval_projection_is_the_shifted_scalar_one(theta, y, lo, width, eps):
    hi = lo + width
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    assert project_interval(theta, y, lo, hi, eps) == project_scalar(theta - centre, y, half, eps)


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
    assert norms.max() <= theta_max * (1 + 1e-5)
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
