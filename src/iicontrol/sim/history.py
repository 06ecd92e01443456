"""Delay history and fixed-step integration of delay differential equations.

A retarded DDE in an independent variable ``s`` (time, or drilled distance in m
for the EFFSZM drilling model of thesis (8.1))::

    x'(s) = f(s, x(s), x(s − τ_1), …, x(s − τ_m)),      x(s) = φ(s) on [−τ_max, 0)

is advanced by an explicit Runge-Kutta scheme of fixed step h (classical RK4,
Heun or Euler: the tableaus of :mod:`iicontrol.sim.tableau` and the stage
routines of :mod:`iicontrol.sim.rk`, the same as every other engine's). The
solution is stored at the step points together with its derivative (the first
stage ``k1 = f(s_n, x_n)``, which every explicit scheme computes anyway), and a
delayed value at an RK stage point ``s_n + c_i h − τ`` is the cubic Hermite
interpolant of the two stored points around it (never the value rounded to a
whole step). Hermite interpolation is O(h⁴), so RK4 keeps its order 4 where the
solution is smooth, whether or not the delays are whole numbers of steps. The
integrator does not locate breakpoints off the grid: a derivative jump at s = 0
that the delays carry into the middle of a step lowers the order there (to 2
for a jump of x'; docs/model.md, Delays and history), which is why the
drilling step makes its delays whole numbers of steps.

Design points:

* **The segment is chosen by the step, not by the point.** When a delay is a
  whole number of steps (the drilling default: b = 953 h and d = 2000 h at
  h = 1e-3 m), the delayed stage points of step n all lie in one segment ``[(n−k)h, (n−k+1)h]``,
  including its end points. This keeps a jump between the user history φ(0⁻)
  and the initial state x(0) exactly where it belongs (the history keeps its own
  left-limit value at 0, the solution its own right-limit value).
* **Both derivative limits.** Where the derivative jumps at a grid point (at
  s = τ after a jump φ(0⁻) ≠ x(0), or at a breakpoint of an input), the left
  limit is stored beside the right one; the generic solvers evaluate it at every
  step (one extra evaluation), a model kernel at the steps it knows to be
  breakpoints.
* **Ring buffer.** Only the ``ceil(τ_max/h) + 3`` most recent step points are
  kept, so memory does not grow with the run length.
* **One compiled loop per model.** numba cannot cache a function that receives
  another jitted function as an argument (it recompiles on every import), so
  this module provides compiled *building blocks* (delay location, Hermite
  lookups, history stores; stage states from :mod:`iicontrol.sim.rk`) and each compiled model
  writes its own short step loop with them (the drilling kernel). A linear DDE
  ``x' = A0 x + Σ_j A_j x(s − τ_j)`` has a compiled solver here
  (:func:`integrate_linear_dde`), and :func:`integrate_dde` is the generic slow
  path for any right-hand side written in plain Python.
* The step must not exceed the smallest delay (otherwise the delayed point of
  the last stage would lie in the step being computed); this is a
  :class:`~iicontrol.errors.ConfigError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import NamedTuple

import numpy as np
from numba import njit

from ..errors import ConfigError
from .rk import combine, stage_state
from .tableau import get_tableau

_SNAP = 1e-9  # a delay within 1e-9 steps of a whole number of steps is snapped to it


class DelayHistory(NamedTuple):
    """Stored values and derivatives of the delayed components (numba-friendly).

    Attributes:
        pre_y: User history φ at s = (i − n_pre) h, i = 0 … n_pre (the last column
            is the left limit φ(0⁻)), shape (n_comp, n_pre + 1).
        pre_dy: Its derivative φ', same shape.
        ring_y: Solution at step points j ≥ 0, stored at column ``j % L``,
            shape (n_comp, L).
        ring_dy: Solution derivative at the step points (right limit), same shape.
        ring_dyl: Left-limit derivative at the step points, same shape; equal to
            ``ring_dy`` except where the solver stored a different left limit
            (a derivative jump at a grid point, e.g. at s = τ after a jump
            φ(0⁻) ≠ x(0)). A segment [j, j+1] uses the right derivative at j and
            the left derivative at j + 1.
        n_pre: Number of history steps covering [−τ_max, 0].
        h: Step size (unit of the independent variable).

    """

    pre_y: np.ndarray
    pre_dy: np.ndarray
    ring_y: np.ndarray
    ring_dy: np.ndarray
    ring_dyl: np.ndarray
    n_pre: int
    h: float


class DDESolution(NamedTuple):
    """Solution of :func:`integrate_dde` / :func:`integrate_linear_dde` on the step grid.

    Attributes:
        grid: Values of the independent variable, shape (n_steps + 1,).
        y: States at the grid points, shape (n_steps + 1, n).
        dy: Derivatives f(s_n, x_n) at the grid points, shape (n_steps + 1, n).
        var: Name of the independent variable (``"t"`` or ``"s"``).

    """

    grid: np.ndarray
    y: np.ndarray
    dy: np.ndarray
    var: str


# ----------------------------------------------------------------------------------------------
# Compiled building blocks
# ----------------------------------------------------------------------------------------------


@njit(cache=True)
def hermite(y0, m0, y1, m1, h, theta):
    """Cubic Hermite interpolant on one step and its derivative.

    Args:
        y0: Value at the segment start.
        m0: Derivative at the segment start.
        y1: Value at the segment end.
        m1: Derivative at the segment end.
        h: Segment length.
        theta: Position in the segment, in [0, 1].

    Returns:
        (value, derivative with respect to the independent variable).

    """
    t2 = theta * theta
    t3 = t2 * theta
    value = (2.0 * t3 - 3.0 * t2 + 1.0) * y0 + (t3 - 2.0 * t2 + theta) * h * m0
    value += (3.0 * t2 - 2.0 * t3) * y1 + (t3 - t2) * h * m1
    deriv = (6.0 * t2 - 6.0 * theta) * (y0 - y1) / h
    deriv += (3.0 * t2 - 4.0 * theta + 1.0) * m0 + (3.0 * t2 - 2.0 * theta) * m1
    return value, deriv


@njit(cache=True)
def delay_location(n, c, tau_steps):
    """Segment index and local position of the delayed point of a stage.

    The delayed point of stage ``c`` of step ``n`` is ``(n + c − τ/h) h``. Its
    segment is chosen from the step start, so that with a whole-number delay all
    stages of a step use one segment (see the module docstring).

    Args:
        n: Step index (the step runs from n h to (n + 1) h).
        c: Stage node in [0, 1].
        tau_steps: Delay in steps, τ/h ≥ 1.

    Returns:
        (j, theta): segment ``[j h, (j + 1) h]`` and position theta in [0, 1].

    """
    base = n - tau_steps
    j = math.floor(base + 1e-9)
    theta = base - j + c
    if theta < 0.0:
        theta = 0.0
    if theta > 1.0 + 1e-12:
        j += 1
        theta -= 1.0
    return j, theta


@njit(cache=True)
def history_lookup(hist, comp, j, theta):
    """Value and derivative of delayed component ``comp`` in segment ``j`` at ``theta``.

    Args:
        hist: A :class:`DelayHistory`.
        comp: Component index (row of the buffers).
        j: Segment index from :func:`delay_location` (negative: user history).
        theta: Position in the segment, in [0, 1].

    Returns:
        (value, derivative).

    """
    if j < 0:
        i0 = j + hist.n_pre
        if i0 < 0:  # before the stored history (cannot happen for τ ≤ τ_max)
            i0 = 0
        y0 = hist.pre_y[comp, i0]
        m0 = hist.pre_dy[comp, i0]
        y1 = hist.pre_y[comp, i0 + 1]
        m1 = hist.pre_dy[comp, i0 + 1]
    else:
        size = hist.ring_y.shape[1]
        i0 = j % size
        i1 = (j + 1) % size
        y0 = hist.ring_y[comp, i0]
        m0 = hist.ring_dy[comp, i0]
        y1 = hist.ring_y[comp, i1]
        m1 = hist.ring_dyl[comp, i1]
    return hermite(y0, m0, y1, m1, hist.h, theta)


@njit(cache=True)
def history_store(hist, j, comp, value, deriv):
    """Store the value and derivative (both limits) of component ``comp`` at step point ``j ≥ 0``."""
    k = j % hist.ring_y.shape[1]
    hist.ring_y[comp, k] = value
    hist.ring_dy[comp, k] = deriv
    hist.ring_dyl[comp, k] = deriv


@njit(cache=True)
def history_store_left(hist, j, comp, deriv_left):
    """Overwrite the left-limit derivative of component ``comp`` at step point ``j`` (after the store)."""
    hist.ring_dyl[comp, j % hist.ring_y.shape[1]] = deriv_left


# ----------------------------------------------------------------------------------------------
# Python-level construction and validation
# ----------------------------------------------------------------------------------------------


def delay_steps(delays: Sequence[float], h: float, *, names: Sequence[str] | None = None) -> np.ndarray:
    """Delays in units of the step, snapped to whole steps when within 1e-9.

    Args:
        delays: Delays τ_j > 0 (unit of the independent variable).
        h: Step size > 0.
        names: Optional names of the delays for error messages.

    Returns:
        τ_j / h as float64, shape (m,).

    Raises:
        ConfigError: If a delay is not positive or the step exceeds the smallest delay.

    """
    if not (h > 0 and math.isfinite(h)):
        raise ConfigError(f"sim.ds: step must be a positive finite number, got {h}")
    out = np.empty(len(delays), dtype=np.float64)
    for i, tau in enumerate(delays):
        label = names[i] if names is not None else f"delay[{i}]"
        if not (tau > 0 and math.isfinite(tau)):
            raise ConfigError(f"{label}: delay must be > 0, got {tau}")
        if h > tau * (1.0 + 1e-12):
            raise ConfigError(
                f"sim.ds: step {h} exceeds the smallest delay ({label} = {tau}); "
                f"allowed: 0 < ds <= {min(delays)}"
            )
        q = tau / h
        out[i] = round(q) if abs(q - round(q)) < _SNAP else q
    return out


def _history_derivative(fn: Callable[[float], object], s: float, delta: float) -> np.ndarray:
    """Fourth-order central difference of a user history function."""
    f = [np.atleast_1d(np.asarray(fn(s + k * delta), dtype=np.float64)) for k in (-2, -1, 1, 2)]
    return (f[0] - 8.0 * f[1] + 8.0 * f[2] - f[3]) / (12.0 * delta)


def make_history(
    n_comp: int,
    h: float,
    max_delay: float,
    initial_history: float | Sequence[float] | Callable[[float], object] = 0.0,
    history_derivative: Callable[[float], object] | None = None,
) -> DelayHistory:
    """Allocate a :class:`DelayHistory` and fill the user history on [−τ_max, 0].

    Args:
        n_comp: Number of delayed components.
        h: Step size > 0.
        max_delay: Largest delay τ_max ≥ h.
        initial_history: φ on [−τ_max, 0]: a constant (scalar, or one value per
            component) or a callable ``φ(s)`` returning a scalar or shape (n_comp,).
        history_derivative: φ'(s) for a callable history; when omitted it is
            computed by a fourth-order central difference.

    Returns:
        The history, with an empty (zero) solution ring.

    Raises:
        ConfigError: On a bad step, delay or history shape.

    """
    delay_steps([max_delay], h, names=["max_delay"])
    n_pre = int(math.ceil(max_delay / h - _SNAP))
    size = n_pre + 3
    pre_y = np.zeros((n_comp, n_pre + 1))
    pre_dy = np.zeros((n_comp, n_pre + 1))
    grid = (np.arange(n_pre + 1) - n_pre) * h
    if callable(initial_history):
        delta = min(h, 1e-3) * 1e-1
        for i, s in enumerate(grid):
            val = np.broadcast_to(np.asarray(initial_history(float(s)), dtype=np.float64), (n_comp,))
            if history_derivative is not None:
                der = np.asarray(history_derivative(float(s)), dtype=np.float64)
            else:
                der = _history_derivative(initial_history, float(s), delta)
            pre_y[:, i] = val
            pre_dy[:, i] = np.broadcast_to(der, (n_comp,))
    else:
        val = np.asarray(initial_history, dtype=np.float64)
        if val.ndim > 1 or (val.ndim == 1 and val.shape[0] != n_comp):
            raise ConfigError(
                f"initial history: expected a scalar or {n_comp} values, got shape {val.shape}"
            )
        pre_y[:, :] = np.broadcast_to(val, (n_comp,))[:, None]
    if not (np.all(np.isfinite(pre_y)) and np.all(np.isfinite(pre_dy))):
        raise ConfigError("initial history: values must be finite")
    ring = [np.zeros((n_comp, size)) for _ in range(3)]
    return DelayHistory(pre_y, pre_dy, ring[0], ring[1], ring[2], n_pre, float(h))


# ----------------------------------------------------------------------------------------------
# Compiled linear DDE solver (reference problems, tests, benchmarks)
# ----------------------------------------------------------------------------------------------


@njit(cache=True)
def _linear_rhs(a0, amats, tau_steps, hist, step, c, state, xd, out):
    """``out = A0 state + Σ_j A_j x(s − τ_j)`` at node ``c`` of step ``step`` (delayed values from ``hist``)."""
    n = state.shape[0]
    m = tau_steps.shape[0]
    for jd in range(m):
        j, theta = delay_location(step, c, tau_steps[jd])
        for q in range(n):
            xd[jd, q] = history_lookup(hist, q, j, theta)[0]
    for q in range(n):
        acc = 0.0
        for r in range(n):
            acc += a0[q, r] * state[r]
            for jd in range(m):
                acc += amats[jd, q, r] * xd[jd, r]
        out[q] = acc


@njit(cache=True)
def _linear_dde_kernel(a0, amats, tau_steps, hist, x0, h, n_steps, ta, tb, tc, s0):
    n = x0.shape[0]
    n_stage = tb.shape[0]
    m = tau_steps.shape[0]
    ys = np.empty((n_steps + 1, n))
    dys = np.empty((n_steps + 1, n))
    x = x0.copy()
    k = np.zeros((n_stage, n))
    xs = np.empty(n)
    xd = np.empty((m, n))
    left = np.zeros(n)
    acc = np.empty(n)
    for step in range(n_steps + 1):
        for i in range(n_stage):
            if i == 0:
                for q in range(n):
                    xs[q] = x[q]
            else:
                stage_state(x, k, ta, i, h, n, xs)
            _linear_rhs(a0, amats, tau_steps, hist, step, tc[i], xs, xd, k[i])
            if i == 0:
                for q in range(n):
                    ys[step, q] = x[q]
                    dys[step, q] = k[0, q]
                    history_store(hist, step, q, x[q], k[0, q])
                    if step > 0:
                        history_store_left(hist, step, q, left[q])
                if step == n_steps:
                    break
        if step < n_steps:
            combine(x, k, tb, h, n, acc)
            # left-limit derivative at the new point: the delayed values of this step's segment
            _linear_rhs(a0, amats, tau_steps, hist, step, 1.0, x, xd, left)
    return ys, dys


def _prepare(x0, h: float, n_steps: int, delays: Sequence[float], method: str):
    x0 = np.atleast_1d(np.asarray(x0, dtype=np.float64)).copy()
    if not (isinstance(n_steps, (int, np.integer)) and n_steps >= 1):
        raise ConfigError(f"n_steps: must be an integer >= 1, got {n_steps!r}")
    if len(delays) == 0:
        raise ConfigError("delays: at least one delay is required")
    tau = delay_steps(delays, h)
    tab = get_tableau(method)
    return x0, tau, tab.a, tab.b, tab.c


def integrate_linear_dde(
    a0,
    amats,
    delays: Sequence[float],
    x0,
    *,
    h: float,
    n_steps: int,
    history: float | Sequence[float] | Callable[[float], object] = 0.0,
    history_derivative: Callable[[float], object] | None = None,
    method: str = "rk4",
    var: str = "s",
) -> DDESolution:
    """Solve ``x' = A0 x(s) + Σ_j A_j x(s − τ_j)`` with the compiled fixed-step scheme.

    Args:
        a0: Matrix A0, shape (n, n).
        amats: Delay matrices A_j, shape (m, n, n).
        delays: Delays τ_j, shape (m,).
        x0: Initial state x(0), shape (n,) (may differ from φ(0⁻)).
        h: Step size; must not exceed the smallest delay.
        n_steps: Number of steps (the solution covers [0, n_steps h]).
        history: φ on [−τ_max, 0) (constant or callable), see :func:`make_history`.
        history_derivative: φ' for a callable history (optional).
        method: ``"rk4"``, ``"heun"`` or ``"euler"``.
        var: Name of the independent variable, stored in the solution.

    Returns:
        The solution on the step grid.

    """
    x0, tau, ta, tb, tc = _prepare(x0, h, n_steps, delays, method)
    n = x0.shape[0]
    a0 = np.asarray(a0, dtype=np.float64).reshape(n, n)
    amats = np.asarray(amats, dtype=np.float64).reshape(len(delays), n, n)
    hist = make_history(n, h, float(max(delays)), history, history_derivative)
    ys, dys = _linear_dde_kernel(a0, amats, tau, hist, x0, float(h), int(n_steps), ta, tb, tc, 0.0)
    return DDESolution(np.arange(n_steps + 1) * h, ys, dys, var)


def integrate_dde(
    rhs: Callable[[float, np.ndarray, np.ndarray, np.ndarray], object],
    x0,
    *,
    h: float,
    n_steps: int,
    delays: Sequence[float],
    delayed: Sequence[int] | None = None,
    history: float | Sequence[float] | Callable[[float], object] = 0.0,
    history_derivative: Callable[[float], object] | None = None,
    method: str = "rk4",
    s0: float = 0.0,
    var: str = "s",
) -> DDESolution:
    """Solve any DDE by the generic (slow, plain Python) path with the same scheme as the kernels.

    Args:
        rhs: ``rhs(s, x, xd, dxd) -> x'`` where ``x`` has shape (n,), and ``xd``,
            ``dxd`` of shape (m, n_delayed) are the delayed values and their
            derivatives (from the Hermite interpolant) of the delayed components.
        x0: Initial joint state, shape (n,).
        h: Step size; must not exceed the smallest delay.
        n_steps: Number of steps.
        delays: Delays τ_j, shape (m,).
        delayed: Indices of the components whose history is kept (default: all).
        history: φ of the delayed components on [−τ_max, 0).
        history_derivative: φ' for a callable history (optional).
        method: ``"rk4"``, ``"heun"`` or ``"euler"``.
        s0: Start of the independent variable (the history is given relative to it).
        var: Name of the independent variable.

    Returns:
        The solution on the grid ``s0 + n h``.

    """
    x0, tau, ta, tb, tc = _prepare(x0, h, n_steps, delays, method)
    idx = np.arange(x0.shape[0]) if delayed is None else np.asarray(delayed, dtype=np.int64)
    nd = idx.shape[0]
    hist = make_history(nd, h, float(max(delays)), history, history_derivative)
    n, m, ns = x0.shape[0], len(delays), tb.shape[0]
    ys = np.empty((n_steps + 1, n))
    dys = np.empty((n_steps + 1, n))
    x = x0.copy()
    k = np.zeros((ns, n))
    xs = np.empty(n)
    xd = np.empty((m, nd))
    dxd = np.empty((m, nd))
    left = np.zeros(n)
    acc = np.empty(n)
    for step in range(n_steps + 1):
        for i in range(ns):
            if i == 0:
                xs[:] = x
            else:
                stage_state(x, k, ta, i, h, n, xs)
            for jd in range(m):
                j, theta = delay_location(step, tc[i], tau[jd])
                for q in range(nd):
                    xd[jd, q], dxd[jd, q] = history_lookup(hist, q, j, theta)
            k[i] = np.asarray(rhs(s0 + (step + tc[i]) * h, xs.copy(), xd.copy(), dxd.copy()), dtype=float)
            if i == 0:
                ys[step] = x
                dys[step] = k[0]
                for q in range(nd):
                    history_store(hist, step, q, x[idx[q]], k[0, idx[q]])
                    if step > 0:
                        history_store_left(hist, step, q, left[idx[q]])
                if step == n_steps:
                    break
        if step < n_steps:
            combine(x, k, tb, h, n, acc)
            for jd in range(m):
                j, theta = delay_location(step, 1.0, tau[jd])
                for q in range(nd):
                    xd[jd, q], dxd[jd, q] = history_lookup(hist, q, j, theta)
            left = np.asarray(rhs(s0 + (step + 1) * h, x.copy(), xd.copy(), dxd.copy()), dtype=float)
    return DDESolution(s0 + np.arange(n_steps + 1) * h, ys, dys, var)
