"""The implicit contact stage of time_scheme rosenbrock on the CPU [kernel units].

Each stage of the Rosenbrock-W step (:mod:`simcore.model.motion`) solves

    (I + s K) k = b,      (K k)_i = sum_{j: r_ij < implicit_range} kappa_ij u_ij (u_ij . (k_i - k_j))

for the free particles, s = gamma dt, kappa_ij the contact stiffness of
:func:`simcore.model.pairs.contact_stiffness` at x_n and u_ij the pair's unit vector;
a pinned particle's k is its prescribed velocity b_i. The matrix restricted to
the free particles is symmetric positive definite, and
:func:`simcore.backends.solvers.conjugate_gradients` solves it over the primitives
here.

The contact rows are a full CSR list (both directions), each row sorted by j:
per entry the partner and g = sqrt(kappa) u (float64), so that a pair's term is
g (g . (k_i - k_j)). They are built from the run's half pair list, the pairs in
range found and weighed in parallel over its rows, then turned into full rows
in one serial pass, so every product sums each row in one fixed order. Dot products sum fixed chunks of particles, each in order,
then the chunks in order: the bits do not depend on the thread count. One CG
iteration is two parallel passes (:func:`cg_product`, :func:`cg_update`). The
preconditioner M is block Jacobi: each free particle's 3x3 diagonal block of
I + s K, inverted once per step (:func:`block_inverses`); it cuts the
iterations by 20-30 % on chain states.
"""

import numpy as np
from numba import prange

from ...model import motion
from ...jit import cpu_func, cpu_kernel, shared
from ...model.pairs import contact_stiffness, separation
from .neighbors import max_displacement2

CHUNK = 512  # particles per partial sum of a dot product (and per parallel task)
MARGIN = 0.5  # [a] candidate pairs: within implicit_range + MARGIN when found


@cpu_kernel
def count_own(pos, start, index, c64, range2, own):
    """own[i] = the pairs (i, j > i) of half row i closer than sqrt(range2) [a]."""
    n = pos.shape[0]
    for i in prange(n):
        cnt = 0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c64)
            if dx * dx + dy * dy + dz * dz < range2:
                cnt += 1
        own[i] = cnt


@cpu_kernel
def weigh(pos, m, c64, range2, s, row_start, row_j, row_g, minv):
    """g = sqrt(kappa) u at ``pos`` (N, 3) [a] of every entry of the full rows (0 for a pair at or
    beyond sqrt(range2) [a]), and each particle's preconditioner ``minv``: the six entries of
    (I + s sum_e g_e g_e^T)^-1 over its row. Each row weighs its own entries: g of (j, i) is exactly
    -g of (i, j) (the separation is antisymmetric, m_i.m_j symmetric), so g g^T and every product
    are those of rows filled from the half pairs."""
    n = pos.shape[0]
    for i in prange(n):
        a00 = a11 = a22 = 1.0  # the identity
        a01 = a02 = a12 = 0.0
        for e in range(row_start[i], row_start[i + 1]):
            j = row_j[e]
            dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c64)
            r2 = dx * dx + dy * dy + dz * dz
            gx = 0.0
            gy = 0.0
            gz = 0.0
            if r2 < range2:
                r = np.sqrt(r2)
                mi_mj = np.float64(m[i, 0]) * m[j, 0] + np.float64(m[i, 1]) * m[j, 1] + np.float64(m[i, 2]) * m[j, 2]
                w = np.sqrt(contact_stiffness(mi_mj, r, c64)) / r
                gx = w * dx
                gy = w * dy
                gz = w * dz
            row_g[e, 0] = gx
            row_g[e, 1] = gy
            row_g[e, 2] = gz
            a00, a01, a02, a11, a12, a22 = motion.block_add(a00, a01, a02, a11, a12, a22, s, gx, gy, gz)
        b = motion.sym3_inverse(a00, a01, a02, a11, a12, a22)
        for k in range(6):
            minv[i, k] = b[k]


@cpu_kernel
def candidate_pairs(pos, start, index, c64, range2, own_start, half_j):
    """The partners j > i of every half row i closer than sqrt(range2) [a], in row order."""
    n = pos.shape[0]
    for i in prange(n):
        e = own_start[i]
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c64)
            if dx * dx + dy * dy + dz * dz < range2:
                half_j[e] = j
                e += 1


