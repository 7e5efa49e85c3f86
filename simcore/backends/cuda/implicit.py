"""The implicit contact stage of time_scheme rosenbrock on the GPU [kernel units].

The same system as :mod:`simcore.backends.cpu.implicit`, (I + s K) k = b over the free
particles (a pinned particle's k is b), solved by the same algorithm
(:func:`simcore.backends.solvers.conjugate_gradients`) over these kernels. The contact
rows are per particle i the entries of i's neighbour row (ascending j) closer
than ``implicit_range``: ``row_j`` (cap, N) int32, ``row_w`` (3, cap, N)
float64 (g = sqrt(kappa) u), ``n_row`` (N,); a row longer than the capacity
only counts, and ``row_max`` gets the longest, so that the host reallocates.
Vectors are (N, 3) float64; each kernel that reduces writes one float64 partial
sum per block, which the host adds in a fixed order (deterministic, no atomics).
The preconditioner is block Jacobi, each particle's 3x3 diagonal block inverted
once per step, as on the CPU.
"""

import math

import numpy as np
from numba import cuda

from .device import BLOCK, device, formulas, grid, kernel
from .kernels import block_partial, displacement2, finish_step, get3, put3

separation = formulas.separation
contact_stiffness = formulas.contact_stiffness
coupling_add = formulas.coupling_add
sym3_inverse = formulas.sym3_inverse
block_add = formulas.block_add
residual_row = formulas.residual_row
direction_row = formulas.direction_row
update_row = formulas.update_row
predict = formulas.predict
correct = formulas.correct


@kernel
def contact_rows(pos, nbr, n_nbr, m, cg, range2, row_j, row_w, n_row, row_max):
    """The contact rows at ``pos`` (N, 3) [a] with the moments ``m`` (N, 3) [m0]."""
    i = cuda.grid(1)
    if i < pos.shape[0]:
        cap = row_j.shape[0]
        xi, yi, zi = get3(pos, i)
        cnt = 0
        for k in range(n_nbr[i]):
            j = nbr[k, i]
            dx, dy, dz = separation(xi, yi, zi, pos[j, 0], pos[j, 1], pos[j, 2], cg)
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < range2:
                if cnt < cap:
                    r = math.sqrt(r2)
                    mi_mj = (np.float64(m[i, 0]) * m[j, 0] + np.float64(m[i, 1]) * m[j, 1]
                             + np.float64(m[i, 2]) * m[j, 2])
                    w = math.sqrt(contact_stiffness(mi_mj, r, cg)) / r
                    row_j[cnt, i] = j
                    row_w[0, cnt, i] = w * dx
                    row_w[1, cnt, i] = w * dy
                    row_w[2, cnt, i] = w * dz
                cnt += 1
        n_row[i] = cnt
        cuda.atomic.max(row_max, 0, cnt)


@device
def row_product(x, i, row_j, row_w, n_row, s):
    """((I + s K) x)_i for a free particle i."""
    ax, ay, az = get3(x, i)
    tx = ty = tz = 0.0
    for e in range(n_row[i]):
        tx, ty, tz = coupling_add(tx, ty, tz, row_w[0, e, i], row_w[1, e, i], row_w[2, e, i], ax, ay, az, x,
                                  row_j[e, i])
    return ax + s * tx, ay + s * ty, az + s * tz


@kernel
def block_inverses(row_w, n_row, s, out):
    """out[i] = the six entries of (I + s sum_e g_e g_e^T)^-1 over row i (the preconditioner)."""
    i = cuda.grid(1)
    if i < out.shape[0]:
        a00 = a11 = a22 = 1.0  # the identity
        a01 = a02 = a12 = 0.0
        for e in range(n_row[i]):
            a00, a01, a02, a11, a12, a22 = block_add(a00, a01, a02, a11, a12, a22, s,
                                                     row_w[0, e, i], row_w[1, e, i], row_w[2, e, i])
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4], out[i, 5] = sym3_inverse(
            a00, a01, a02, a11, a12, a22)


