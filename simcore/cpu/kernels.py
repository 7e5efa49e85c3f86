"""The CPU loops over the half Verlet list: pair geometry, dipole sweeps, forces.

Work per force evaluation (kernel units, :mod:`simcore.units`):

1. :func:`pair_geometry` computes, once per pair i < j in the half list, the
   unit vector u = r_hat_ij and 1/r (zeros when r >= R_c), and, for a cold
   start, the first Jacobi sweep on the fly (m_j = y for every j);
2. :func:`dipole_sweep` runs the remaining sweeps from the stored geometry:
   the dipole tensor (3 u u - I) / r^3 is even in u, so one pair gives the
   field at i from m_j and at j from m_i;
3. :func:`pair_forces` evaluates each pair force once and adds it to i and
   subtracts it from j (Newton's third law, exactly).

Multirate far field (``far_every > 1``, :mod:`simcore.cpu.backend`):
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

from ..jit import cpu_func, cpu_kernel
from ..motion import velocity
from ..pairs import (contact_exp, dipole_field, in_contact, pair_energy, pair_force_e, separation,
                     unit_separation)
from .vmath import cast_like

N_CHUNKS = 16
U = np.uint64  # list and particle indices: no negative-index wraparound, so that LLVM vectorises


@cpu_func
def _chunk_rows(n, ch):
    return (n * ch) // N_CHUNKS, (n * (ch + 1)) // N_CHUNKS


@cpu_kernel
def _reduce_field(bufs, win, c, m_new, extra):
    """m_i = y + beta * (extra_i + sum over blocks of the block fields at i)."""
    lo, hi, off = win
    n = m_new.shape[0]
    for i in prange(n):
        hx = extra[i, 0]
        hy = extra[i, 1]
        hz = extra[i, 2]
        for ch in range(N_CHUNKS):
            if lo[ch] <= i < hi[ch]:
                q = off[ch] - lo[ch] + i
                hx += bufs[q, 0]
                hy += bufs[q, 1]
                hz += bufs[q, 2]
        m_new[i, 0] = c.beta * hx
        m_new[i, 1] = c.one + c.beta * hy
        m_new[i, 2] = c.beta * hz


@cpu_kernel
def _reduce_sum(bufs, win, c, out, extra):
    """out_i = extra_i + sum over blocks of the block sums at i."""
    lo, hi, off = win
    n = out.shape[0]
    for i in prange(n):
        sx = extra[i, 0]
        sy = extra[i, 1]
        sz = extra[i, 2]
        for ch in range(N_CHUNKS):
            if lo[ch] <= i < hi[ch]:
                q = off[ch] - lo[ch] + i
                sx += bufs[q, 0]
                sy += bufs[q, 1]
                sz += bufs[q, 2]
        out[i, 0] = sx
        out[i, 1] = sy
        out[i, 2] = sz


@cpu_func
def _longest_row(start, i0, i1):
    """The most entries in one of rows i0..i1-1 (the size of a block's scratch)."""
    w = 0
    for i in range(i0, i1):
        w = max(w, start[i + 1] - start[i])
    return w


@cpu_kernel
def _geometry(pos, start, index, c, c64, ux, uy, uz, ir, fuse, m_src, bufs, win, rmin2):
    lo, hi, off = win
    for ch in prange(N_CHUNKS):
        i0, i1 = _chunk_rows(pos.shape[0], ch)
        if fuse:
            bufs[off[ch]:off[ch + 1], :] = c.zero
        base = U(off[ch] - lo[ch])
        best = c.rc2
        w = _longest_row(start, i0, i1)
        px = np.empty(w, pos.dtype)  # r_j, float64
        py = np.empty(w, pos.dtype)
        pz = np.empty(w, pos.dtype)
        dxs = np.empty(w, ux.dtype)  # r_i - r_j in the run's precision
        dys = np.empty(w, ux.dtype)
        dzs = np.empty(w, ux.dtype)
        rr = np.empty(w, ux.dtype)
        bx = np.empty(w, ux.dtype)  # m_j (fuse 2)
        by = np.empty(w, ux.dtype)
        bz = np.empty(w, ux.dtype)
        hxs = np.empty(w, ux.dtype)  # field at i from j
        hys = np.empty(w, ux.dtype)
        hzs = np.empty(w, ux.dtype)
        gxs = np.empty(w, ux.dtype)  # field at j from i (fuse 2)
        gys = np.empty(w, ux.dtype)
        gzs = np.empty(w, ux.dtype)
        for ii in range(i0, i1):
            i = U(ii)
            xi = pos[i, 0]
            yi = pos[i, 1]
            zi = pos[i, 2]
            s0 = U(start[i])
            nk = U(start[i + U(1)]) - s0
            for k in range(nk):  # (1) gather
                j = U(index[s0 + k])
                px[k] = pos[j, 0]
                py[k] = pos[j, 1]
                pz[k] = pos[j, 2]
            if fuse == 2:
                for k in range(nk):
                    j = U(index[s0 + k])
                    bx[k] = m_src[j, 0]
                    by[k] = m_src[j, 1]
                    bz[k] = m_src[j, 2]
            for k in range(nk):  # (2a) the separation in float64, rounded once
                sx, sy, sz = separation(xi, yi, zi, px[k], py[k], pz[k], c64)
                dxs[k] = cast_like(sx, c.one)
                dys[k] = cast_like(sy, c.one)
                dzs[k] = cast_like(sz, c.one)
            if fuse == 0:
                for k in range(nk):  # (2b) the stored geometry
                    q = s0 + k
                    ax, ay, az, inv_r, r2 = unit_separation(dxs[k], dys[k], dzs[k], c)
                    ux[q] = ax
                    uy[q] = ay
                    uz[q] = az
                    ir[q] = inv_r
                    rr[k] = r2
                for k in range(nk):  # (3) the closest pair
                    best = rr[k] if rr[k] < best else best
                continue
            if fuse == 1:
                for k in range(nk):  # (2b) geometry and the first sweep from m = y (same field at i and j)
                    q = s0 + k
                    ax, ay, az, inv_r, r2 = unit_separation(dxs[k], dys[k], dzs[k], c)
                    ux[q] = ax
                    uy[q] = ay
                    uz[q] = az
                    ir[q] = inv_r
                    rr[k] = r2
                    fx, fy, fz = dipole_field(c.zero, c.one, c.zero, ax, ay, az, inv_r, c)
                    hxs[k] = fx
                    hys[k] = fy
                    hzs[k] = fz
                hx = c.zero
                hy = c.zero
                hz = c.zero
                for k in range(nk):
                    j = base + U(index[s0 + k])
                    best = rr[k] if rr[k] < best else best
                    hx += hxs[k]
                    hy += hys[k]
                    hz += hzs[k]
                    bufs[j, 0] += hxs[k]
                    bufs[j, 1] += hys[k]
                    bufs[j, 2] += hzs[k]
                bufs[base + i, 0] += hx
                bufs[base + i, 1] += hy
                bufs[base + i, 2] += hz
                continue
            else:
                mix = m_src[i, 0]
                miy = m_src[i, 1]
                miz = m_src[i, 2]
                for k in range(nk):  # (2b) geometry and the first sweep from m_src (a warm start)
                    q = s0 + k
                    ax, ay, az, inv_r, r2 = unit_separation(dxs[k], dys[k], dzs[k], c)
                    ux[q] = ax
                    uy[q] = ay
                    uz[q] = az
                    ir[q] = inv_r
                    rr[k] = r2
                    fx, fy, fz = dipole_field(bx[k], by[k], bz[k], ax, ay, az, inv_r, c)
                    hxs[k] = fx
                    hys[k] = fy
                    hzs[k] = fz
                    fx, fy, fz = dipole_field(mix, miy, miz, ax, ay, az, inv_r, c)
                    gxs[k] = fx
                    gys[k] = fy
                    gzs[k] = fz
            hx = c.zero
            hy = c.zero
            hz = c.zero
            for k in range(nk):  # (3) the closest pair, sums and scatters in list order
                j = base + U(index[s0 + k])
                best = rr[k] if rr[k] < best else best
                hx += hxs[k]
                hy += hys[k]
                hz += hzs[k]
                bufs[j, 0] += gxs[k]
                bufs[j, 1] += gys[k]
                bufs[j, 2] += gzs[k]
            bufs[base + i, 0] += hx
            bufs[base + i, 1] += hy
            bufs[base + i, 2] += hz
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
    lo, hi, off = win
    n = m_old.shape[0]
    for ch in prange(N_CHUNKS):
        i0, i1 = _chunk_rows(n, ch)
        bufs[off[ch]:off[ch + 1], :] = c.zero
        base = U(off[ch] - lo[ch])
        w = _longest_row(start, i0, i1)
        bx = np.empty(w, m_old.dtype)  # m_j
        by = np.empty(w, m_old.dtype)
        bz = np.empty(w, m_old.dtype)
        hxs = np.empty(w, m_old.dtype)  # field at i from j
        hys = np.empty(w, m_old.dtype)
        hzs = np.empty(w, m_old.dtype)
        gxs = np.empty(w, m_old.dtype)  # field at j from i
        gys = np.empty(w, m_old.dtype)
        gzs = np.empty(w, m_old.dtype)
        for ii in range(i0, i1):
            i = U(ii)
            mix = m_old[i, 0]
            miy = m_old[i, 1]
            miz = m_old[i, 2]
            s0 = U(start[i])
            nk = U(start[i + U(1)]) - s0
            for k in range(nk):  # (1) gather m_j
                j = U(index[s0 + k])
                bx[k] = m_old[j, 0]
                by[k] = m_old[j, 1]
                bz[k] = m_old[j, 2]
            for k in range(nk):  # (2) both fields, element-wise
                q = s0 + k
                ax = ux[q]
                ay = uy[q]
                az = uz[q]
                inv_r = ir[q]
                fx, fy, fz = dipole_field(bx[k], by[k], bz[k], ax, ay, az, inv_r, c)
                hxs[k] = fx
                hys[k] = fy
                hzs[k] = fz
                fx, fy, fz = dipole_field(mix, miy, miz, ax, ay, az, inv_r, c)
                gxs[k] = fx
                gys[k] = fy
                gzs[k] = fz
            hx = c.zero
            hy = c.zero
            hz = c.zero
            for k in range(nk):  # (3) sum and scatter, in list order
                j = base + U(index[s0 + k])
                hx += hxs[k]
                hy += hys[k]
                hz += hzs[k]
                bufs[j, 0] += gxs[k]
                bufs[j, 1] += gys[k]
                bufs[j, 2] += gzs[k]
            bufs[base + i, 0] += hx
            bufs[base + i, 1] += hy
            bufs[base + i, 2] += hz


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
    lo, hi, off = win
    n = m.shape[0]
    for ch in prange(N_CHUNKS):
        i0, i1 = _chunk_rows(n, ch)
        bufs[off[ch]:off[ch + 1], :] = c.zero
        base = U(off[ch] - lo[ch])
        w = _longest_row(start, i0, i1)
        bx = np.empty(w, m.dtype)  # m_j
        by = np.empty(w, m.dtype)
        bz = np.empty(w, m.dtype)
        ex = np.empty(w, m.dtype)  # the contact exponential
        near = np.empty(w, U)
        ox = np.empty(w, m.dtype)  # force on i from j
        oy = np.empty(w, m.dtype)
        oz = np.empty(w, m.dtype)
        for ii in range(i0, i1):
            i = U(ii)
            mix = m[i, 0]
            miy = m[i, 1]
            miz = m[i, 2]
            s0 = U(start[i])
            nk = U(start[i + U(1)]) - s0
            ne = U(0)
            for k in range(nk):
                q = s0 + k
                j = U(index[q])
                bx[k] = m[j, 0]
                by[k] = m[j, 1]
                bz[k] = m[j, 2]
                ex[k] = c.zero
                near[ne] = k
                ne += U(1) if ir[q] > rep_inv_r else U(0)
            for t in range(ne):
                k = near[t]
                ex[k] = contact_exp(ir[s0 + k], rep_inv_r, c)
            for k in range(nk):  # (2) the force, element-wise (exact zeros beyond R_c)
                q = s0 + k
                gx, gy, gz = pair_force_e(mix, miy, miz, bx[k], by[k], bz[k], ux[q], uy[q], uz[q], ir[q],
                                          ex[k], c)
                ox[k] = gx
                oy[k] = gy
                oz[k] = gz
            fx = c.zero
            fy = c.zero
            fz = c.zero
            for k in range(nk):  # (3) sum and scatter, in list order
                j = base + U(index[s0 + k])
                fx += ox[k]
                fy += oy[k]
                fz += oz[k]
                bufs[j, 0] -= ox[k]
                bufs[j, 1] -= oy[k]
                bufs[j, 2] -= oz[k]
            bufs[base + i, 0] += fx
            bufs[base + i, 1] += fy
            bufs[base + i, 2] += fz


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
    lo, hi, off = win
    for ch in prange(N_CHUNKS):
        i0, i1 = _chunk_rows(pos.shape[0], ch)
        bufs[off[ch]:off[ch + 1], :] = c.zero
        base = U(off[ch] - lo[ch])
        best = c.rc2
        w = _longest_row(start, i0, i1)
        px = np.empty(w, pos.dtype)  # r_j, float64
        py = np.empty(w, pos.dtype)
        pz = np.empty(w, pos.dtype)
        dxs = np.empty(w, m.dtype)  # r_i - r_j in the run's precision
        dys = np.empty(w, m.dtype)
        dzs = np.empty(w, m.dtype)
        sux = np.empty(w, m.dtype)  # u and 1/r
        suy = np.empty(w, m.dtype)
        suz = np.empty(w, m.dtype)
        sir = np.empty(w, m.dtype)
        rr = np.empty(w, m.dtype)
        bx = np.empty(w, m.dtype)  # m_j
        by = np.empty(w, m.dtype)
        bz = np.empty(w, m.dtype)
        ex = np.empty(w, m.dtype)  # the contact exponential
        near = np.empty(w, U)  # the entries inside the repulsion range
        ox = np.empty(w, m.dtype)  # force on i from j
        oy = np.empty(w, m.dtype)
        oz = np.empty(w, m.dtype)
        for ii in range(i0, i1):
            i = U(ii)
            xi = pos[i, 0]
            yi = pos[i, 1]
            zi = pos[i, 2]
            mix = m[i, 0]
            miy = m[i, 1]
            miz = m[i, 2]
            s0 = U(start[i])
            nk = U(start[i + U(1)]) - s0
            for k in range(nk):  # (1) gather r_j, m_j
                j = U(index[s0 + k])
                px[k] = pos[j, 0]
                py[k] = pos[j, 1]
                pz[k] = pos[j, 2]
                bx[k] = m[j, 0]
                by[k] = m[j, 1]
                bz[k] = m[j, 2]
            for k in range(nk):  # (2a) the separation in float64, rounded once
                sx, sy, sz = separation(xi, yi, zi, px[k], py[k], pz[k], c64)
                dxs[k] = cast_like(sx, c.one)
                dys[k] = cast_like(sy, c.one)
                dzs[k] = cast_like(sz, c.one)
            for k in range(nk):  # (2b) u, 1/r (zeros beyond R_c)
                ax, ay, az, inv_r, r2 = unit_separation(dxs[k], dys[k], dzs[k], c)
                sux[k] = ax
                suy[k] = ay
                suz[k] = az
                sir[k] = inv_r
                rr[k] = r2
            ne = U(0)
            for k in range(nk):  # the closest pair; the entries that need the contact exponential
                best = rr[k] if rr[k] < best else best
                ex[k] = c.zero
                near[ne] = k
                ne += U(1) if sir[k] > rep_inv_r else U(0)
            for t in range(ne):  # the exponential, a libm call (scalar), without a branch per entry
                k = near[t]
                ex[k] = contact_exp(sir[k], rep_inv_r, c)
            for k in range(nk):  # (2c) the force, element-wise
                gx, gy, gz = pair_force_e(mix, miy, miz, bx[k], by[k], bz[k], sux[k], suy[k], suz[k], sir[k],
                                          ex[k], c)
                ox[k] = gx
                oy[k] = gy
                oz[k] = gz
            fx = c.zero
            fy = c.zero
            fz = c.zero
            for k in range(nk):  # (3) sum and scatter, in list order
                j = base + U(index[s0 + k])
                fx += ox[k]
                fy += oy[k]
                fz += oz[k]
                bufs[j, 0] -= ox[k]
                bufs[j, 1] -= oy[k]
                bufs[j, 2] -= oz[k]
            bufs[base + i, 0] += fx
            bufs[base + i, 1] += fy
            bufs[base + i, 2] += fz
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
    lo, hi, off = win
    n = m.shape[0]
    for ch in prange(N_CHUNKS):
        i0, i1 = _chunk_rows(n, ch)
        bufs[off[ch]:off[ch + 1], :] = c.zero
        fbufs[off[ch]:off[ch + 1], :] = c.zero
        base = U(off[ch] - lo[ch])
        w = _longest_row(start, i0, i1)
        bx = np.empty(w, m.dtype)  # m_j
        by = np.empty(w, m.dtype)
        bz = np.empty(w, m.dtype)
        ex = np.empty(w, m.dtype)  # the contact exponential
        near = np.empty(w, U)
        hxs = np.empty(w, m.dtype)  # field at i from j
        hys = np.empty(w, m.dtype)
        hzs = np.empty(w, m.dtype)
        gxs = np.empty(w, m.dtype)  # field at j from i
        gys = np.empty(w, m.dtype)
        gzs = np.empty(w, m.dtype)
        ox = np.empty(w, m.dtype)  # force on i from j
        oy = np.empty(w, m.dtype)
        oz = np.empty(w, m.dtype)
        for ii in range(i0, i1):
            i = U(ii)
            mix = m[i, 0]
            miy = m[i, 1]
            miz = m[i, 2]
            s0 = U(start[i])
            nk = U(start[i + U(1)]) - s0
            ne = U(0)
            for k in range(nk):  # (1) gather m_j; the exponential of the far pairs
                q = s0 + k
                j = U(index[q])
                bx[k] = m[j, 0]
                by[k] = m[j, 1]
                bz[k] = m[j, 2]
                inv_r = ir[q]
                ex[k] = c.zero
                near[ne] = k
                ne += U(1) if (inv_r > rep_inv_r) & (inv_r <= ir_split) else U(0)
            for t in range(ne):
                k = near[t]
                ex[k] = contact_exp(ir[s0 + k], rep_inv_r, c)
            for k in range(nk):  # (2) both fields and the force; near pairs masked to 1/r = 0
                q = s0 + k
                inv_r = ir[q]
                inv_r = inv_r if inv_r <= ir_split else c.zero
                ax = ux[q]
                ay = uy[q]
                az = uz[q]
                fx, fy, fz = dipole_field(bx[k], by[k], bz[k], ax, ay, az, inv_r, c)
                hxs[k] = fx
                hys[k] = fy
                hzs[k] = fz
                fx, fy, fz = dipole_field(mix, miy, miz, ax, ay, az, inv_r, c)
                gxs[k] = fx
                gys[k] = fy
                gzs[k] = fz
                fx, fy, fz = pair_force_e(mix, miy, miz, bx[k], by[k], bz[k], ax, ay, az, inv_r, ex[k], c)
                ox[k] = fx
                oy[k] = fy
                oz[k] = fz
            hx = c.zero
            hy = c.zero
            hz = c.zero
            fx = c.zero
            fy = c.zero
            fz = c.zero
            for k in range(nk):  # (3) sums and scatters, in list order
                j = base + U(index[s0 + k])
                hx += hxs[k]
                hy += hys[k]
                hz += hzs[k]
                bufs[j, 0] += gxs[k]
                bufs[j, 1] += gys[k]
                bufs[j, 2] += gzs[k]
                fx += ox[k]
                fy += oy[k]
                fz += oz[k]
                fbufs[j, 0] -= ox[k]
                fbufs[j, 1] -= oy[k]
                fbufs[j, 2] -= oz[k]
            bufs[base + i, 0] += hx
            bufs[base + i, 1] += hy
            bufs[base + i, 2] += hz
            fbufs[base + i, 0] += fx
            fbufs[base + i, 1] += fy
            fbufs[base + i, 2] += fz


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
            if ir[q] > ir_min:
                k += 1
        counts[i + 1] = k


@cpu_kernel
def _fill_near(start, index, ir, ir_min, new_start, new_index):
    for i in prange(start.shape[0] - 1):
        k = new_start[i]
        for q in range(start[i], start[i + 1]):
            if ir[q] > ir_min:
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
    """Overdamped velocity (Eq. 18) [a / t_u] of every particle (:func:`simcore.motion.velocity`):
    v = gamma y x + F for free particles, 0 for bottom-pinned and gamma h x for top-pinned ones."""
    n = pos.shape[0]
    for i in prange(n):
        vx, vy, vz = velocity(pinned[i], pos[i, 1], force[i, 0], force[i, 1], force[i, 2], c)
        vel[i, 0] = vx
        vel[i, 1] = vy
        vel[i, 2] = vz


@cpu_kernel
def contact_pairs(pos, start, index, c):
    """Connected pairs i < j of the half list (:func:`simcore.pairs.in_contact`, float64 ``c``):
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