@cpu_func
def full_rows(own_start, half_j, half_g, counts, row_start, row_j, row_g):
    """The full rows (both directions) from the half pairs: row i holds its partners below i (in
    their order), then its own above i, so that each row is sorted by partner."""
    n = counts.shape[0]
    counts[:] = 0
    for i in range(n):
        for e in range(own_start[i], own_start[i + 1]):
            counts[i] += 1
            counts[half_j[e]] += 1
    row_start[0] = 0
    for i in range(n):
        row_start[i + 1] = row_start[i] + counts[i]
    fill = row_start[:-1].copy()
    for i in range(n):
        for e in range(own_start[i], own_start[i + 1]):
            j = np.int64(half_j[e])
            for a, b in ((i, j), (j, i)):
                f = fill[a]
                row_j[f] = b
                row_g[f, 0] = half_g[e, 0]
                row_g[f, 1] = half_g[e, 1]
                row_g[f, 2] = half_g[e, 2]
                fill[a] = f + 1


@shared
def _row_product(x, i, row_start, row_j, row_w, s):
    """((I + s K) x)_i for a free particle i."""
    ax = x[i, 0]
    ay = x[i, 1]
    az = x[i, 2]
    tx = ty = tz = 0.0
    for e in range(row_start[i], row_start[i + 1]):
        tx, ty, tz = motion.coupling_add(tx, ty, tz, row_w[e, 0], row_w[e, 1], row_w[e, 2], ax, ay, az, x, row_j[e])
    return ax + s * tx, ay + s * ty, az + s * tz


@cpu_func
def _total(partial):
    """The sum of the chunks' partial sums, in chunk order."""
    acc = 0.0
    for k in range(partial.shape[0]):
        acc += partial[k]
    return acc


@cpu_kernel
def cg_start(b, x0, x, row_start, row_j, row_w, pinned, s, minv, r, z, d, q, partial_rz, partial_rr, partial_bb):
    """x = x0 on the free particles and b on the pinned ones; r = b - (I + s K) x and z = M r on the
    free particles (0 on the pinned ones), d = q = 0. Returns (r.z, r.r, b.b) over the free
    particles: per chunk of CHUNK particles in order, then the chunks in order."""
    n = b.shape[0]
    for i in prange(n):
        for a in range(3):
            x[i, a] = x0[i, a] if pinned[i] == 0 else b[i, a]
            d[i, a] = 0.0
            q[i, a] = 0.0
    for k in prange(partial_rr.shape[0]):
        rz = 0.0
        rr = 0.0
        bb = 0.0
        for i in range(k * CHUNK, min(n, (k + 1) * CHUNK)):
            if pinned[i] == 0:
                px, py, pz = _row_product(x, i, row_start, row_j, row_w, s)
                t_rz, t_rr, t_bb = motion.residual_row(b, i, px, py, pz, minv, r, z)
                rz += t_rz
                rr += t_rr
                bb += t_bb
            else:
                for a in range(3):
                    r[i, a] = 0.0
                    z[i, a] = 0.0
        partial_rz[k] = rz
        partial_rr[k] = rr
        partial_bb[k] = bb
    return _total(partial_rz), _total(partial_rr), _total(partial_bb)


@cpu_kernel
def cg_product(z, d, q, beta, row_start, row_j, row_w, pinned, s, partial):
    """d = z + beta d and q = (I + s K) d, as q = (I + s K) z + beta q, on the free particles
    (d and q stay 0 on the pinned ones); returns d.q (per chunk, then over the chunks in order)."""
    n = z.shape[0]
    for k in prange(partial.shape[0]):
        acc = 0.0
        for i in range(k * CHUNK, min(n, (k + 1) * CHUNK)):
            if pinned[i] == 0:
                px, py, pz = _row_product(z, i, row_start, row_j, row_w, s)
                # z is 0 on the pinned rows, so their terms drop out as d's do
                acc += motion.direction_row(z, d, q, i, beta, px, py, pz)
            else:
                for a in range(3):
                    d[i, a] = 0.0
                    q[i, a] = 0.0
        partial[k] = acc
    return _total(partial)


@cpu_kernel
def cg_update(x, r, z, d, q, alpha, minv, pinned, partial_rz, partial_rr):
    """x += alpha d, r -= alpha q, z = M r; returns (r.z, r.r) (per chunk, then over the chunks in order)."""
    n = x.shape[0]
    for k in prange(partial_rr.shape[0]):
        rz = 0.0
        rr = 0.0
        for i in range(k * CHUNK, min(n, (k + 1) * CHUNK)):
            if pinned[i] == 0:
                t_rz, t_rr = motion.update_row(x, r, z, d, q, i, alpha, minv)
                rz += t_rz
                rr += t_rr
        partial_rz[k] = rz
        partial_rr[k] = rr
    return _total(partial_rz), _total(partial_rr)


