"""Delay history and fixed-step DDE integration (iicontrol.sim.history)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial

from iicontrol.errors import ConfigError
from iicontrol.sim.history import (
    delay_steps,
    hermite,
    integrate_dde,
    integrate_linear_dde,
    make_history,
)


def exact_unit_delay(t_max: int = 8) -> list[Polynomial]:
    """Exact solution of x' = -x(t-1), x = 1 on [-1, 0], by the method of steps.

    Piece k (k >= 1) is a polynomial in u = t - (k-1) on [k-1, k].
    """
    pieces = [Polynomial([1.0])]
    for k in range(1, t_max + 1):
        prev = pieces[-1]
        start = prev(1.0) if k > 1 else 1.0
        integral = (-prev).integ()
        pieces.append(integral - integral(0.0) + start)
    return pieces


def evaluate_pieces(pieces: list[Polynomial], t: np.ndarray) -> np.ndarray:
    k = np.clip(np.ceil(t - 1e-12).astype(int), 1, len(pieces) - 1)
    return np.array([pieces[kk](tt - (kk - 1)) for kk, tt in zip(k, t, strict=True)])


def unit_delay(h: float, n_steps: int, method: str = "rk4", x0: float = 1.0, history=1.0):
    return integrate_linear_dde(
        np.zeros((1, 1)), -np.ones((1, 1, 1)), [1.0], [x0], h=h, n_steps=n_steps, history=history,
        method=method, var="t",
    )


def test_unit_delay_matches_the_exact_pieces_on_0_3():
    sol = unit_delay(0.1, 30)
    t = sol.grid
    exact = np.where(
        t <= 1, 1 - t, np.where(t <= 2, 1 - t + (t - 1) ** 2 / 2, 1 - t + (t - 1) ** 2 / 2 - (t - 2) ** 3 / 6)
    )
    # RK4 is Simpson's rule here and Hermite is exact for cubics: exact to rounding on [0, 3]
    assert np.max(np.abs(sol.y[:, 0] - exact)) < 1e-13
    assert sol.var == "t"
    # the stored derivative is the right-hand side -x(t - 1) at the grid points
    delayed = np.where(t <= 1, 1.0, evaluate_pieces(exact_unit_delay(3), np.maximum(t - 1, 0.0)))
    assert np.allclose(sol.dy[:, 0], -delayed, atol=1e-13)


def test_method_of_steps_helper_reproduces_the_third_piece():
    pieces = exact_unit_delay(3)
    t = np.linspace(2.0, 3.0, 11)
    assert np.allclose(evaluate_pieces(pieces, t), 1 - t + (t - 1) ** 2 / 2 - (t - 2) ** 3 / 6, atol=1e-14)


@pytest.mark.parametrize(("method", "order"), [("rk4", 4), ("heun", 2), ("euler", 1)])
def test_empirical_order_on_the_unit_delay(method, order):
    pieces = exact_unit_delay(8)
    errs = []
    for n in (8, 16, 32, 64):
        sol = unit_delay(1.0 / n, 8 * n, method)
        errs.append(np.max(np.abs(sol.y[:, 0] - evaluate_pieces(pieces, sol.grid))))
    rates = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(rates - order) < 0.15), rates


def test_non_aligned_delay_keeps_order_four_on_a_smooth_solution():
    # x' = -x(t - pi/2) has the solution cos t with history cos t: the delay is no whole number of steps
    errs = []
    for n in (10, 20, 40, 80):
        sol = integrate_linear_dde(
            np.zeros((1, 1)), -np.ones((1, 1, 1)), [math.pi / 2], [1.0], h=1.0 / n, n_steps=10 * n,
            history=np.cos, history_derivative=lambda s: -np.sin(s),
        )
        errs.append(np.max(np.abs(sol.y[:, 0] - np.cos(sol.grid))))
    # the error oscillates with h; the overall slope is the order
    rate = np.log2(errs[0] / errs[-1]) / 3.0
    assert rate > 3.7, errs
    assert errs[-1] < 1e-9


def observed_orders(steps: list[float], errors: list[float]) -> np.ndarray:
    """Observed orders log(e_i / e_{i+1}) / log(h_i / h_{i+1}) of successive refinements."""
    h, e = np.asarray(steps), np.asarray(errors)
    return np.log(e[:-1] / e[1:]) / np.log(h[:-1] / h[1:])


def test_non_integer_delay_smooth_solution_converges_with_order_four():
    """x' = a x(t) + c x(t - tau) with tau/h non-integer at every step size: observed order 4.

    The exact solution is x = exp(lam t) for a = lam - c exp(-lam tau), with the consistent history
    exp(lam t) on [-tau, 0], so the solution is smooth across t = 0 and no breakpoint exists. Each RK
    stage then reads its delayed value from the cubic Hermite interpolant of two stored step points,
    whose error is O(h^4) (the stored values and derivatives are themselves O(h^4) accurate); it
    enters the right-hand side, is multiplied by h in the step and summed over 1/h steps, so it
    adds O(h^4) to the global error and RK4 keeps its order 4. The delay lies at a different
    fraction of a step at every h (tau n = 5.66, 11.31, ...), so the interpolation, not a grid point,
    supplies every delayed value.
    """
    tau, lam, c = math.sqrt(2.0) / 2.0, -0.7, -1.2
    a = lam - c * math.exp(-lam * tau)
    steps, errors = [], []
    for n in (8, 16, 32, 64, 128):
        h = 1.0 / n
        assert abs(tau / h - round(tau / h)) > 0.1  # no whole number of steps
        sol = integrate_linear_dde(
            [[a]], [[[c]]], [tau], [1.0], h=h, n_steps=6 * n, history=lambda s: np.exp(lam * s),
            history_derivative=lambda s: lam * np.exp(lam * s),
        )
        steps.append(h)
        errors.append(np.max(np.abs(sol.y[:, 0] - np.exp(lam * sol.grid))))
    orders = observed_orders(steps, errors)
    assert np.all(np.abs(orders - 4.0) < 0.15), orders
    assert errors[-1] < 1e-9


def test_non_integer_delay_with_a_jump_at_zero_converges_with_order_two():
    """x' = -x(t - tau), x = 1 on [-tau, 0]: the unit-delay solution shifted to a non-integer delay.

    Exact (method of steps): x = 1 - t on [0, tau] and 1 - t + (t - tau)^2 / 2 on [tau, 2 tau]. The
    derivative jumps at t = 0 (0 in the history, -1 after), so the right-hand side -x(t - tau) has a
    kink at t = tau. The integrator does not locate breakpoints: when tau is no whole number of
    steps the kink falls inside one step, whose quadrature error is O(h^2) (RK4 integrates this
    right-hand side of t alone with Simpson's rule), and that one step sets the global order to 2.
    The delayed values themselves stay exact (x is piecewise linear there and each side of t = 0
    is a separate Hermite segment). This is why the drilling scenarios choose the step so that the
    delays b and d are whole numbers of steps (where the same problem is exact to rounding, see
    ``test_unit_delay_matches_the_exact_pieces_on_0_3``). The steps h = tau / (N + 1/2), N doubling,
    keep the kink in the middle of its step, so the error constant is the same at every h.
    """
    tau = 1.0 / math.sqrt(2.0)
    steps, errors = [], []
    for n in (8, 16, 32, 64, 128):
        h = tau / (n + 0.5)
        sol = integrate_linear_dde(
            [[0.0]], [[[-1.0]]], [tau], [1.0], h=h, n_steps=int(2 * tau / h), history=1.0, var="t"
        )
        t = sol.grid
        exact = np.where(t <= tau, 1.0 - t, 1.0 - t + (t - tau) ** 2 / 2.0)
        steps.append(h)
        errors.append(np.max(np.abs(sol.y[:, 0] - exact)))
    orders = observed_orders(steps, errors)
    assert np.all(np.abs(orders - 2.0) < 0.05), orders


def test_callable_history_with_numerical_derivative():
    # x' = -x(t-1), history cos t on [-1, 0], x(0) = 1: on [0, 1] x = 1 - sin(t-1) - sin(1)
    sol = integrate_linear_dde(
        np.zeros((1, 1)), -np.ones((1, 1, 1)), [1.0], [1.0], h=0.01, n_steps=100, history=np.cos
    )
    exact = 1 - np.sin(sol.grid - 1) - math.sin(1)
    assert np.max(np.abs(sol.y[:, 0] - exact)) < 1e-10


def test_jump_between_history_and_initial_state_is_kept():
    # history 0 and x(0) = 1: x = 1 on [0, 1], 2 - t on [1, 2], 2 - t + (t - 2)^2 / 2 on [2, 3];
    # x' jumps at t = 1 (a grid point): both derivative limits are stored there
    sol = unit_delay(0.05, 60, x0=1.0, history=0.0)
    t = sol.grid
    exact = np.where(t <= 1, 1.0, np.where(t <= 2, 2.0 - t, 2.0 - t + (t - 2) ** 2 / 2))
    assert np.max(np.abs(sol.y[:, 0] - exact)) < 1e-13


def test_generic_python_path_equals_compiled_path():
    a0 = np.array([[-0.3, 0.2], [0.1, -0.5]])
    a1 = np.array([[[0.0, -0.4], [0.3, 0.0]], [[-0.2, 0.0], [0.0, 0.1]]])
    delays = [0.5, 1.3]
    compiled = integrate_linear_dde(a0, a1, delays, [1.0, -0.5], h=0.01, n_steps=400, history=[0.2, 0.1])

    def rhs(s, x, xd, dxd):
        return a0 @ x + a1[0] @ xd[0] + a1[1] @ xd[1]

    generic = integrate_dde(rhs, [1.0, -0.5], h=0.01, n_steps=400, delays=delays, history=[0.2, 0.1], var="s")
    assert np.max(np.abs(compiled.y - generic.y)) < 1e-14
    assert generic.var == "s"


def test_generic_path_delivers_delayed_derivatives():
    # x' = x(t-1)' read from the history derivative: with history sin t, x' = cos(t-1) on [0, 1]
    sol = integrate_dde(
        lambda s, x, xd, dxd: dxd[0], [0.0], h=0.01, n_steps=100, delays=[1.0], history=np.sin,
        history_derivative=np.cos,
    )
    assert np.max(np.abs(sol.y[:, 0] - (np.sin(sol.grid - 1) + math.sin(1)))) < 1e-10


def test_hermite_is_exact_for_cubics():
    p = Polynomial([0.3, -1.2, 0.7, 2.0])
    dp = p.deriv()
    h = 0.37
    for theta in np.linspace(0, 1, 7):
        v, d = hermite(p(0.0), dp(0.0), p(h), dp(h), h, theta)
        assert v == pytest.approx(p(theta * h), abs=1e-14)
        assert d == pytest.approx(dp(theta * h), abs=1e-13)


def test_unknown_scheme_is_a_config_error():
    with pytest.raises(ConfigError, match="sim.integrator: unknown scheme 'rk45'"):
        unit_delay(0.1, 10, method="rk45")


def test_step_larger_than_the_smallest_delay_is_a_config_error():
    with pytest.raises(ConfigError, match="exceeds the smallest delay"):
        delay_steps([0.953, 2.0], 1.0)
    with pytest.raises(ConfigError, match="exceeds the smallest delay"):
        integrate_linear_dde(np.zeros((1, 1)), -np.ones((1, 1, 1)), [0.5], [1.0], h=0.6, n_steps=3)


def test_bad_delay_and_history_shapes_are_config_errors():
    with pytest.raises(ConfigError, match="delay must be > 0"):
        delay_steps([0.0], 0.1, names=["plant.b"])
    with pytest.raises(ConfigError, match="initial history: expected a scalar or 2 values"):
        make_history(2, 0.1, 1.0, [1.0, 2.0, 3.0])
    with pytest.raises(ConfigError, match="n_steps: must be an integer >= 1"):
        unit_delay(0.1, 0)


def test_whole_number_delays_are_snapped():
    q = delay_steps([0.953, 2.0], 1e-3)
    assert q[0] == 953.0 and q[1] == 2000.0