@kernel
def start_x(carry, b, pinned, use_carry, x):
    """x = b + carry (``use_carry``) or b on the free particles, b on the pinned ones."""
    i = cuda.grid(1)
    if i < x.shape[0]:
        for a in range(3):
            x[i, a] = b[i, a] + carry[i, a] if (pinned[i] == 0 and use_carry) else b[i, a]


@kernel
def keep_carry(x, b, carry):
    """carry = x - b: the correction the next step's solve of the same stage starts from."""
    i = cuda.grid(1)
    if i < x.shape[0]:
        for a in range(3):
            carry[i, a] = x[i, a] - b[i, a]


@kernel
def cg_start(b, x, row_j, row_w, n_row, pinned, s, minv, r, z, d, q, partial_rz, partial_rr, partial_bb):
    """r = b - (I + s K) x and z = M r on the free particles (0 on the pinned ones), d = q = 0;
    per block the partial sums of r.z, r.r and b.b over the free particles."""
    i = cuda.grid(1)
    rz = 0.0
    rr = 0.0
    bb = 0.0
    if i < x.shape[0]:
        if pinned[i] == 0:
            px, py, pz = row_product(x, i, row_j, row_w, n_row, s)
            rz, rr, bb = residual_row(b, i, px, py, pz, minv, r, z)
        else:
            for a in range(3):
                r[i, a] = 0.0
                z[i, a] = 0.0
        for a in range(3):
            d[i, a] = 0.0
            q[i, a] = 0.0
    block_partial(rz, partial_rz)
    cuda.syncthreads()
    block_partial(rr, partial_rr)
    cuda.syncthreads()
    block_partial(bb, partial_bb)


@kernel
def cg_product(z, d, q, beta, row_j, row_w, n_row, pinned, s, partial):
    """d = z + beta d and q = (I + s K) d, as (I + s K) z + beta q, on the free particles;
    per block the partial sum of d.q."""
    i = cuda.grid(1)
    acc = 0.0
    if i < z.shape[0] and pinned[i] == 0:
        px, py, pz = row_product(z, i, row_j, row_w, n_row, s)
        acc = direction_row(z, d, q, i, beta, px, py, pz)
    block_partial(acc, partial)


@kernel
def cg_update(x, r, z, d, q, alpha, minv, pinned, partial_rz, partial_rr):
    """x += alpha d, r -= alpha q, z = M r; per block the partial sums of r.z and r.r."""
    i = cuda.grid(1)
    rz = 0.0
    rr = 0.0
    if i < x.shape[0] and pinned[i] == 0:
        rz, rr = update_row(x, r, z, d, q, i, alpha, minv)
    block_partial(rz, partial_rz)
    cuda.syncthreads()
    block_partial(rr, partial_rr)


@kernel
def velocity_rows(vel, out):
    """out (N, 3) = vel (3, N)."""
    i = cuda.grid(1)
    if i < out.shape[0]:
        for a in range(3):
            out[i, a] = vel[a, i]


@kernel
def stage_predict(pos, k1, cg, x_pred, ref, lim2, flag):
    """x~ = wrap(x_n + dt k1); flag[0] = 1 when x~ left the list's skin."""
    i = cuda.grid(1)
    if i < pos.shape[0]:
        px, py, pz = predict(pos[i, 0], pos[i, 1], pos[i, 2], k1[i, 0], k1[i, 1], k1[i, 2], cg)
        put3(x_pred, i, px, py, pz)
        if displacement2(px, py, pz, ref, i, cg) > lim2:
            flag[0] = 1


