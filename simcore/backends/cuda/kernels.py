"""The CUDA kernels of one Heun step: dipole sweeps, forces, stages, measurements.

One thread per particle i; each sums i's terms over its neighbour row in
ascending j (the rows are sorted), like the CPU loops of
:mod:`simcore.backends.cpu.kernels`, so float64 agrees with the CPU to rounding. The
formulas are the shared ones: pair terms from :mod:`simcore.model.pairs`, the
velocity, the Heun stages and the wall pinning from :mod:`simcore.model.motion`.

Precision: positions, velocities and the Heun stages are float64 whatever
the run's precision; moments, fields and pair forces are in the run's
precision (``real``). A separation r_i - r_j is taken in float64 (the shared
``separation`` with the float64 constants ``cg``) and rounded once to
``real`` before the pair formulas (constants ``c``), so a float32 run keeps
float32's relative accuracy in every pair term while no motion is lost to
the rounding of positions up to h ~ 250 a (docs/cuda.md, "float32").
Contacts are counted from the float64 separations, as on the CPU.

Shapes: positions (N, 3) float64 [a], moments (N, 3) [m0], forces (3, N)
[F_u] (per-particle only, so stored by component for coalesced writes),
velocities (3, N) float64 [a / t_u], pinned (N,) int8, neighbour list
``nbr`` (cap, N) int32 with row lengths ``n_nbr`` (N,).

Multirate far field (``far_every > 1``, :mod:`simcore.backends.cuda.backend`):
:func:`far_split` at a far evaluation writes the far pairs' (r >= r_split)
field and force and the near rows (r < r_split, ascending j). The sweeps and
force kernels then run over the near rows with ``held = 1``, which adds the
held far field ``h_held`` (N, 3) to every sweep and the held far force
``f_held`` (N, 3) to every force; with ``held = 0`` those arrays are not read.

``report`` (float64) collects what the host reads after each evaluation, in
one transfer: REBUILD (1 when some particle of the new positions left the
list's skin), the smallest index with a non-finite force (BAD_FORCE), with a
neighbour closer than one radius (CLOSE), with a non-finite new position
(BAD_POS), N when none; FAR_DUE (1 when some particle moved so far from the
list's reference that the list might miss a touching pair: the next far
evaluation comes early); then per dipole sweep k the sums over particles of
|m^k - m^(k-1)|^2 and |m^k|^2 at SWEEP + 2k, SWEEP + 2k + 1, for the
divergence guard and the tolerance of the Jacobi sweeps.

Conjugate gradients (``dipole_solver: cg``) for (I - beta T) m = b, b = y +
beta h_held: :func:`cg_start`, :func:`cg_product`, :func:`cg_update` and
:func:`cg_direction` do the vector updates; each writes one float64 partial
sum per block (no atomics) that the host adds in a fixed order, so the dot
products, and with them the run, are deterministic.
"""

import functools
import math

import numpy as np
from numba import cuda, float64

from .device import BLOCK, REDUCE_BLOCK, device, formulas, kernel

REBUILD, BAD_FORCE, CLOSE, BAD_POS, FAR_DUE, SWEEP = 0, 1, 2, 3, 4, 5

separation = formulas.separation
in_contact = formulas.in_contact
dipole_field = formulas.dipole_field
unit_separation = formulas.unit_separation
moment_from_field = formulas.moment_from_field
far_pair = formulas.far_pair
contact_exp = formulas.contact_exp
pair_force_e = formulas.pair_force_e
velocity = formulas.velocity
predict = formulas.predict
correct = formulas.correct
pin = formulas.pin


def report_size(sweeps):
    """Length of the report array for ``sweeps`` dipole sweeps per evaluation."""
    return SWEEP + 2 * max(1, sweeps)


@kernel
def reset_report(report, n):
    """REBUILD, FAR_DUE = 0, the first-bad-particle slots = n, the sweep sums = 0 (one block)."""
    k = cuda.threadIdx.x
    while k < report.shape[0]:
        report[k] = n if BAD_FORCE <= k <= BAD_POS else 0.0
        k += cuda.blockDim.x


