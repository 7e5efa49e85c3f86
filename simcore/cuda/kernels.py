"""The CUDA kernels of one Heun step: dipole sweeps, forces, stages, measurements.

One thread per particle i; each sums i's terms over its neighbour row in
ascending j (the rows are sorted), exactly like the CPU loops of
:mod:`simcore.cpu.kernels`, so float64 agrees with the CPU to rounding.

Precision: positions, velocities and the Heun stages are float64 whatever
the run's precision; moments, fields and pair forces are in the run's
precision (``real``). A separation r_i - r_j is taken in float64 (the shared
``separation`` with the float64 constants ``cg``) and rounded once to
``real`` before the pair formulas (constants ``c``), so a float32 run keeps
float32's relative accuracy in every pair term while no motion is lost to
the rounding of positions up to h ~ 250 a (docs/cuda.md, "float32").

Shapes: positions (N, 3) float64 [a], moments (N, 3) [m0], forces (3, N)
[F_u] (per-particle only, so stored by component for coalesced writes),
velocities (3, N) float64 [a / t_u], pinned (N,) int8, neighbour list
``nbr`` (cap, N) int32 with row lengths ``n_nbr`` (N,).

``report`` (float64) collects what the host reads after each evaluation, in
one transfer: REBUILD (1 when some particle of the new positions left the
list's skin), the smallest index with a non-finite force (BAD_FORCE), with a
neighbour closer than one radius (CLOSE), with a non-finite new position
(BAD_POS), N when none; then per dipole sweep k the sums over particles of
|m^k - m^(k-1)|^2 and |m^k|^2 at SWEEP + 2k, SWEEP + 2k + 1, for the
divergence guard of the Jacobi sweeps.
"""

import functools
import math

import numpy as np
from numba import cuda, float64

from .device import BLOCK, REDUCE_BLOCK, device, formulas, kernel

REBUILD, BAD_FORCE, CLOSE, BAD_POS, SWEEP = 0, 1, 2, 3, 4

separation = formulas.separation
wrap = formulas.wrap
dipole_field = formulas.dipole_field
pair_force = formulas.pair_force


def report_size(sweeps):
    """Length of the report array for ``sweeps`` dipole sweeps per evaluation."""
    return SWEEP + 2 * max(1, sweeps)


@kernel
def reset_report(report, n):
    """REBUILD = 0, the first-bad-particle slots = n, the sweep sums = 0 (one block)."""
    k = cuda.threadIdx.x
    while k < report.shape[0]:
        report[k] = n if BAD_FORCE <= k <= BAD_POS else 0.0
        k += cuda.blockDim.x


@device
def block_add2(sa, sb, a, b, out, k):
    """out[k] += sum of a and out[k + 1] += sum of b over the thread block.

    Tree reduction in the shared arrays ``sa``, ``sb`` (one float64 per
    thread; blockDim.x a power of two), then one atomic add per block. Every
    thread of the block must call it.
    """
    t = cuda.threadIdx.x
    sa[t] = a
    sb[t] = b
    cuda.syncthreads()
    s = cuda.blockDim.x // 2
    while s > 0:
        if t < s:
            sa[t] += sa[t + s]
            sb[t] += sb[t + s]
        cuda.syncthreads()
        s //= 2
    if t == 0:
        cuda.atomic.add(out, k, sa[0])
        cuda.atomic.add(out, k + 1, sb[0])


@device
def velocity(p, y, fx, fy, fz, cg):
    """Overdamped velocity (Eq. 18) [a / t_u], float64: gamma y x + F free,
    gamma h x on the top wall, 0 on the bottom wall."""
    if p == 0:
        return cg.gamma * y + np.float64(fx), np.float64(fy), np.float64(fz)
    if p > 0:
        return cg.gamma * cg.h, cg.zero, cg.zero
    return cg.zero, cg.zero, cg.zero


@device
def left_skin(x, y, z, ref, i, lim2, cg):
    """True when (x, y, z) is farther than sqrt(lim2) from ref[i] (minimum image)."""
    dx, dy, dz = separation(x, y, z, ref[i, 0], ref[i, 1], ref[i, 2], cg)
    return dx * dx + dy * dy + dz * dz > lim2


