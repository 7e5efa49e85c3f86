"""Iterative solvers written once, over primitives that each backend supplies.

The algorithm (its control flow, its tests, its errors) lives here; a backend
passes small functions that act on its own arrays (host or device), as PySDM's
backends share one algorithm over their own elementary operations. Two
algorithms:

* :func:`jacobi`: Jacobi sweeps m <- y + beta T m of the mutual-dipole system
  (I - beta T) m = y, a fixed number or to a tolerance, with the divergence
  guard of :mod:`simcore.backends.guard`;
* :func:`conjugate_gradients`: (preconditioned) conjugate gradients for a
  symmetric positive-definite A x = b: the implicit contact stages
  (preconditioned by each particle's 3 x 3 diagonal block) and the dipole
  system (``dipole_solver: cg``, no preconditioner).
"""

from __future__ import annotations

import math

from . import guard


def jacobi(sweep, iterations, tol, measured, step, dtype, diverging, done=0, last=None, size=None):
    """Jacobi sweeps until ``iterations`` are done or the change is below ``tol`` ||m||; returns
    the sweeps done.

    Primitives:

    * ``sweep()``: one sweep from the current moments into the next ones (which become
      current); returns (||m^(k+1) - m^k||, ||m^(k+1)||) [m0] when ``measured``, else None;
    * ``diverging(sweeps)``: the particle whose moment changed most in the last sweep
      (the error report), after ``sweeps`` sweeps.

    ``measured``: whether anything reads the changes (a tolerance > 0, or the guard,
    which compares consecutive changes and so needs two sweeps or more). ``done``,
    ``last``, ``size``: sweeps already made (a first sweep fused into the geometry pass)
    with its change and the moments' norm after it; a sweep made before the call is
    not tested against the tolerance.

    Raises :class:`simcore.SimulationError` when a change grew from the one before
    (:func:`simcore.backends.guard.sweep_grew`: rho(beta T) > 1, Jacobi cannot
    converge), or when ``tol`` > 0 and ``iterations`` sweeps did not reach it.
    """
    while done < iterations:
        norms = sweep()
        done += 1
        if not measured:
            continue
        delta, size = norms
        if guard.sweep_grew(last, delta, size, dtype):
            raise guard.diverging_sweeps(step, diverging(done), last, delta, done)
        last = delta
        if tol > 0 and delta <= tol * size:
            return done
    if tol > 0 and iterations > 0:
        raise guard.tolerance_not_reached(step, tol, done, last, size)
    return done


def conjugate_gradients(start, product, update, tol, max_iter, step, what="implicit contact stage",
                        not_reached=None, not_definite=None):
    """Preconditioned conjugate gradients for A x = b to a relative residual ``tol``; returns the
    iterations.

    Primitives, each on the backend's arrays x, r, z, d, q, with z = M r, M the backend's
    preconditioner (M = I: z is r; a fixed row keeps x = b, r = z = d = q = 0):

    * ``start()``: r = b - A x0, z = M r; returns (r.z, r.r, s), s the squared norm the
      residual is measured against (b.b over the free rows; ||y||^2 for the dipoles);
    * ``product(beta)``: d = z + beta d (d = z at the first, beta = 0) and q = A d;
      returns d.q;
    * ``update(alpha)``: x += alpha d, r -= alpha q, z = M r; returns (r.z, r.r).

    Stops when ||r||^2 <= tol^2 s. Raises :class:`simcore.SimulationError` when d.q <= 0
    (A is not positive definite; ``not_definite()`` makes the error) or after ``max_iter``
    iterations (``not_reached(iterations, relative residual)``); by default the errors
    name the ``what`` solve.
    """
    rz, rr, ref = start()
    limit = tol * tol * ref
    beta = 0.0
    done = 0
    while rr > limit:
        if done >= max_iter:
            residual = math.sqrt(rr / ref)
            if not_reached is not None:
                raise not_reached(done, residual)
            raise guard.solve_not_reached(step, what, tol, done, residual)
        dq = product(beta)
        if not dq > 0.0:
            raise not_definite() if not_definite is not None else guard.solve_not_positive_definite(step, what)
        rz_new, rr = update(rz / dq)
        beta = rz_new / rz
        rz = rz_new
        done += 1
    return done