@device
def tree_sum(sa, sb, t, both):
    """sa[0] = the sum of the shared array ``sa`` (one float64 per thread) over the thread block,
    and sb[0] that of ``sb`` when ``both``, by a tree in a fixed order (blockDim.x a power of
    two). Every thread of the block calls it, after writing its own entries; the arrays are
    overwritten."""
    cuda.syncthreads()
    s = cuda.blockDim.x // 2
    while s > 0:
        if t < s:
            sa[t] += sa[t + s]
            if both:
                sb[t] += sb[t + s]
        cuda.syncthreads()
        s //= 2


@device
def block_add2(a, b, out, k):
    """out[k] += sum of a and out[k + 1] += sum of b over the thread block.

    Tree sums (:func:`tree_sum`) in two shared arrays of REDUCE_BLOCK float64
    (blockDim.x <= REDUCE_BLOCK; every call in a kernel uses the same two),
    then one atomic add per block. Every thread of the block must call it.
    """
    sa = cuda.shared.array(REDUCE_BLOCK, float64)
    sb = cuda.shared.array(REDUCE_BLOCK, float64)
    t = cuda.threadIdx.x
    sa[t] = a
    sb[t] = b
    tree_sum(sa, sb, t, True)
    if t == 0:
        cuda.atomic.add(out, k, sa[0])
        cuda.atomic.add(out, k + 1, sb[0])


@device
def block_partial(a, partial):
    """partial[blockIdx.x] = sum of a over the thread block (:func:`tree_sum` in a shared array
    of REDUCE_BLOCK float64, blockDim.x <= REDUCE_BLOCK; no atomics).

    Every thread of the block must call it.
    """
    sa = cuda.shared.array(REDUCE_BLOCK, float64)
    t = cuda.threadIdx.x
    sa[t] = a
    tree_sum(sa, sa, t, False)
    if t == 0:
        partial[cuda.blockIdx.x] = sa[0]


@device
def get3(a, i):
    """(a[i, 0], a[i, 1], a[i, 2]): row i of an (N, 3) array."""
    return a[i, 0], a[i, 1], a[i, 2]


@device
def held3(a, i, held, zero):
    """Row i of ``a`` (N, 3) when ``held`` is 1, else (zero, zero, zero): a held far term."""
    if held:
        return a[i, 0], a[i, 1], a[i, 2]
    return zero, zero, zero


@device
def put3(a, i, x, y, z):
    """a[i] = (x, y, z) for an (N, 3) array."""
    a[i, 0] = x
    a[i, 1] = y
    a[i, 2] = z


@device
def put3_col(a, i, x, y, z):
    """a[:, i] = (x, y, z) for a (3, N) array (per-component storage)."""
    a[0, i] = x
    a[1, i] = y
    a[2, i] = z


@device
def finish_step(i, x, y, z, pinned, cg, pos_new, pinned_new, ref, lim2, report, held, far_lim2):
    """The end of a step for particle i at the corrected (x, y, z) [a]: wall pinning, the new
    position and flag, and the report's BAD_POS, REBUILD and FAR_DUE (``held`` and moved more
    than sqrt(far_lim2) from ``ref``)."""
    y, p = pin(y, pinned[i], cg)
    pinned_new[i] = p
    put3(pos_new, i, x, y, z)
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        cuda.atomic.min(report, BAD_POS, np.float64(i))
    else:
        d2 = displacement2(x, y, z, ref, i, cg)
        if d2 > lim2:
            report[REBUILD] = 1.0
        if held and d2 > far_lim2:
            report[FAR_DUE] = 1.0


@device
def displacement2(x, y, z, ref, i, cg):
    """|(x, y, z) - ref[i]|^2 [a^2] (minimum image)."""
    dx, dy, dz = separation(x, y, z, ref[i, 0], ref[i, 1], ref[i, 2], cg)
    return dx * dx + dy * dy + dz * dz