def n_chunks(n):
    return max(1, -(-n // CHUNK))


class ContactSolver:
    """The contact stiffness of one step and the conjugate-gradient primitives of its stages.

    :meth:`assemble` builds the rows at x_n from a half pair list; :meth:`solve` then
    returns k (N, 3) float64 for a right-hand side b (N, 3) and a start x0.
    """

    def __init__(self, n):
        self.n = n
        self.own = np.zeros(n, np.int64)
        self.own_start = np.zeros(n + 1, np.int64)
        self.counts = np.zeros(n, np.int64)
        self.row_start = np.zeros(n + 1, np.int64)
        self.half_j = np.zeros(0, np.int32)
        self.half_g = np.zeros((0, 3))
        self.row_j = np.zeros(0, np.int32)
        self.row_w = np.zeros((0, 3))
        self.work = {name: np.zeros((n, 3)) for name in ("x", "r", "z", "d", "q")}
        self.minv = np.zeros((n, 6))  # the block-Jacobi preconditioner, six entries per particle
        self.partial = [np.zeros(n_chunks(n)) for _ in range(3)]
        self.pinned = None
        self.s = 0.0
        self.ref = None  # positions at which the candidate pairs were found
        self.carry = [None, None]  # each stage's k - b of the last step: the next solve's start (state)
        self.version = None  # the pair list they came from
        self.iterations = 0  # CG iterations so far, for benchmarks

    def assemble(self, pos, start, index, m, pinned, c64, implicit_range, s, version=None):
        """The rows of the pairs of the half list (start, index) closer than ``implicit_range`` [a] at
        ``pos`` (N, 3) [a], with the moments ``m`` (N, 3) [m0]; ``s`` = gamma dt [t_u].

        The rows' pairs are the candidates within ``implicit_range`` + :data:`MARGIN`, found when
        the pair list changes (``version``: any value that changes with it) or a particle has
        moved MARGIN / 2 since they were found; each step only weighs them (:func:`weigh`)."""
        moved = self.ref is not None and float(max_displacement2(pos, self.ref, c64)) > (0.5 * MARGIN) ** 2
        if version is None or version != self.version or moved:
            self._candidates(pos, start, index, c64, implicit_range + MARGIN)
            self.version = version
        self.pinned = pinned
        self.s = float(s)
        weigh(pos, m, c64, implicit_range * implicit_range, self.s, self.row_start, self.row_j, self.row_w, self.minv)

    def _candidates(self, pos, start, index, c64, radius):
        """The full rows of the half list's pairs closer than ``radius`` [a] at ``pos`` (the
        reference of the displacement test)."""
        range2 = radius * radius
        count_own(pos, start, index, c64, range2, self.own)
        self.own_start[0] = 0
        np.cumsum(self.own, out=self.own_start[1:])
        size = int(self.own_start[-1])
        if self.half_j.shape[0] < size:
            cap = max(size, 16) * 5 // 4
            self.half_j, self.half_g = np.zeros(cap, np.int32), np.zeros((cap, 3))
            self.row_j, self.row_w = np.zeros(2 * cap, np.int32), np.zeros((2 * cap, 3))
        candidate_pairs(pos, start, index, c64, range2, self.own_start, self.half_j)
        full_rows(self.own_start, self.half_j, self.half_g, self.counts, self.row_start, self.row_j, self.row_w)
        self.ref = pos.copy()

    def pairs(self) -> int:
        """Pairs in the current rows closer than the implicit range (a nonzero weight)."""
        g = self.row_w[:int(self.row_start[-1])]
        return int(np.count_nonzero(np.any(g != 0.0, axis=1))) // 2

    def solve(self, b, stage, tol, max_iter, step):
        """k with (I + s K) k = b to relative residual ``tol`` (:func:`simcore.backends.solvers.conjugate_gradients`,
        preconditioned by each particle's diagonal block); the pinned particles' k is b. The solve
        starts from b plus ``carry[stage]``, the correction k - b of the same stage one step before
        (stage 0 or 1), or from b. Returns the work array that holds k."""
        from ..solvers import conjugate_gradients

        w = self.work
        x, r, z, d, q = w["x"], w["r"], w["z"], w["d"], w["q"]
        pinned, minv, (p1, p2, p3) = self.pinned, self.minv, self.partial
        rows = (self.row_start, self.row_j, self.row_w, pinned, self.s)
        carry = self.carry[stage]
        x0 = b if carry is None else b + carry

        def start():
            return cg_start(b, x0, x, *rows, minv, r, z, d, q, p1, p2, p3)

        def product(beta):
            return cg_product(z, d, q, beta, *rows, p1)

        def update(alpha):
            return cg_update(x, r, z, d, q, alpha, minv, pinned, p1, p2)

        self.iterations += conjugate_gradients(start, product, update, tol, max_iter, step)
        self.carry[stage] = x - b
        return x