@kernel
def plate_sums(force, pinned, out):
    """out[0] += sum of F_x over top-pinned, out[1] += over bottom-pinned particles (float64).

    ``force`` (3, N); launch with REDUCE_BLOCK threads per block; ``out`` (2,) zeroed first.
    """
    sa = cuda.shared.array(REDUCE_BLOCK, float64)
    sb = cuda.shared.array(REDUCE_BLOCK, float64)
    i = cuda.grid(1)
    a = 0.0
    b = 0.0
    if i < pinned.shape[0]:
        p = pinned[i]
        if p > 0:
            a = np.float64(force[0, i])
        elif p < 0:
            b = np.float64(force[0, i])
    block_add2(sa, sb, a, b, out, 0)


@kernel
def bulk_sums(force, pos, pinned, out, k):
    """out[k] += sum_i y_i F_i,x over every particle [a F_u], out[k + 1] += sum of F_y over
    the top-pinned particles [F_u] (float64).

    ``force`` (3, N), ``pos`` (N, 3); launch with REDUCE_BLOCK threads per block;
    ``out[k:k + 2]`` zeroed first.
    """
    sa = cuda.shared.array(REDUCE_BLOCK, float64)
    sb = cuda.shared.array(REDUCE_BLOCK, float64)
    i = cuda.grid(1)
    a = 0.0
    b = 0.0
    if i < pinned.shape[0]:
        a = pos[i, 1] * np.float64(force[0, i])
        if pinned[i] > 0:
            b = np.float64(force[1, i])
    block_add2(sa, sb, a, b, out, k)