@kernel
def plate_sums(force, pinned, out):
    """out[0] += sum of F_x over top-pinned, out[1] += over bottom-pinned particles (float64).

    ``force`` (3, N); launch with REDUCE_BLOCK threads per block; ``out`` (2,) zeroed first.
    """
    i = cuda.grid(1)
    a = 0.0
    b = 0.0
    if i < pinned.shape[0]:
        p = pinned[i]
        if p > 0:
            a = np.float64(force[0, i])
        elif p < 0:
            b = np.float64(force[0, i])
    block_add2(a, b, out, 0)


@kernel
def bulk_sums(force, pos, pinned, out, k):
    """out[k] += sum_i y_i F_i,x over every particle [a F_u], out[k + 1] += sum of F_y over
    the top-pinned particles [F_u] (float64).

    ``force`` (3, N), ``pos`` (N, 3); launch with REDUCE_BLOCK threads per block;
    ``out[k:k + 2]`` zeroed first.
    """
    i = cuda.grid(1)
    a = 0.0
    b = 0.0
    if i < pinned.shape[0]:
        a = pos[i, 1] * np.float64(force[0, i])
        if pinned[i] > 0:
            b = np.float64(force[1, i])
    block_add2(a, b, out, k)


@functools.lru_cache(maxsize=None)
def for_precision(name):
    """The kernels whose pair arithmetic runs in ``name`` ('float32' or 'float64')."""
    real = np.float32 if name == "float32" else np.float64

    @device
    def rel(xi, yi, zi, pos, j, cg):
        """r_i - r_j in float64 (minimum image), rounded once to the run's precision."""
        dx, dy, dz = separation(xi, yi, zi, pos[j, 0], pos[j, 1], pos[j, 2], cg)
        return real(dx), real(dy), real(dz)

    @device
    def neighbour(k, i, nbr, xi, yi, zi, pos, cg, c):
        """Entry k of i's row: j, the unit vector u = (r_i - r_j) / r, 1/r [1/a] and r^2 [a^2]
        (the separation from :func:`rel`)."""
        j = nbr[k, i]
        dx, dy, dz = rel(xi, yi, zi, pos, j, cg)
        ux, uy, uz, inv_r, r2 = unit_separation(dx, dy, dz, c)
        return j, ux, uy, uz, inv_r, r2

    @kernel
    def dipole_sweep(pos, m_old, m_new, nbr, n_nbr, cg, c, report, k_slot, h_held, held):
        """One Jacobi sweep of Eq. 12: m_i = y + beta (h_held_i + sum_j H(r_ij; m_j^old)) [m0].

        ``h_held`` (N, 3) is added when ``held`` is 1 (the held far field).
        Adds sum |m_new - m_old|^2 and sum |m_new|^2 to report[k_slot], report[k_slot + 1].
        Launch with BLOCK threads per block.
        """
        i = cuda.grid(1)
        d2 = 0.0
        m2 = 0.0
        if i < pos.shape[0]:
            hx, hy, hz = held3(h_held, i, held, c.zero)
            xi, yi, zi = get3(pos, i)
            for k in range(n_nbr[i]):
                j, ux, uy, uz, inv_r, r2 = neighbour(k, i, nbr, xi, yi, zi, pos, cg, c)
                if r2 < c.rc2:
                    fx, fy, fz = dipole_field(m_old[j, 0], m_old[j, 1], m_old[j, 2], ux, uy, uz, inv_r, c)
                    hx += fx
                    hy += fy
                    hz += fz
            mx, my, mz = moment_from_field(hx, hy, hz, c)
            put3(m_new, i, mx, my, mz)
            ex = np.float64(mx - m_old[i, 0])
            ey = np.float64(my - m_old[i, 1])
            ez = np.float64(mz - m_old[i, 2])
            d2 = ex * ex + ey * ey + ez * ez
            m2 = np.float64(mx) * mx + np.float64(my) * my + np.float64(mz) * mz
        block_add2(d2, m2, report, k_slot)

    @device
    def force_on(i, xi, yi, zi, pos, m, nbr, n_nbr, rep_inv_r, cg, c, f_held, held):
        """(F_x, F_y, F_z) [F_u] on particle i at (xi, yi, zi), and its nearest r^2 [a^2].

        The sum starts from the held far force ``f_held[i]`` when ``held`` is 1.
        The contact exponential acts where 1/r > ``rep_inv_r`` (0: all of R_c);
        beyond, :func:`simcore.model.pairs.contact_exp` gives 0, as on the CPU (``repulsion_cutoff``).
        """
        fx, fy, fz = held3(f_held, i, held, c.zero)
        best = c.rc2
        mix, miy, miz = get3(m, i)
        for k in range(n_nbr[i]):
            j, ux, uy, uz, inv_r, r2 = neighbour(k, i, nbr, xi, yi, zi, pos, cg, c)
            if r2 < c.rc2:
                gx, gy, gz = pair_force_e(mix, miy, miz, m[j, 0], m[j, 1], m[j, 2], ux, uy, uz, inv_r,
                                          contact_exp(inv_r, rep_inv_r, c), c)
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

    @device
    def stage_velocity(i, x_eval, m, nbr, n_nbr, rep_inv_r, pinned, cg, c, report, f_held, held):
        """The velocity of particle i at the stage positions ``x_eval`` (N, 3) [a]: its position,
        the force on it (+ the held far force) checked into ``report`` (BAD_FORCE, CLOSE), and
        V = the drag velocity of that force (:func:`simcore.model.motion.velocity`).
        Returns (x, y, z, F_x, F_y, F_z, v_x, v_y, v_z)."""
        xi, yi, zi = get3(x_eval, i)
        fx, fy, fz, best = force_on(i, xi, yi, zi, x_eval, m, nbr, n_nbr, rep_inv_r, cg, c, f_held, held)
        check_force(i, fx, fy, fz, best, c, report)
        vx, vy, vz = velocity(pinned[i], yi, fx, fy, fz, cg)
        return xi, yi, zi, fx, fy, fz, vx, vy, vz

    @kernel
    def forces_predict(pos, m, nbr, n_nbr, rep_inv_r, pinned, cg, c, force, vel, x_pred, ref, lim2, report,
                       f_held, held):
        """First Heun evaluation at x_n: forces (+ the held far force), v1 = V(x_n),
        x~ = wrap(x_n + dt v1).

        Flags REBUILD when x~ left the list's skin.
        """
        i = cuda.grid(1)
        if i < pos.shape[0]:
            xi, yi, zi, fx, fy, fz, vx, vy, vz = stage_velocity(i, pos, m, nbr, n_nbr, rep_inv_r, pinned, cg, c,
                                                                report, f_held, held)
            put3_col(force, i, fx, fy, fz)
            put3_col(vel, i, vx, vy, vz)
            px, py, pz = predict(xi, yi, zi, vx, vy, vz, cg)
            put3(x_pred, i, px, py, pz)
            if displacement2(px, py, pz, ref, i, cg) > lim2:
                report[REBUILD] = 1.0

    @kernel
    def forces_correct(x_pred, m, nbr, n_nbr, rep_inv_r, pos, vel, pinned, cg, c, pos_new, pinned_new, ref, lim2,
                       report, f_held, held, far_lim2):
        """Second evaluation at x~ (+ the held far force), v2 = V(x~), corrector and wall pinning.

        x_{n+1} = wrap(x_n + dt (v1 + v2) / 2); a free particle with y <= a
        (y >= h - a) is set there and pinned to the bottom (top) wall.
        Writes ``pos_new`` and ``pinned_new``; flags REBUILD, BAD_POS, and
        FAR_DUE when ``held`` and x_{n+1} is more than sqrt(far_lim2) from ``ref``.
        """
        i = cuda.grid(1)
        if i < pos.shape[0]:
            _, _, _, _, _, _, vx, vy, vz = stage_velocity(i, x_pred, m, nbr, n_nbr, rep_inv_r, pinned, cg, c,
                                                          report, f_held, held)
            x, y, z = correct(pos[i, 0], pos[i, 1], pos[i, 2], vel[0, i], vel[1, i], vel[2, i], vx, vy, vz, cg)
            finish_step(i, x, y, z, pinned, cg, pos_new, pinned_new, ref, lim2, report, held, far_lim2)

    @kernel
    def forces_rhs(x_pred, m, nbr, n_nbr, rep_inv_r, pinned, cg, c, k1, report, f_held, held, rhs):
        """The second evaluation of a Rosenbrock step at x~ (+ the held far force): the right-hand
        side of its second stage, rhs = V(x~) - 2 k1 ((N, 3) float64, :mod:`simcore.model.motion`)."""
        i = cuda.grid(1)
        if i < x_pred.shape[0]:
            _, _, _, _, _, _, vx, vy, vz = stage_velocity(i, x_pred, m, nbr, n_nbr, rep_inv_r, pinned, cg, c,
                                                          report, f_held, held)
            rhs[i, 0] = vx - 2.0 * k1[i, 0]
            rhs[i, 1] = vy - 2.0 * k1[i, 1]
            rhs[i, 2] = vz - 2.0 * k1[i, 2]

    @kernel
    def far_split(pos, m, nbr, n_nbr, rep_inv_r, ir_split, cg, c, h_far, f_far, near, n_near, row_max):
        """The multirate split at a far evaluation, over the full rows at ``pos``.

        Far pairs (r_split <= r < R_c, i.e. 0 < 1/r <= ``ir_split``): their field
        h_far_i = sum_j H(r_ij; m_j) [kernel units of T m] and force f_far_i =
        sum_j F_ij [F_u]. Near pairs (1/r > ir_split): row i of ``near`` (cap, N),
        ascending j, with its length in ``n_near``; a row longer than the
        capacity only counts, and ``row_max`` (1,) gets the longest row.
        """
        i = cuda.grid(1)
        if i < pos.shape[0]:
            cap = near.shape[0]
            hx = c.zero
            hy = c.zero
            hz = c.zero
            fx = c.zero
            fy = c.zero
            fz = c.zero
            xi, yi, zi = get3(pos, i)
            mix, miy, miz = get3(m, i)
            cnt = 0
            for k in range(n_nbr[i]):
                j, ux, uy, uz, inv_r, r2 = neighbour(k, i, nbr, xi, yi, zi, pos, cg, c)
                if r2 < c.rc2:
                    if not far_pair(inv_r, ir_split):
                        if cnt < cap:
                            near[cnt, i] = j
                        cnt += 1
                        continue
                    mjx, mjy, mjz = get3(m, j)
                    ex, ey, ez = dipole_field(mjx, mjy, mjz, ux, uy, uz, inv_r, c)
                    hx += ex
                    hy += ey
                    hz += ez
                    gx, gy, gz = pair_force_e(mix, miy, miz, mjx, mjy, mjz, ux, uy, uz, inv_r,
                                              contact_exp(inv_r, rep_inv_r, c), c)
                    fx += gx
                    fy += gy
                    fz += gz
            put3(h_far, i, hx, hy, hz)
            put3(f_far, i, fx, fy, fz)
            n_near[i] = cnt
            cuda.atomic.max(row_max, 0, cnt)

    # ---- conjugate gradients: (I - beta T) x = b, with s = sweep(v) = y + beta (h_held + T v) ----
    @kernel
    def cg_rhs(h_held, held, c, b):
        """b = y + beta h_held [m0] (y when ``held`` is 0): the right-hand side."""
        i = cuda.grid(1)
        if i < b.shape[0]:
            hx, hy, hz = held3(h_held, i, held, c.zero)
            b[i, 0], b[i, 1], b[i, 2] = moment_from_field(hx, hy, hz, c)

    @device
    def start_row(x, s, r, d, i):
        """r_i = d_i = s_i - x_i; returns r_i.r_i (float64)."""
        a = 0.0
        for k in range(3):
            v = s[i, k] - x[i, k]
            r[i, k] = v
            d[i, k] = v
            a += np.float64(v) * v
        return a

    @device
    def product_row(d, s, b, q, i):
        """q_i = d_i + b_i - s_i; returns d_i.q_i (float64)."""
        a = 0.0
        for k in range(3):
            v = d[i, k] + b[i, k] - s[i, k]
            q[i, k] = v
            a += np.float64(d[i, k]) * v
        return a

    @device
    def update_row(x, r, d, q, al, i):
        """x_i += al d_i, r_i -= al q_i; returns r_i.r_i (float64)."""
        a = 0.0
        for k in range(3):
            x[i, k] += al * d[i, k]
            v = r[i, k] - al * q[i, k]
            r[i, k] = v
            a += np.float64(v) * v
        return a

    @kernel
    def cg_start(x, s, r, d, partial):
        """r = d = s - x (= b - A x for s = sweep(x)); partial[block] = sum r.r (float64)."""
        i = cuda.grid(1)
        a = start_row(x, s, r, d, i) if i < x.shape[0] else 0.0
        block_partial(a, partial)

    @kernel
    def cg_product(d, s, b, q, partial):
        """q = A d = d + b - s (s = sweep(d)); partial[block] = sum d.q (float64)."""
        i = cuda.grid(1)
        a = product_row(d, s, b, q, i) if i < d.shape[0] else 0.0
        block_partial(a, partial)

    @kernel
    def cg_update(x, r, d, q, alpha, partial):
        """x += alpha d, r -= alpha q; partial[block] = sum r.r (float64)."""
        i = cuda.grid(1)
        a = update_row(x, r, d, q, real(alpha), i) if i < x.shape[0] else 0.0
        block_partial(a, partial)

    @kernel
    def cg_direction(d, r, ratio):
        """d = ratio d + r."""
        i = cuda.grid(1)
        if i < d.shape[0]:
            rt = real(ratio)
            for k in range(3):
                d[i, k] = d[i, k] * rt + r[i, k]

    @kernel
    def nearest(pos, nbr, n_nbr, cg, c, rmin2, jmin):
        """rmin2[i], jmin[i]: squared distance [a^2] to and index of i's nearest neighbour
        (first in ascending j on ties; inf and -1 without one). For error reports."""
        i = cuda.grid(1)
        if i < pos.shape[0]:
            xi, yi, zi = get3(pos, i)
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
    def cutoff_count(pos, nbr, n_nbr, cg, c, total):
        """total[0] += number of pairs j > i with r_ij < R_c (for benchmarks)."""
        i = cuda.grid(1)
        if i < pos.shape[0]:
            xi, yi, zi = get3(pos, i)
            cnt = 0
            for k in range(n_nbr[i]):
                j, _, _, _, _, r2 = neighbour(k, i, nbr, xi, yi, zi, pos, cg, c)
                if j > i and r2 < c.rc2:
                    cnt += 1
            cuda.atomic.add(total, 0, cnt)

    return type("Kernels", (), dict(
        dipole_sweep=dipole_sweep, forces_predict=forces_predict, forces_correct=forces_correct, forces_rhs=forces_rhs,
        far_split=far_split, cg_rhs=cg_rhs, cg_start=cg_start, cg_product=cg_product, cg_update=cg_update,
        cg_direction=cg_direction, cutoff_count=cutoff_count, nearest=nearest,
    ))


@kernel
def contact_count(pos, nbr, n_nbr, cg, counts):
    """counts[i] = number of j > i in row i that are in contact (float64 ``cg``)."""
    i = cuda.grid(1)
    if i < pos.shape[0]:
        xi, yi, zi = get3(pos, i)
        cnt = 0
        for k in range(n_nbr[i]):
            j = nbr[k, i]
            if j > i and in_contact(xi, yi, zi, pos[j, 0], pos[j, 1], pos[j, 2], cg):
                cnt += 1
        counts[i] = cnt


@kernel
def contact_write(pos, nbr, n_nbr, cg, offsets, out):
    """out[offsets[i] + q] = (i, j) for i's contacts j > i, ascending j."""
    i = cuda.grid(1)
    if i < pos.shape[0]:
        xi, yi, zi = get3(pos, i)
        q = offsets[i]
        for k in range(n_nbr[i]):
            j = nbr[k, i]
            if j > i and in_contact(xi, yi, zi, pos[j, 0], pos[j, 1], pos[j, 2], cg):
                out[q, 0] = i
                out[q, 1] = j
                q += 1
