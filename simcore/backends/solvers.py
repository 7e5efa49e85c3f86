"""Iterative solvers written once, over primitives that each backend supplies.

The algorithm (its control flow, its tests, its errors) lives here; a backend
passes small functions that act on its own arrays (host or device), as PySDM's
backends share one algorithm over their own elementary operations.
"""

from __future__ import annotations

import math

from . import guard


def conjugate_gradients(start, product, update, tol, max_iter, step, what="implicit contact stage"):
    """Preconditioned conjugate gradients for A x = b to a relative residual ``tol``; returns the
    iterations.

    Primitives, each on the backend's arrays x, r, z, d, q, with z = M r, M the backend's
    preconditioner (a fixed row keeps x = b, r = z = d = q = 0):

    * ``start()``: r = b - A x0, z = M r; returns (r.z, r.r, b.b) over the free rows;
    * ``product(beta)``: d = z + beta d and q = A d (computed as A z + beta q, one pass);
      returns d.q;
    * ``update(alpha)``: x += alpha d, r -= alpha q, z = M r; returns (r.z, r.r).

    Stops when ||r|| <= tol ||b||. Raises :class:`simcore.SimulationError` when d.q <= 0 (A is
    not positive definite) or after ``max_iter`` iterations.
    """
    rz, rr, bb = start()
    limit = tol * tol * bb
    beta = 0.0
    done = 0
    while rr > limit:
        if done >= max_iter:
            raise guard.solve_not_reached(step, what, tol, done, math.sqrt(rr / bb))
        dq = product(beta)
        if not dq > 0.0:
            raise guard.solve_not_positive_definite(step, what)
        rz_new, rr = update(rz / dq)
        beta = rz_new / rz
        rz = rz_new
        done += 1
    return done
