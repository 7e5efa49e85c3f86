"""The CPU loops over the half Verlet list: pair geometry, dipole sweeps, forces.

Work per force evaluation (kernel units, :mod:`simcore.model.units`):

1. :func:`pair_geometry` computes, once per pair i < j in the half list, the
   unit vector u = r_hat_ij and 1/r (zeros when r >= R_c), and, for a cold
   start, the first Jacobi sweep on the fly (m_j = y for every j);
2. :func:`dipole_sweep` runs the remaining sweeps from the stored geometry:
   the dipole tensor (3 u u - I) / r^3 is even in u, so one pair gives the
   field at i from m_j and at j from m_i;
3. :func:`pair_forces` evaluates each pair force once and adds it to i and
   subtracts it from j (Newton's third law, exactly).

Multirate far field (``far_every > 1``, :mod:`simcore.backends.cpu.backend`):
:func:`far_part` computes the far pairs' (r >= r_split) field and force in
one pass; the reductions start from an ``extra`` per-particle term (the held
far field or far force; zeros otherwise, which adds nothing).

Precision: positions are float64 in every run; :func:`pair_geometry` takes
the separation in float64 (``c64``) and rounds it once to the run's
precision, in which all pair arithmetic is done.

Determinism: the rows are split into ``N_CHUNKS`` fixed blocks (independent
of the thread count). A block's rows run in order on one thread and scatter
into the block's own buffer, which spans only the particles the block
touches (``lo:hi``, small once particles are in cell order); the buffers are
then summed in block order.
Each particle's sum therefore has one fixed order whatever the number of
threads, and pairs outside R_c add exact zeros, so a rebuild of the list
changes no bit.
"""

import math

import numpy as np
from numba import prange

from ...jit import cpu_func, cpu_kernel
from ...model.motion import velocity
from ...model.pairs import far_pair, in_contact, moment_from_field, pair_energy, separation
from .rows import (N_CHUNKS, U, block_sum, both_fields, contact_exps, far_only, gather3, open_block, row_forces,
                   row_min, row_span, scratch3, separations, sum_scatter3, unit_rows)


@cpu_kernel
def _reduce_field(bufs, win, c, m_new, extra):
    """m_i = y + beta * (extra_i + sum over blocks of the block fields at i)."""
    for i in prange(m_new.shape[0]):
        hx, hy, hz = block_sum(bufs, win, i, extra)
        m_new[i, 0], m_new[i, 1], m_new[i, 2] = moment_from_field(hx, hy, hz, c)


