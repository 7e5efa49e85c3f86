"""Solvers for the mutual-dipole moments on the CPU [kernel units].

The mutual model (Eq. 12) is the linear system

    (I - beta T) m = y,      (T m)_i = sum_{j, r_ij < R_c} (3 (m_j.u) u - m_j) / r^3

with beta = chi_eff / 3 (C_p T in SI). One Jacobi sweep is m <- y + beta T m,
so one sweep costs one matrix-vector product. The algorithms are written once
for both backends (:mod:`simcore.backends.solvers`); this module gives them
the CPU's primitives, numpy operations on host (N, 3) arrays. Three solvers:

* ``jacobi`` with ``dipole_tolerance = 0``: exactly ``dipole_iterations``
  sweeps (the paper's method, 3 sweeps);
* ``jacobi`` with a tolerance: sweeps until the relative change
  ||m^{k+1} - m^k|| / ||m^{k+1}|| falls below it (at most ``dipole_iterations``);
* ``cg``: conjugate gradients on the symmetric matrix I - beta T to a relative
  residual below ``dipole_tolerance`` (at most ``dipole_iterations`` products);
  with a held far field h_held (multirate) the right-hand side is y + beta h_held.

Divergence guard (:mod:`simcore.backends.guard`, shared with the CUDA backend): a
sweep change that grows proves rho(beta T) > 1, where Jacobi cannot converge;
the run stops with a clear error instead of producing runaway moments. CG
stops the same way when I - beta T turns out not to be positive definite.
"""

import numpy as np

from .. import guard, solvers


def norm(a):
    return float(np.sqrt(np.sum(np.square(a, dtype=np.float64))))


def _dot(a, b):
    return float(np.sum(a.astype(np.float64) * b))


def jacobi(p, sweep, m, bufs, step, start=None):
    """Run Jacobi sweeps from ``m`` (N, 3) (:func:`simcore.backends.solvers.jacobi`); returns
    (moments, sweeps done).

    ``sweep(src, dst)`` writes y + beta T src into dst. ``bufs`` are two (N, 3)
    work arrays. ``start`` is the cold start y when ``m`` is already the
    first sweep from it (that sweep counts as done).

    The sweep changes are measured only when something reads them: the
    tolerance test, or the divergence guard, which compares consecutive
    changes and so needs two sweeps or more.
    """
    measured = p.dipole_tolerance > 0 or p.dipole_iterations > 1
    state = {"m": m, "prev": None}

    def one_sweep():
        src = state["m"]
        dst = bufs[1] if src is bufs[0] else bufs[0]
        sweep(src, dst)
        state["m"], state["prev"] = dst, src
        return (norm(dst - src), norm(dst)) if measured else None

    def diverging(_sweeps):
        return guard.worst_particle(state["m"] - state["prev"])

    done, last, size = 0, None, None
    if start is not None:
        done = 1
        if measured:
            last, size = norm(m - start), norm(m)
    done = solvers.jacobi(one_sweep, p.dipole_iterations, p.dipole_tolerance, measured, step, m.dtype,
                          diverging, done, last, size)
    return state["m"], done


def cg(p, sweep, m0, cold, work, step, rhs=None):
    """Conjugate gradients for (I - beta T) m = b from ``m0`` (:func:`simcore.backends.solvers.conjugate_gradients`,
    no preconditioner); returns (moments, products).

    ``sweep(src, dst)`` writes b + beta T src, so (I - beta T) v = v + b - sweep(v).
    b = ``rhs``, or ``cold`` (y) when it is None: y + beta h_held when the
    sweeps add a held far field h_held (multirate). The tolerance is relative
    to ||y|| = ||C_p H0||. ``work``: four (N, 3) arrays. Accumulations are
    float64 and in fixed order. At most ``dipole_iterations`` products (the
    first, r = b - A m0, among them).
    """
    b = cold if rhs is None else rhs
    x, r, d, q = work
    x[...] = m0

    def start():
        sweep(x, q)
        r[...] = q - x  # b - A x
        d[...] = r
        rr = _dot(r, r)
        return rr, rr, _dot(cold, cold)

    def product(beta):
        if beta:
            d[...] *= beta
            d[...] += r
        sweep(d, q)
        q[...] = d + b - q  # A d
        return _dot(d, q)

    def update(alpha):
        x[...] += alpha * d
        r[...] -= alpha * q
        rr = _dot(r, r)
        return rr, rr

    tol = p.dipole_tolerance
    iterations = solvers.conjugate_gradients(
        start, product, update, tol, max(p.dipole_iterations, 1) - 1, step,
        not_reached=lambda done, residual: guard.cg_not_reached(step, tol, done + 1, residual),
        not_definite=lambda: guard.not_positive_definite(step))
    return x, iterations + 1
