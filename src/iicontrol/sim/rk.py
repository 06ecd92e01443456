"""Compiled stage routines of explicit Runge-Kutta schemes, shared by every fixed-step engine.

For a tableau ``(A, b, c)`` of :mod:`iicontrol.sim.tableau` with stage derivatives
``k_j = f(t + c_j h, X_j)`` (rows of ``k``), one step is::

    X_s = x + h Σ_{j<s} a_sj k_j          stage state (stage_state)
    x  += h Σ_j b_j k_j                   update (combine)

Both sums run with ``j`` outer and the state index inner, over the first ``n`` components
only (an engine passes the blocks it uses; the others have zero derivative and keep their
values). The running sum lives in ``acc``, so the routines allocate nothing; they are
inlined into the calling step loop. The order of the floating-point operations is part of
the contract: ``acc_i = 0; acc_i += a_sj k_ji (j = 0, 1, ...); X_si = x_i + h acc_i``.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def stage_state(x, k, A, s, h, n, acc):
    """Write the stage state ``X_s = x + h Σ_{j<s} a_sj k_j`` into ``acc[:n]``.

    Args:
        x: State at the start of the step, shape (>= n,).
        k: Stage derivatives, shape (stages, >= n); rows ``0 … s−1`` are used.
        A: Butcher matrix, shape (stages, stages).
        s: Stage index (>= 1).
        h: Step.
        n: Number of leading components to form.
        acc: Output, shape (>= n,); components from ``n`` on are left as they are.

    """
    for i in range(n):
        acc[i] = 0.0
    for j in range(s):
        a_sj = A[s, j]
        kj = k[j]
        for i in range(n):
            acc[i] += a_sj * kj[i]
    for i in range(n):
        acc[i] = x[i] + h * acc[i]


@njit(cache=True, error_model="numpy", _nrt=False, inline="always")
def combine(x, k, b, h, n, acc):
    """Advance ``x[:n] += h Σ_j b_j k_j`` in place (``acc`` is scratch, shape (>= n,)).

    Args:
        x: State, shape (>= n,), updated in place.
        k: Stage derivatives, shape (stages, >= n).
        b: Butcher weights, shape (stages,).
        h: Step.
        n: Number of leading components to advance.
        acc: Scratch, shape (>= n,).

    """
    for i in range(n):
        acc[i] = 0.0
    for j in range(b.shape[0]):
        b_j = b[j]
        kj = k[j]
        for i in range(n):
            acc[i] += b_j * kj[i]
    for i in range(n):
        x[i] += h * acc[i]
