"""The implicit contact stage of time_scheme rosenbrock on the CPU [kernel units].

Each stage of the Rosenbrock-W step (:mod:`simcore.motion`) solves

    (I + s K) k = b,      (K k)_i = sum_{j: r_ij < implicit_range} kappa_ij u_ij (u_ij . (k_i - k_j))

for the free particles, s = gamma dt, kappa_ij the contact stiffness of
:func:`simcore.pairs.contact_stiffness` at x_n and u_ij the pair's unit vector;
a pinned particle's k is its prescribed velocity b_i. The matrix restricted to
the free particles is symmetric positive definite, and
:func:`simcore.solvers.conjugate_gradients` solves it over the primitives
here.

The contact rows are a full CSR list (both directions), each row sorted by j,
built serially from the run's half pair list, so every product sums each row
in one fixed order. Dot products sum fixed chunks of particles, each in order,
then the chunks in order: the bits do not depend on the thread count. One CG
iteration is two parallel passes (:func:`cg_product`, :func:`cg_update`).
"""

import numpy as np
from numba import prange

from .. import motion
from ..jit import cpu_func, cpu_kernel
from ..pairs import contact_stiffness, separation

CHUNK = 512  # particles per partial sum of a dot product (and per parallel task)


@cpu_func
def count_rows(pos, start, index, c64, range2, counts):
    """counts[i] = the number of pairs (i, j) of the half list closer than sqrt(range2) [a]."""
    counts[:] = 0
    n = pos.shape[0]
    for i in range(n):
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c64)
            if dx * dx + dy * dy + dz * dz < range2:
                counts[i] += 1
                counts[j] += 1


@cpu_func
def fill_rows(pos, start, index, m, c64, range2, row_start, row_j, row_w):
    """The full contact rows: row_j the partner, row_w (ux, uy, uz, kappa) of each entry (float64).

    A row gets its partners i < j from the earlier rows' loops, then its own j > i, so that
    each row is sorted by j.
    """
    n = pos.shape[0]
    fill = row_start[:-1].copy()
    for i in range(n):
        for k in range(start[i], start[i + 1]):
            j = np.int64(index[k])
            dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c64)
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < range2:
                r = np.sqrt(r2)
                mi_mj = np.float64(m[i, 0]) * m[j, 0] + np.float64(m[i, 1]) * m[j, 1] + np.float64(m[i, 2]) * m[j, 2]
                kappa = contact_stiffness(mi_mj, r, c64)
                for side in range(2):
                    a = i if side == 0 else j
                    e = fill[a]
                    row_j[e] = j if side == 0 else i
                    row_w[e, 0] = dx / r
                    row_w[e, 1] = dy / r
                    row_w[e, 2] = dz / r
                    row_w[e, 3] = kappa
                    fill[a] = e + 1


@cpu_func
def _row_product(x, i, row_start, row_j, row_w, s):
    """((I + s K) x)_i for a free particle i."""
    ax = x[i, 0]
    ay = x[i, 1]
    az = x[i, 2]
    tx = 0.0
    ty = 0.0
    tz = 0.0
    for e in range(row_start[i], row_start[i + 1]):
        j = row_j[e]
        cx, cy, cz = motion.contact_coupling(row_w[e, 0], row_w[e, 1], row_w[e, 2], row_w[e, 3],
                                             ax - x[j, 0], ay - x[j, 1], az - x[j, 2])
        tx += cx
        ty += cy
        tz += cz
    return ax + s * tx, ay + s * ty, az + s * tz


@cpu_kernel
def cg_start(b, x, row_start, row_j, row_w, pinned, s, r, partial_rr, partial_bb):
    """r = b - (I + s K) x on the free particles (0 on the pinned ones, whose x is set to b);
    per chunk of CHUNK particles the partial sums of r.r and b.b over the free particles."""
    n = b.shape[0]
    for i in range(n):
        if pinned[i] != 0:
            for a in range(3):
                x[i, a] = b[i, a]
    for k in prange(partial_rr.shape[0]):
        rr = 0.0
        bb = 0.0
        for i in range(k * CHUNK, min(n, (k + 1) * CHUNK)):
            if pinned[i] == 0:
                px, py, pz = _row_product(x, i, row_start, row_j, row_w, s)
                r[i, 0] = b[i, 0] - px
                r[i, 1] = b[i, 1] - py
                r[i, 2] = b[i, 2] - pz
                rr += r[i, 0] * r[i, 0] + r[i, 1] * r[i, 1] + r[i, 2] * r[i, 2]
                bb += b[i, 0] * b[i, 0] + b[i, 1] * b[i, 1] + b[i, 2] * b[i, 2]
            else:
                r[i, 0] = 0.0
                r[i, 1] = 0.0
                r[i, 2] = 0.0
        partial_rr[k] = rr
        partial_bb[k] = bb