@kernel
def stage_correct(pos, k1, k2, pinned, cg, pos_new, pinned_new, ref, lim2, report, held, far_lim2):
    """x_{n+1} = wrap(x_n + (dt / 2) (3 k1 + k2)) and wall pinning; the flags of the Heun corrector."""
    i = cuda.grid(1)
    if i < pos.shape[0]:
        x, y, z = correct(pos[i, 0], pos[i, 1], pos[i, 2], 3.0 * k1[i, 0], 3.0 * k1[i, 1], 3.0 * k1[i, 2],
                          k2[i, 0], k2[i, 1], k2[i, 2], cg)
        finish_step(i, x, y, z, pinned, cg, pos_new, pinned_new, ref, lim2, report, held, far_lim2)


class ContactSolver:
    """The contact rows of one step on the device and the CG primitives of its stages."""

    def __init__(self, n, capacity=16):
        self.n = n
        self._rows(capacity)
        self.work = {name: cuda.device_array((n, 3), np.float64) for name in ("x", "r", "z", "d", "q", "k1", "b")}
        self.minv = cuda.device_array((n, 6), np.float64)  # the block-Jacobi preconditioner
        self.partial = [cuda.device_array(grid(n), np.float64) for _ in range(3)]
        self.row_max = cuda.device_array(1, np.int32)
        self.carry = [cuda.device_array((n, 3), np.float64), cuda.device_array((n, 3), np.float64)]
        self.carried = False  # whether carry holds the last step's corrections (state)
        self.flag = cuda.device_array(1, np.int32)
        self.iterations = 0

    def _rows(self, capacity):
        self.row_j = cuda.device_array((capacity, self.n), np.int32)
        self.row_w = cuda.device_array((3, capacity, self.n), np.float64)
        self.n_row = cuda.device_array(self.n, np.int32)

    def assemble(self, pos, nbr, n_nbr, m, pinned, cg, implicit_range, s):
        """The rows of the neighbour rows (nbr, n_nbr) closer than ``implicit_range`` [a] at ``pos``."""
        from .cells import REALLOC_SLACK, _round_up, fill

        n = self.n
        while True:
            fill[1, 1](self.row_max, 0)
            contact_rows[grid(n), BLOCK](pos, nbr, n_nbr, m, cg, implicit_range * implicit_range, self.row_j,
                                         self.row_w, self.n_row, self.row_max)
            longest = int(self.row_max.copy_to_host()[0])
            if longest <= self.row_j.shape[0]:
                break
            self._rows(_round_up(REALLOC_SLACK * longest + 4))
        self.pinned, self.s = pinned, float(s)
        block_inverses[grid(n), BLOCK](self.row_w, self.n_row, self.s, self.minv)

    def solve(self, b, stage, tol, max_iter, step):
        """k with (I + s K) k = b to relative residual ``tol`` (device (N, 3) arrays), preconditioned
        by each particle's diagonal block, from b plus the last step's correction of the same stage
        (0 or 1), as on the CPU; returns the device array that holds k."""
        from ..solvers import conjugate_gradients

        w, n = self.work, self.n
        x, r, z, d, q = w["x"], w["r"], w["z"], w["d"], w["q"]
        rows = (self.row_j, self.row_w, self.n_row, self.pinned, self.s)
        p1, p2, p3 = self.partial
        blocks = grid(n)
        start_x[blocks, BLOCK](self.carry[stage], b, self.pinned, 1 if self.carried else 0, x)

        def total(partial):
            return float(np.sum(partial.copy_to_host()))

        def start():
            cg_start[blocks, BLOCK](b, x, *rows, self.minv, r, z, d, q, p1, p2, p3)
            return total(p1), total(p2), total(p3)

        def product(beta):
            cg_product[blocks, BLOCK](z, d, q, beta, *rows, p1)
            return total(p1)

        def update(alpha):
            cg_update[blocks, BLOCK](x, r, z, d, q, alpha, self.minv, self.pinned, p1, p2)
            return total(p1), total(p2)

        self.iterations += conjugate_gradients(start, product, update, tol, max_iter, step)
        keep_carry[blocks, BLOCK](x, b, self.carry[stage])
        if stage == 1:
            self.carried = True
        return x