@cpu_kernel
def _reduce_sum(bufs, win, c, out, extra):
    """out_i = extra_i + sum over blocks of the block sums at i."""
    for i in prange(out.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = block_sum(bufs, win, i, extra)


@cpu_kernel
def _geometry(pos, start, index, c, c64, ux, uy, uz, ir, fuse, m_src, bufs, win, rmin2):
    for ch in prange(N_CHUNKS):
        i0, i1, base, w = open_block(start, pos.shape[0], ch, win, bufs, fuse != 0, c)
        best = c.rc2
        px, py, pz = scratch3(w, pos.dtype)  # r_j, float64
        dxs, dys, dzs = scratch3(w, ux.dtype)  # r_i - r_j in the run's precision
        rr = np.empty(w, ux.dtype)
        bx, by, bz = scratch3(w, ux.dtype)  # m_j: y (fuse 1) or gathered (fuse 2)
        if fuse == 1:
            bx[:] = c.zero
            by[:] = c.one
            bz[:] = c.zero
        hxs, hys, hzs = scratch3(w, ux.dtype)  # field at i from j
        gxs, gys, gzs = scratch3(w, ux.dtype)  # field at j from i
        for ii in range(i0, i1):
            i, s0, nk = row_span(start, ii)
            gather3(pos, index, s0, nk, px, py, pz)  # (1)
            separations(pos[i, 0], pos[i, 1], pos[i, 2], px, py, pz, nk, c64, c, dxs, dys, dzs)  # (2a)
            unit_rows(dxs, dys, dzs, nk, c, ux, uy, uz, ir, s0, rr)  # (2b) the stored geometry
            best = row_min(rr, nk, best)  # (3)
            if fuse == 0:
                continue
            mix, miy, miz = c.zero, c.one, c.zero  # the first sweep from m = y (a cold start) ...
            if fuse == 2:  # ... or from m_src (a warm start)
                gather3(m_src, index, s0, nk, bx, by, bz)
                mix, miy, miz = m_src[i, 0], m_src[i, 1], m_src[i, 2]
            both_fields(mix, miy, miz, bx, by, bz, ux, uy, uz, s0, ir, s0, nk, c, hxs, hys, hzs, gxs, gys, gzs)
            sum_scatter3(index, s0, nk, base, i, hxs, hys, hzs, gxs, gys, gzs, c.one, bufs, c)
        rmin2[ch] = best


def pair_geometry(pos, start, index, c, c64, geom, bufs, win, extra, m_first=None, m_src=None):
    """Fill ``geom`` = (ux, uy, uz, 1/r) per half-list entry; zeros beyond R_c.

    ``pos`` (N, 3) float64 [a]; ``c64`` the float64 constants of ``c``.
    With ``m_first`` (N, 3), also write into it the first Jacobi sweep
    y + beta (extra + T m_src) of the listed pairs, from ``m_src`` (N, 3) or,
    when that is None, from the cold start m = y. ``m_first`` may be
    ``m_src`` itself (every read of m_src ends before the first write).
    Returns the smallest pair distance squared [a^2].
    """
    rmin2 = np.empty(N_CHUNKS, geom[0].dtype)
    ux, uy, uz, ir = geom
    fuse = 0 if m_first is None else (1 if m_src is None else 2)
    src = extra if m_src is None else m_src  # unread unless fuse == 2
    _geometry(pos, start, index, c, c64, ux, uy, uz, ir, fuse, src, bufs, win, rmin2)
    if fuse:
        _reduce_field(bufs, win, c, m_first, extra)
    return float(rmin2.min())


@cpu_kernel
def _sweep(start, index, ux, uy, uz, ir, m_old, c, bufs, win):
    for ch in prange(N_CHUNKS):
        i0, i1, base, w = open_block(start, m_old.shape[0], ch, win, bufs, True, c)
        bx, by, bz = scratch3(w, m_old.dtype)  # m_j
        hxs, hys, hzs = scratch3(w, m_old.dtype)  # field at i from j
        gxs, gys, gzs = scratch3(w, m_old.dtype)  # field at j from i
        for ii in range(i0, i1):
            i, s0, nk = row_span(start, ii)
            gather3(m_old, index, s0, nk, bx, by, bz)  # (1)
            both_fields(m_old[i, 0], m_old[i, 1], m_old[i, 2], bx, by, bz, ux, uy, uz, s0, ir, s0, nk, c,
                        hxs, hys, hzs, gxs, gys, gzs)  # (2)
            sum_scatter3(index, s0, nk, base, i, hxs, hys, hzs, gxs, gys, gzs, c.one, bufs, c)  # (3)


def dipole_sweep(start, index, geom, m_old, m_new, c, bufs, win, extra):
    """One Jacobi sweep of Eq. 12: m_i = y + beta (extra_i + sum_j H(r_ij; m_j^old)), into ``m_new``.

    ``extra`` (N, 3): a field added at every particle (the held far field;
    zeros for a plain sweep).
    """
    ux, uy, uz, ir = geom
    _sweep(start, index, ux, uy, uz, ir, m_old, c, bufs, win)
    _reduce_field(bufs, win, c, m_new, extra)


@cpu_kernel
def _forces(start, index, ux, uy, uz, ir, m, c, bufs, win, rep_inv_r):
    for ch in prange(N_CHUNKS):
        i0, i1, base, w = open_block(start, m.shape[0], ch, win, bufs, True, c)
        bx, by, bz = scratch3(w, m.dtype)  # m_j
        ex = np.empty(w, m.dtype)  # the contact exponential
        near = np.empty(w, U)
        ox, oy, oz = scratch3(w, m.dtype)  # force on i from j
        for ii in range(i0, i1):
            i, s0, nk = row_span(start, ii)
            gather3(m, index, s0, nk, bx, by, bz)  # (1)
            contact_exps(ir, s0, nk, rep_inv_r, ex, near, c)
            row_forces(m[i, 0], m[i, 1], m[i, 2], bx, by, bz, ux, uy, uz, s0, ir, s0, ex, nk, c, ox, oy, oz)  # (2)
            sum_scatter3(index, s0, nk, base, i, ox, oy, oz, ox, oy, oz, -c.one, bufs, c)  # (3)


def pair_forces(start, index, geom, m, c, bufs, win, force, rep_inv_r, extra):
    """Total pair force on each particle [F_u] into ``force`` (N, 3): ``extra`` (N, 3) plus the listed pairs'.

    The contact exponential is evaluated where 1/r > ``rep_inv_r`` (0: everywhere
    inside R_c).
    """
    ux, uy, uz, ir = geom
    _forces(start, index, ux, uy, uz, ir, m, c, bufs, win, force.dtype.type(rep_inv_r))
    _reduce_sum(bufs, win, c, force, extra)


@cpu_kernel
def _geometry_forces(pos, start, index, c, c64, m, bufs, win, rep_inv_r, rmin2):
    """:func:`_geometry` and :func:`_forces` in one pass, the geometry kept in scratch (fixed moments)."""
    for ch in prange(N_CHUNKS):
        i0, i1, base, w = open_block(start, pos.shape[0], ch, win, bufs, True, c)
        best = c.rc2
        px, py, pz = scratch3(w, pos.dtype)  # r_j, float64
        dxs, dys, dzs = scratch3(w, m.dtype)  # r_i - r_j in the run's precision
        sux, suy, suz = scratch3(w, m.dtype)  # u
        sir = np.empty(w, m.dtype)  # 1/r
        rr = np.empty(w, m.dtype)
        bx, by, bz = scratch3(w, m.dtype)  # m_j
        ex = np.empty(w, m.dtype)  # the contact exponential
        near = np.empty(w, U)  # the entries inside the repulsion range
        ox, oy, oz = scratch3(w, m.dtype)  # force on i from j
        for ii in range(i0, i1):
            i, s0, nk = row_span(start, ii)
            gather3(pos, index, s0, nk, px, py, pz)  # (1) r_j, m_j
            gather3(m, index, s0, nk, bx, by, bz)
            separations(pos[i, 0], pos[i, 1], pos[i, 2], px, py, pz, nk, c64, c, dxs, dys, dzs)  # (2a)
            unit_rows(dxs, dys, dzs, nk, c, sux, suy, suz, sir, U(0), rr)  # (2b) in scratch
            best = row_min(rr, nk, best)
            contact_exps(sir, U(0), nk, rep_inv_r, ex, near, c)
            row_forces(m[i, 0], m[i, 1], m[i, 2], bx, by, bz, sux, suy, suz, U(0), sir, U(0), ex, nk, c,
                       ox, oy, oz)  # (2c)
            sum_scatter3(index, s0, nk, base, i, ox, oy, oz, ox, oy, oz, -c.one, bufs, c)  # (3)
        rmin2[ch] = best


def geometry_forces(pos, start, index, c, c64, m, bufs, win, force, rep_inv_r, extra):
    """:func:`pair_geometry` then :func:`pair_forces` in one pass, storing no geometry: for
    moments that do not depend on it (the fixed model). The same forces, bit for bit, into
    ``force``; returns the smallest pair distance squared [a^2]."""
    rmin2 = np.empty(N_CHUNKS, m.dtype)
    _geometry_forces(pos, start, index, c, c64, m, bufs, win, force.dtype.type(rep_inv_r), rmin2)
    _reduce_sum(bufs, win, c, force, extra)
    return float(rmin2.min())


@cpu_kernel
def _far(start, index, ux, uy, uz, ir, m, c, bufs, fbufs, win, rep_inv_r, ir_split):
    for ch in prange(N_CHUNKS):
        i0, i1, base, w = open_block(start, m.shape[0], ch, win, bufs, True, c)
        fbufs[win[2][ch]:win[2][ch + 1], :] = c.zero
        bx, by, bz = scratch3(w, m.dtype)  # m_j
        mir = np.empty(w, m.dtype)  # 1/r of the far pairs, 0 for the near ones
        ex = np.empty(w, m.dtype)  # the contact exponential
        near = np.empty(w, U)
        hxs, hys, hzs = scratch3(w, m.dtype)  # field at i from j
        gxs, gys, gzs = scratch3(w, m.dtype)  # field at j from i
        ox, oy, oz = scratch3(w, m.dtype)  # force on i from j
        for ii in range(i0, i1):
            i, s0, nk = row_span(start, ii)
            mix = m[i, 0]
            miy = m[i, 1]
            miz = m[i, 2]
            gather3(m, index, s0, nk, bx, by, bz)  # (1) m_j; the far pairs' 1/r and exponential
            far_only(ir, s0, nk, ir_split, mir, c)
            contact_exps(mir, U(0), nk, rep_inv_r, ex, near, c)
            both_fields(mix, miy, miz, bx, by, bz, ux, uy, uz, s0, mir, U(0), nk, c,
                        hxs, hys, hzs, gxs, gys, gzs)  # (2) near pairs add exact zeros
            row_forces(mix, miy, miz, bx, by, bz, ux, uy, uz, s0, mir, U(0), ex, nk, c, ox, oy, oz)
            sum_scatter3(index, s0, nk, base, i, hxs, hys, hzs, gxs, gys, gzs, c.one, bufs, c)  # (3)
            sum_scatter3(index, s0, nk, base, i, ox, oy, oz, ox, oy, oz, -c.one, fbufs, c)


def far_part(start, index, geom, m, c, bufs, fbufs, win, rep_inv_r, ir_split, h_far, f_far):
    """The far pairs' (1/r <= ``ir_split``: r >= r_split, inside R_c) field and force, in one pass.

    h_far (N, 3) = sum_far H(r_ij; m_j) [kernel units of T m], f_far (N, 3) =
    sum_far F_ij [F_u]. ``bufs``, ``fbufs``: two block buffers of the list.
    """
    ux, uy, uz, ir = geom
    t = m.dtype.type
    _far(start, index, ux, uy, uz, ir, m, c, bufs, fbufs, win, t(rep_inv_r), t(ir_split))
    zeros = np.zeros_like(h_far)
    _reduce_sum(bufs, win, c, h_far, zeros)
    _reduce_sum(fbufs, win, c, f_far, zeros)


@cpu_kernel
def _count_near(start, ir, ir_min, counts):
    for i in prange(start.shape[0] - 1):
        k = 0
        for q in range(start[i], start[i + 1]):
            if not far_pair(ir[q], ir_min):
                k += 1
        counts[i + 1] = k


@cpu_kernel
def _fill_near(start, index, ir, ir_min, new_start, new_index):
    for i in prange(start.shape[0] - 1):
        k = new_start[i]
        for q in range(start[i], start[i + 1]):
            if not far_pair(ir[q], ir_min):
                new_index[k] = index[q]
                k += 1


def near_rows(start, index, ir, ir_min):
    """The entries of a CSR pair list with 1/r > ``ir_min`` (r < r_split), as a CSR list (start, index).

    Rows keep their order (ascending j), so sums over the near list have a fixed order.
    """
    counts = np.zeros(start.shape[0], np.int64)
    _count_near(start, ir, ir_min, counts)
    new_start = np.cumsum(counts)
    new_index = np.empty(int(new_start[-1]), index.dtype)
    _fill_near(start, index, ir, ir_min, new_start, new_index)
    return new_start, new_index


@cpu_func
def pair_energies(pos, m, start, index, c):
    """Total pair energy [F_u a] of the half list (for tests and diagnostics)."""
    e = 0.0
    for i in range(pos.shape[0]):
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c)
            r2 = dx * dx + dy * dy + dz * dz
            if r2 < c.rc2:
                r = math.sqrt(r2)
                inv_r = c.one / r
                e += pair_energy(
                    m[i, 0], m[i, 1], m[i, 2], m[j, 0], m[j, 1], m[j, 2],
                    dx * inv_r, dy * inv_r, dz * inv_r, r, inv_r, c,
                )
    return e


