"""Solvers for the mutual-dipole moments on the CPU [kernel units].

The mutual model (Eq. 12) is the linear system

    (I - beta T) m = y,      (T m)_i = sum_{j, r_ij < R_c} (3 (m_j.u) u - m_j) / r^3

with beta = chi_eff / 3 (C_p T in SI). One Jacobi sweep is m <- y + beta T m,
so one sweep costs one matrix-vector product. Three solvers:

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

from .. import guard


def norm(a):
    return float(np.sqrt(np.sum(np.square(a, dtype=np.float64))))


def _dot(a, b):
    return float(np.sum(a.astype(np.float64) * b))


def jacobi(p, sweep, m, bufs, step, start=None):
    """Run Jacobi sweeps from ``m`` (N, 3); returns (moments, sweeps done).

    ``sweep(src, dst)`` writes y + beta T src into dst. ``bufs`` are two (N, 3)
    work arrays. ``start`` is the cold start y when ``m`` is already the
    first sweep from it (that sweep counts as done).

    The sweep changes are measured only when something reads them: the
    tolerance test, or the divergence guard, which compares consecutive
    changes and so needs two sweeps or more.
    """
    tol = p.dipole_tolerance
    measure = tol > 0 or p.dipole_iterations > 1
    done = 0 if start is None else 1
    last = norm(m - start) if start is not None and measure else None
    while done < p.dipole_iterations:
        dst = bufs[1] if m is bufs[0] else bufs[0]
        sweep(m, dst)
        done += 1
        if not measure:
            m = dst
            continue
        delta = norm(dst - m)
        if guard.sweep_grew(last, delta, norm(dst), dst.dtype):
            raise guard.diverging_sweeps(step, guard.worst_particle(dst - m), last, delta, done)
        m, last = dst, delta
        if tol > 0 and delta <= tol * norm(m):
            return m, done
    if tol > 0 and p.dipole_iterations > 0:
        raise guard.tolerance_not_reached(step, tol, done, last, norm(m))
    return m, done


def cg(p, sweep, m0, cold, work, step, rhs=None):
    """Conjugate gradients for (I - beta T) m = b from ``m0``; returns (moments, products).

    ``sweep(src, dst)`` writes b + beta T src, so (I - beta T) v = v + b - sweep(v).
    b = ``rhs``, or ``cold`` (y) when it is None: y + beta h_held when the
    sweeps add a held far field h_held (multirate). The tolerance is relative
    to ||y|| = ||C_p H0||. ``work``: four (N, 3) arrays. Accumulations are
    float64 and in fixed order.
    """
    b = cold if rhs is None else rhs
    x, r, d, q = (w for w in work)
    x[...] = m0
    sweep(x, q)
    r[...] = q - x  # b - A x
    d[...] = r
    rr = _dot(r, r)
    ynorm = norm(cold)
    products = 1
    while np.sqrt(rr) > p.dipole_tolerance * ynorm:
        if products >= max(p.dipole_iterations, 1):
            raise guard.cg_not_reached(step, p.dipole_tolerance, products, np.sqrt(rr) / ynorm)
        sweep(d, q)
        q[...] = d + b - q  # A d
        products += 1
        dq = _dot(d, q)
        if dq <= 0:
            raise guard.not_positive_definite(step)
        alpha = rr / dq
        x += alpha * d
        r -= alpha * q
        rr_new = _dot(r, r)
        d *= rr_new / rr
        d += r
        rr = rr_new
    return x, products