@cpu_kernel
def cg_product(r, d, q, beta, row_start, row_j, row_w, pinned, s, partial):
    """d = r + beta d and q = (I + s K) d, as q = (I + s K) r + beta q, on the free particles
    (d and q stay 0 on the pinned ones); per chunk the partial sum of d.q."""
    n = r.shape[0]
    for k in prange(partial.shape[0]):
        acc = 0.0
        for i in range(k * CHUNK, min(n, (k + 1) * CHUNK)):
            if pinned[i] == 0:
                px, py, pz = _row_product(r, i, row_start, row_j, row_w, s)
                # r is 0 on the pinned rows, so their terms drop out as d's do
                d[i, 0] = r[i, 0] + beta * d[i, 0]
                d[i, 1] = r[i, 1] + beta * d[i, 1]
                d[i, 2] = r[i, 2] + beta * d[i, 2]
                q[i, 0] = px + beta * q[i, 0]
                q[i, 1] = py + beta * q[i, 1]
                q[i, 2] = pz + beta * q[i, 2]
                acc += d[i, 0] * q[i, 0] + d[i, 1] * q[i, 1] + d[i, 2] * q[i, 2]
            else:
                for a in range(3):
                    d[i, a] = 0.0
                    q[i, a] = 0.0
        partial[k] = acc


@cpu_kernel
def cg_update(x, r, d, q, alpha, partial):
    """x += alpha d, r -= alpha q; per chunk the partial sum of r.r."""
    n = x.shape[0]
    for k in prange(partial.shape[0]):
        acc = 0.0
        for i in range(k * CHUNK, min(n, (k + 1) * CHUNK)):
            for a in range(3):
                x[i, a] += alpha * d[i, a]
                r[i, a] -= alpha * q[i, a]
                acc += r[i, a] * r[i, a]
        partial[k] = acc


def n_chunks(n):
    return max(1, -(-n // CHUNK))


class ContactSolver:
    """The contact stiffness of one step and the conjugate-gradient primitives of its stages.

    :meth:`assemble` builds the rows at x_n from a half pair list; :meth:`solve` then
    returns k (N, 3) float64 for a right-hand side b (N, 3) and a start x0.
    """

    def __init__(self, n):
        self.n = n
        self.counts = np.zeros(n, np.int64)
        self.row_start = np.zeros(n + 1, np.int64)
        self.row_j = np.zeros(0, np.int64)
        self.row_w = np.zeros((0, 4))
        self.work = {name: np.zeros((n, 3)) for name in ("x", "r", "d", "q")}
        self.partial = np.zeros(n_chunks(n))
        self.partial2 = np.zeros(n_chunks(n))
        self.pinned = None
        self.s = 0.0
        self.iterations = 0  # CG iterations so far, for benchmarks

    def assemble(self, pos, start, index, m, pinned, c64, implicit_range, s):
        """The rows of the pairs of the half list (start, index) closer than ``implicit_range`` [a] at
        ``pos`` (N, 3) [a], with the moments ``m`` (N, 3) [m0]; ``s`` = gamma dt [t_u]."""
        count_rows(pos, start, index, c64, implicit_range * implicit_range, self.counts)
        self.row_start[0] = 0
        np.cumsum(self.counts, out=self.row_start[1:])
        size = int(self.row_start[-1])
        if self.row_j.shape[0] < size:
            self.row_j = np.zeros(max(size, 16) * 5 // 4, np.int64)
            self.row_w = np.zeros((self.row_j.shape[0], 4))
        fill_rows(pos, start, index, m, c64, implicit_range * implicit_range, self.row_start, self.row_j, self.row_w)
        self.pinned = pinned
        self.s = float(s)

    def pairs(self) -> int:
        """Contact pairs in the current rows."""
        return int(self.row_start[-1]) // 2

    def solve(self, b, x0, tol, max_iter, step):
        """k with (I + s K) k = b to relative residual ``tol`` (:func:`simcore.solvers.conjugate_gradients`),
        from ``x0``; the pinned particles' k is b. Returns the work array that holds k."""
        from ..solvers import conjugate_gradients

        w = self.work
        x, r, d, q = w["x"], w["r"], w["d"], w["q"]
        pinned, partial, partial2 = self.pinned, self.partial, self.partial2
        rows = (self.row_start, self.row_j, self.row_w, pinned, self.s)
        x[...] = x0

        def start():
            cg_start(b, x, *rows, r, partial, partial2)
            d[...] = 0.0
            q[...] = 0.0
            return float(np.sum(partial)), float(np.sum(partial2))

        def product(beta):
            cg_product(r, d, q, beta, *rows, partial)
            return float(np.sum(partial))

        def update(alpha):
            cg_update(x, r, d, q, alpha, partial)
            return float(np.sum(partial))

        self.iterations += conjugate_gradients(start, product, update, tol, max_iter, step)
        return x