@cpu_kernel
def velocities(pos, force, pinned, c, vel):
    """Overdamped velocity (Eq. 18) [a / t_u] of every particle (:func:`simcore.model.motion.velocity`):
    v = gamma y x + F for free particles, 0 for bottom-pinned and gamma h x for top-pinned ones."""
    n = pos.shape[0]
    for i in prange(n):
        vx, vy, vz = velocity(pinned[i], pos[i, 1], force[i, 0], force[i, 1], force[i, 2], c)
        vel[i, 0] = vx
        vel[i, 1] = vy
        vel[i, 2] = vz


@cpu_kernel
def contact_pairs(pos, start, index, c):
    """Connected pairs i < j of the half list (:func:`simcore.model.pairs.in_contact`, float64 ``c``):
    (n_pairs, 2) int64, in row order and list order within a row.

    One test per list entry, in parallel over the rows, into a flag per entry
    (1 byte each); then a prefix sum of the rows' counts places each row's
    pairs, filled in parallel. The output does not depend on the thread count.
    """
    n = pos.shape[0]
    flag = np.empty(index.shape[0], np.uint8)
    count = np.zeros(n + 1, np.int64)
    for i in prange(n):
        k = 0
        for q in range(start[i], start[i + 1]):
            j = index[q]
            if in_contact(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c):
                flag[q] = 1
                k += 1
            else:
                flag[q] = 0
        count[i + 1] = k
    for i in range(n):
        count[i + 1] += count[i]
    out = np.empty((count[n], 2), np.int64)
    for i in prange(n):
        w = count[i]
        for q in range(start[i], start[i + 1]):
            if flag[q]:
                out[w, 0] = i
                out[w, 1] = index[q]
                w += 1
    return out