@functools.lru_cache(maxsize=None)
def for_precision(name):
    """The kernels whose pair arithmetic runs in ``name`` ('float32' or 'float64')."""
    real = np.float32 if name == "float32" else np.float64

    @device
    def rel(xi, yi, zi, pos, j, cg):
        """r_i - r_j in float64 (minimum image), rounded once to the run's precision."""
        dx, dy, dz = separation(xi, yi, zi, pos[j, 0], pos[j, 1], pos[j, 2], cg)
        return real(dx), real(dy), real(dz)

    @kernel
    def dipole_sweep(pos, m_old, m_new, nbr, n_nbr, cg, c, report, k_slot):
        """One Jacobi sweep of Eq. 12: m_i = y + beta sum_j H(r_ij; m_j^old) [m0].

        Adds sum |m_new - m_old|^2 and sum |m_new|^2 to report[k_slot], report[k_slot + 1].
        Launch with BLOCK threads per block.
        """
        sa = cuda.shared.array(BLOCK, float64)
        sb = cuda.shared.array(BLOCK, float64)
        i = cuda.grid(1)
        d2 = 0.0
        m2 = 0.0
        if i < pos.shape[0]:
            hx = c.zero
            hy = c.zero
            hz = c.zero
            xi = pos[i, 0]
            yi = pos[i, 1]
            zi = pos[i, 2]
            for k in range(n_nbr[i]):
                j = nbr[k, i]
                dx, dy, dz = rel(xi, yi, zi, pos, j, cg)
                r2 = dx * dx + dy * dy + dz * dz
                if r2 < c.rc2:
                    inv_r = c.one / math.sqrt(r2)
                    fx, fy, fz = dipole_field(
                        m_old[j, 0], m_old[j, 1], m_old[j, 2], dx * inv_r, dy * inv_r, dz * inv_r, inv_r, c
                    )
                    hx += fx
                    hy += fy
                    hz += fz
            mx = c.beta * hx
            my = c.one + c.beta * hy
            mz = c.beta * hz
            m_new[i, 0] = mx
            m_new[i, 1] = my
            m_new[i, 2] = mz
            ex = np.float64(mx - m_old[i, 0])
            ey = np.float64(my - m_old[i, 1])
            ez = np.float64(mz - m_old[i, 2])
            d2 = ex * ex + ey * ey + ez * ez
            m2 = np.float64(mx) * mx + np.float64(my) * my + np.float64(mz) * mz
        block_add2(sa, sb, d2, m2, report, k_slot)

    @device
    def force_on(i, xi, yi, zi, pos, m, nbr, n_nbr, rep_inv_r, cg, c):
        """(F_x, F_y, F_z) [F_u] on particle i at (xi, yi, zi), and its nearest r^2 [a^2].

        The contact exponential acts where 1/r > ``rep_inv_r`` (0: all of R_c);
        beyond, r = inf drops it, as on the CPU (``repulsion_cutoff``).
        """
        fx = c.zero
        fy = c.zero
        fz = c.zero
        best = c.rc2
        mix = m[i, 0]
        miy = m[i, 1]
        miz = m[i, 2]
        for k in range(n_nbr[i]):
            j = nbr[k, i]
            dx, dy, dz = rel(xi, yi, zi, pos, j, cg)
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < c.rc2:
                inv_r = c.one / math.sqrt(r2)
                r = c.one / inv_r if inv_r > rep_inv_r else c.inf
                gx, gy, gz = pair_force(
                    mix, miy, miz, m[j, 0], m[j, 1], m[j, 2],
                    dx * inv_r, dy * inv_r, dz * inv_r, r, inv_r, c,
                )
                fx += gx
                fy += gy
                fz += gz
                if r2 < best:
                    best = r2
        return fx, fy, fz, best

    @device
    def check_force(i, fx, fy, fz, best, c, report):
        if not (math.isfinite(fx) and math.isfinite(fy) and math.isfinite(fz)):
            cuda.atomic.min(report, BAD_FORCE, np.float64(i))
        if best < c.one:
            cuda.atomic.min(report, CLOSE, np.float64(i))

    @kernel
    def forces_predict(pos, m, nbr, n_nbr, rep_inv_r, pinned, cg, c, force, vel, x_pred, ref, lim2, report):
        """First Heun evaluation at x_n: forces, v1 = V(x_n), x~ = wrap(x_n + dt v1).

        Flags REBUILD when x~ left the list's skin.
        """
        i = cuda.grid(1)
        if i < pos.shape[0]:
            xi = pos[i, 0]
            yi = pos[i, 1]
            zi = pos[i, 2]
            fx, fy, fz, best = force_on(i, xi, yi, zi, pos, m, nbr, n_nbr, rep_inv_r, cg, c)
            force[0, i] = fx
            force[1, i] = fy
            force[2, i] = fz
            check_force(i, fx, fy, fz, best, c, report)
            vx, vy, vz = velocity(pinned[i], yi, fx, fy, fz, cg)
            vel[0, i] = vx
            vel[1, i] = vy
            vel[2, i] = vz
            px = wrap(xi + cg.dt * vx, cg)
            py = yi + cg.dt * vy
            pz = wrap(zi + cg.dt * vz, cg)
            x_pred[i, 0] = px
            x_pred[i, 1] = py
            x_pred[i, 2] = pz
            if left_skin(px, py, pz, ref, i, lim2, cg):
                report[REBUILD] = 1.0

    @kernel
    def forces_correct(x_pred, m, nbr, n_nbr, rep_inv_r, pos, vel, pinned, cg, c, pos_new, pinned_new, ref, lim2,
                       report):
        """Second evaluation at x~, v2 = V(x~), corrector and wall pinning.

        x_{n+1} = wrap(x_n + dt (v1 + v2) / 2); a free particle with y <= a
        (y >= h - a) is set there and pinned to the bottom (top) wall.
        Writes ``pos_new`` and ``pinned_new``; flags REBUILD and BAD_POS.
        """
        i = cuda.grid(1)
        if i < pos.shape[0]:
            xi = x_pred[i, 0]
            yi = x_pred[i, 1]
            zi = x_pred[i, 2]
            fx, fy, fz, best = force_on(i, xi, yi, zi, x_pred, m, nbr, n_nbr, rep_inv_r, cg, c)
            check_force(i, fx, fy, fz, best, c, report)
            p = pinned[i]
            vx, vy, vz = velocity(p, yi, fx, fy, fz, cg)
            hdt = cg.half * cg.dt
            x = wrap(pos[i, 0] + hdt * (vel[0, i] + vx), cg)
            y = pos[i, 1] + hdt * (vel[1, i] + vy)
            z = wrap(pos[i, 2] + hdt * (vel[2, i] + vz), cg)
            if p == 0:
                if y <= cg.ymin:
                    y = cg.ymin
                    p = -1
                elif y >= cg.ymax:
                    y = cg.ymax
                    p = 1
            pinned_new[i] = p
            pos_new[i, 0] = x
            pos_new[i, 1] = y
            pos_new[i, 2] = z
            if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
                cuda.atomic.min(report, BAD_POS, np.float64(i))
            elif left_skin(x, y, z, ref, i, lim2, cg):
                report[REBUILD] = 1.0

    @kernel
    def nearest(pos, nbr, n_nbr, cg, c, rmin2, jmin):
        """rmin2[i], jmin[i]: squared distance [a^2] to and index of i's nearest neighbour
        (first in ascending j on ties; inf and -1 without one). For error reports."""
        i = cuda.grid(1)
        if i < pos.shape[0]:
            xi = pos[i, 0]
            yi = pos[i, 1]
            zi = pos[i, 2]
            best = c.inf
            jb = -1
            for k in range(n_nbr[i]):
                j = nbr[k, i]
                dx, dy, dz = rel(xi, yi, zi, pos, j, cg)
                r2 = dx * dx + dy * dy + dz * dz
                if r2 < best:
                    best = r2
                    jb = j
            rmin2[i] = best
            jmin[i] = jb

    @kernel
    def contact_count(pos, nbr, n_nbr, cg, c, counts):
        """counts[i] = number of j > i with r_ij < contact."""
        i = cuda.grid(1)
        if i < pos.shape[0]:
            xi = pos[i, 0]
            yi = pos[i, 1]
            zi = pos[i, 2]
            cnt = 0
            for k in range(n_nbr[i]):
                j = nbr[k, i]
                if j > i:
                    dx, dy, dz = rel(xi, yi, zi, pos, j, cg)
                    if dx * dx + dy * dy + dz * dz < c.contact2:
                        cnt += 1
            counts[i] = cnt

    @kernel
    def contact_write(pos, nbr, n_nbr, cg, c, offsets, out):
        """out[offsets[i] + q] = (i, j) for i's contacts j > i, ascending j."""
        i = cuda.grid(1)
        if i < pos.shape[0]:
            xi = pos[i, 0]
            yi = pos[i, 1]
            zi = pos[i, 2]
            q = offsets[i]
            for k in range(n_nbr[i]):
                j = nbr[k, i]
                if j > i:
                    dx, dy, dz = rel(xi, yi, zi, pos, j, cg)
                    if dx * dx + dy * dy + dz * dz < c.contact2:
                        out[q, 0] = i
                        out[q, 1] = j
                        q += 1

    @kernel
    def cutoff_count(pos, nbr, n_nbr, cg, c, total):
        """total[0] += number of pairs j > i with r_ij < R_c (for benchmarks)."""
        i = cuda.grid(1)
        if i < pos.shape[0]:
            xi = pos[i, 0]
            yi = pos[i, 1]
            zi = pos[i, 2]
            cnt = 0
            for k in range(n_nbr[i]):
                j = nbr[k, i]
                if j > i:
                    dx, dy, dz = rel(xi, yi, zi, pos, j, cg)
                    if dx * dx + dy * dy + dz * dz < c.rc2:
                        cnt += 1
            cuda.atomic.add(total, 0, cnt)

    return type("Kernels", (), dict(
        dipole_sweep=dipole_sweep, forces_predict=forces_predict, forces_correct=forces_correct,
        contact_count=contact_count, contact_write=contact_write, cutoff_count=cutoff_count, nearest=nearest,
    ))
