"""Pair loops over the half Verlet list in the patterns the probe compares.

Every loop has the shape of the CPU backend's (simcore/backends/cpu/kernels.py): the
rows are split into ``N_CHUNKS`` fixed blocks, a block runs its rows in
order and scatters into its own buffer ``bufs[off[ch]:off[ch+1]]``
(particle j at ``off[ch] - lo[ch] + j``), and the buffers are summed in
block order afterwards (``simcore.backends.cpu.kernels._reduce_sum``). Each factory
takes the fastmath setting (False or a set of LLVM flags) and returns a
fresh, uncached dispatcher, so that every variant is compiled (and its
compile time measured) on its own.

Patterns, per row i (its list entries q = start[i] .. start[i+1]-1, j = index[q]):

plain
    one loop: load j's data, compute the pair, add to i's accumulator and
    scatter to j's buffer entry (what the backend does now);
plain_u
    the same loop with unsigned indices (see below): a control, to tell
    the gain of the index arithmetic from that of the vector units;
gcs (gather, compute, sum-scatter)
    (1) a scalar loop copies j's data into small contiguous scratch arrays;
    (2) an element-wise loop computes the pair terms into scratch arrays,
    with no reduction and masks written as selects, which LLVM vectorises
    under strict IEEE arithmetic; (3) a scalar loop, in list order, adds the
    terms to i's accumulator and scatters them to j. Each particle's sum has
    the terms of the plain loop in the same order: the results are the same
    bits wherever the per-pair arithmetic is the same;
cl<W> (j-clusters)
    the row is a list of clusters of W consecutive particles; step (1)
    copies W consecutive rows per cluster, step (2) runs over all the lanes
    (lanes with j <= i, j >= N or r >= R_c give exact zeros), step (3)
    scatters to W consecutive j.

Families (the loop bodies of the backend's passes):

pforce
    the magnetic pair force (Eq. 6) from positions: separation with the
    minimum image in x and z, 1/r, r_hat, the force; float64 positions,
    the pair arithmetic in the precision of ``c`` (as ``_geometry``);
sweep
    one Jacobi sweep over the stored geometry (as ``_sweep``): the field at
    i from m_j and at j from m_i;
forces
    the pair force over the stored geometry (as ``_forces``), with the
    contact exponential where 1/r > rep_inv_r;
geom
    the stored geometry from positions (as ``_geometry``; ``fuse`` 0, or 1
    with the first cold sweep m = y);
far
    the multirate far pass (as ``_far``): field and force of the pairs with
    r_split <= r < R_c.

Unsigned indices (``U = np.uint64``; every probe loop but pforce_plain):
numba wraps negative indices (``a[-1]``), and for ``ux[s0 + k]`` with
``s0`` read from memory LLVM cannot prove the index non-negative, so every
element gets a select and the vectoriser sees a non-affine address: it
emulates a gather (one vmovsd/vmovhpd per element). An unsigned index has
no wraparound: contiguous vector loads and stores in the element-wise
loops, and three instructions less per index in the scalar ones. Mixed
signed/unsigned integer arithmetic is float64 in numba, so every operand of
an index expression is converted.

The plain loops of sweep, forces, geom and far are the backend's own kernels
(:data:`REAL`); :func:`rejit` compiles them again with other fastmath flags.
"""

import math

import numba
import numpy as np
from numba import prange

from simcore.backends.cpu import kernels as real
from simcore.backends.cpu.rows import N_CHUNKS, chunk_rows as _chunk_rows
from simcore.backends.cpu.vmath import cast_like
from simcore.model.pairs import dipole_field, pair_force

U = np.uint64
STRICT = False
NR = {"nsz", "arcp", "contract", "afn"}  # LLVM fast-math flags without reassoc
FASTMATH = {"strict": STRICT, "nr": NR}

REAL = {"sweep": real._sweep, "forces": real._forces, "geom": real._geometry, "far": real._far}


def _jit(fm):
    return numba.njit(parallel=True, nogil=True, error_model="numpy", boundscheck=False, fastmath=fm)


def rejit(family, fm):
    """The backend's own loop for ``family``, compiled afresh with fastmath ``fm``."""
    return numba.njit(parallel=True, nogil=True, error_model="numpy", fastmath=fm)(REAL[family].py_func)


@numba.njit(inline="always", error_model="numpy")
def _mimage(d, h, hh):
    # simcore.model.pairs.periodic_fold as selects (the same values)
    return d - h if d > hh else (d + h if d < -hh else d)


@numba.njit(inline="always", error_model="numpy")
def _dipole_force(dx, dy, dz, mix, miy, miz, mjx, mjy, mjz, valid, c):
    """Magnetic force on i from j (Eq. 6) at separation (dx, dy, dz) = r_i - r_j; exact zeros
    beyond R_c or where ``valid`` is False. The arithmetic of simcore.model.pairs.pair_force."""
    r2 = dx * dx + dy * dy + dz * dz
    ok = (r2 < c.rc2) & valid
    inv_r = c.one / math.sqrt(r2 if ok else c.one)
    inv_r = inv_r if ok else c.zero
    ux = dx * inv_r
    uy = dy * inv_r
    uz = dz * inv_r
    mi_u = mix * ux + miy * uy + miz * uz
    mj_u = mjx * ux + mjy * uy + mjz * uz
    mi_mj = mix * mjx + miy * mjy + miz * mjz
    inv_r2 = inv_r * inv_r
    inv_r4 = inv_r2 * inv_r2
    radial = (mi_mj - c.five * mi_u * mj_u) * inv_r4
    return (
        (mi_u * mjx + mj_u * mix) * inv_r4 + radial * ux,
        (mi_u * mjy + mj_u * miy) * inv_r4 + radial * uy,
        (mi_u * mjz + mj_u * miz) * inv_r4 + radial * uz,
    )


# ---- pforce: the dipole force from positions ------------------------------------------------
# signature: (pos (Np, 3) f64, start, index, m (Np, 3), c, c64, bufs, win, n, mrow)

def pforce_plain(fm):
    @_jit(fm)
    def pforce_plain(pos, start, index, m, c, c64, bufs, win, n, mrow):
        lo, hi, off = win
        h = c64.h
        hh = c64.h * c64.half
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = off[ch] - lo[ch]
            for i in range(i0, i1):
                xi = pos[i, 0]
                yi = pos[i, 1]
                zi = pos[i, 2]
                mix = m[i, 0]
                miy = m[i, 1]
                miz = m[i, 2]
                fx = c.zero
                fy = c.zero
                fz = c.zero
                for q in range(start[i], start[i + 1]):
                    j = index[q]
                    dx = cast_like(_mimage(xi - pos[j, 0], h, hh), c.one)
                    dy = cast_like(yi - pos[j, 1], c.one)
                    dz = cast_like(_mimage(zi - pos[j, 2], h, hh), c.one)
                    gx, gy, gz = _dipole_force(dx, dy, dz, mix, miy, miz, m[j, 0], m[j, 1], m[j, 2], True, c)
                    fx += gx
                    fy += gy
                    fz += gz
                    bufs[base + j, 0] -= gx
                    bufs[base + j, 1] -= gy
                    bufs[base + j, 2] -= gz
                bufs[base + i, 0] += fx
                bufs[base + i, 1] += fy
                bufs[base + i, 2] += fz
    return pforce_plain


def pforce_plain_u(fm):
    @_jit(fm)
    def pforce_plain_u(pos, start, index, m, c, c64, bufs, win, n, mrow):
        lo, hi, off = win
        h = c64.h
        hh = c64.h * c64.half
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            for ii in range(i0, i1):
                i = U(ii)
                xi = pos[i, 0]
                yi = pos[i, 1]
                zi = pos[i, 2]
                mix = m[i, 0]
                miy = m[i, 1]
                miz = m[i, 2]
                fx = c.zero
                fy = c.zero
                fz = c.zero
                for q in range(U(start[i]), U(start[i + U(1)])):
                    j = U(index[q])
                    dx = cast_like(_mimage(xi - pos[j, 0], h, hh), c.one)
                    dy = cast_like(yi - pos[j, 1], c.one)
                    dz = cast_like(_mimage(zi - pos[j, 2], h, hh), c.one)
                    gx, gy, gz = _dipole_force(dx, dy, dz, mix, miy, miz, m[j, 0], m[j, 1], m[j, 2], True, c)
                    fx += gx
                    fy += gy
                    fz += gz
                    bufs[base + j, 0] -= gx
                    bufs[base + j, 1] -= gy
                    bufs[base + j, 2] -= gz
                bufs[base + i, 0] += fx
                bufs[base + i, 1] += fy
                bufs[base + i, 2] += fz
    return pforce_plain_u


def pforce_gcs(fm):
    @_jit(fm)
    def pforce_gcs(pos, start, index, m, c, c64, bufs, win, n, mrow):
        lo, hi, off = win
        h = c64.h
        hh = c64.h * c64.half
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            px = np.empty(mrow, pos.dtype)
            py = np.empty(mrow, pos.dtype)
            pz = np.empty(mrow, pos.dtype)
            qx = np.empty(mrow, m.dtype)
            qy = np.empty(mrow, m.dtype)
            qz = np.empty(mrow, m.dtype)
            ox = np.empty(mrow, m.dtype)
            oy = np.empty(mrow, m.dtype)
            oz = np.empty(mrow, m.dtype)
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
                for k in range(nk):  # (1) gather
                    j = U(index[s0 + k])
                    px[k] = pos[j, 0]
                    py[k] = pos[j, 1]
                    pz[k] = pos[j, 2]
                    qx[k] = m[j, 0]
                    qy[k] = m[j, 1]
                    qz[k] = m[j, 2]
                for k in range(nk):  # (2) compute, element-wise
                    dx = cast_like(_mimage(xi - px[k], h, hh), c.one)
                    dy = cast_like(yi - py[k], c.one)
                    dz = cast_like(_mimage(zi - pz[k], h, hh), c.one)
                    gx, gy, gz = _dipole_force(dx, dy, dz, mix, miy, miz, qx[k], qy[k], qz[k], True, c)
                    ox[k] = gx
                    oy[k] = gy
                    oz[k] = gz
                fx = c.zero
                fy = c.zero
                fz = c.zero
                for k in range(nk):  # (3) sum and scatter, in list order
                    j = U(index[s0 + k])
                    gx = ox[k]
                    gy = oy[k]
                    gz = oz[k]
                    fx += gx
                    fy += gy
                    fz += gz
                    bufs[base + j, 0] -= gx
                    bufs[base + j, 1] -= gy
                    bufs[base + j, 2] -= gz
                bufs[base + i, 0] += fx
                bufs[base + i, 1] += fy
                bufs[base + i, 2] += fz
    return pforce_gcs


def pforce_cluster(fm, w):
    """j-clusters of ``w``: start/index are the cluster row starts and cluster ids; pos and m
    padded to a multiple of w rows; mrow the longest cluster row times w."""
    wu = U(w)

    @_jit(fm)
    def pforce_cluster(pos, start, index, m, c, c64, bufs, win, n, mrow):
        lo, hi, off = win
        h = c64.h
        hh = c64.h * c64.half
        nu = U(n)
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            px = np.empty(mrow, pos.dtype)
            py = np.empty(mrow, pos.dtype)
            pz = np.empty(mrow, pos.dtype)
            qx = np.empty(mrow, m.dtype)
            qy = np.empty(mrow, m.dtype)
            qz = np.empty(mrow, m.dtype)
            ok = np.empty(mrow, np.bool_)
            ox = np.empty(mrow, m.dtype)
            oy = np.empty(mrow, m.dtype)
            oz = np.empty(mrow, m.dtype)
            for ii in range(i0, i1):
                i = U(ii)
                xi = pos[i, 0]
                yi = pos[i, 1]
                zi = pos[i, 2]
                mix = m[i, 0]
                miy = m[i, 1]
                miz = m[i, 2]
                s0 = U(start[i])
                ncl = U(start[i + U(1)]) - s0
                for a in range(ncl):  # (1) W consecutive rows per cluster
                    j0 = U(index[s0 + a]) * wu
                    for l in range(wu):
                        k = a * wu + l
                        j = j0 + l
                        px[k] = pos[j, 0]
                        py[k] = pos[j, 1]
                        pz[k] = pos[j, 2]
                        qx[k] = m[j, 0]
                        qy[k] = m[j, 1]
                        qz[k] = m[j, 2]
                        ok[k] = (j > i) & (j < nu)
                for k in range(ncl * wu):  # (2) every lane
                    dx = cast_like(_mimage(xi - px[k], h, hh), c.one)
                    dy = cast_like(yi - py[k], c.one)
                    dz = cast_like(_mimage(zi - pz[k], h, hh), c.one)
                    gx, gy, gz = _dipole_force(dx, dy, dz, mix, miy, miz, qx[k], qy[k], qz[k], ok[k], c)
                    ox[k] = gx
                    oy[k] = gy
                    oz[k] = gz
                fx = c.zero
                fy = c.zero
                fz = c.zero
                for a in range(ncl):  # (3) lanes in order, W consecutive j per cluster
                    jb = base + U(index[s0 + a]) * wu
                    for l in range(wu):
                        k = a * wu + l
                        gx = ox[k]
                        gy = oy[k]
                        gz = oz[k]
                        fx += gx
                        fy += gy
                        fz += gz
                        bufs[jb + l, 0] -= gx
                        bufs[jb + l, 1] -= gy
                        bufs[jb + l, 2] -= gz
                bufs[base + i, 0] += fx
                bufs[base + i, 1] += fy
                bufs[base + i, 2] += fz
    return pforce_cluster


# ---- sweep: one Jacobi sweep over the stored geometry ---------------------------------------
# signature: that of simcore.backends.cpu.kernels._sweep plus mrow:
# (start, index, ux, uy, uz, ir, m_old, c, bufs, win, mrow)

def sweep_plain_u(fm):
    @_jit(fm)
    def sweep_plain_u(start, index, ux, uy, uz, ir, m_old, c, bufs, win, mrow):
        lo, hi, off = win
        n = m_old.shape[0]
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            for ii in range(i0, i1):
                i = U(ii)
                mix = m_old[i, 0]
                miy = m_old[i, 1]
                miz = m_old[i, 2]
                hx = c.zero
                hy = c.zero
                hz = c.zero
                for q in range(U(start[i]), U(start[i + U(1)])):
                    j = U(index[q])
                    ax = ux[q]
                    ay = uy[q]
                    az = uz[q]
                    inv_r = ir[q]
                    fx, fy, fz = dipole_field(m_old[j, 0], m_old[j, 1], m_old[j, 2], ax, ay, az, inv_r, c)
                    hx += fx
                    hy += fy
                    hz += fz
                    gx, gy, gz = dipole_field(mix, miy, miz, ax, ay, az, inv_r, c)
                    bufs[base + j, 0] += gx
                    bufs[base + j, 1] += gy
                    bufs[base + j, 2] += gz
                bufs[base + i, 0] += hx
                bufs[base + i, 1] += hy
                bufs[base + i, 2] += hz
    return sweep_plain_u


def sweep_gcs(fm, parts=3):
    """``parts`` < 3 leaves out the later steps (a cost breakdown; the output is then wrong)."""
    @_jit(fm)
    def sweep_gcs(start, index, ux, uy, uz, ir, m_old, c, bufs, win, mrow):
        lo, hi, off = win
        n = m_old.shape[0]
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            bx = np.empty(mrow, m_old.dtype)
            by = np.empty(mrow, m_old.dtype)
            bz = np.empty(mrow, m_old.dtype)
            hxs = np.empty(mrow, m_old.dtype)
            hys = np.empty(mrow, m_old.dtype)
            hzs = np.empty(mrow, m_old.dtype)
            gxs = np.empty(mrow, m_old.dtype)
            gys = np.empty(mrow, m_old.dtype)
            gzs = np.empty(mrow, m_old.dtype)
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
                if parts < 2:
                    continue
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
                    gx, gy, gz = dipole_field(mix, miy, miz, ax, ay, az, inv_r, c)
                    gxs[k] = gx
                    gys[k] = gy
                    gzs[k] = gz
                if parts < 3:
                    continue
                hx = c.zero
                hy = c.zero
                hz = c.zero
                for k in range(nk):  # (3) sum and scatter, in list order
                    j = U(index[s0 + k])
                    hx += hxs[k]
                    hy += hys[k]
                    hz += hzs[k]
                    bufs[base + j, 0] += gxs[k]
                    bufs[base + j, 1] += gys[k]
                    bufs[base + j, 2] += gzs[k]
                bufs[base + i, 0] += hx
                bufs[base + i, 1] += hy
                bufs[base + i, 2] += hz
    return sweep_gcs


def sweep_cluster(fm, w):
    """j-clusters of ``w``: start/index the cluster rows, ux..ir per lane (row i's lanes from
    start[i] * w), m_old padded to a multiple of w rows."""
    wu = U(w)

    @_jit(fm)
    def sweep_cluster(start, index, ux, uy, uz, ir, m_old, c, bufs, win, mrow, n):
        lo, hi, off = win
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            bx = np.empty(mrow, m_old.dtype)
            by = np.empty(mrow, m_old.dtype)
            bz = np.empty(mrow, m_old.dtype)
            hxs = np.empty(mrow, m_old.dtype)
            hys = np.empty(mrow, m_old.dtype)
            hzs = np.empty(mrow, m_old.dtype)
            gxs = np.empty(mrow, m_old.dtype)
            gys = np.empty(mrow, m_old.dtype)
            gzs = np.empty(mrow, m_old.dtype)
            for ii in range(i0, i1):
                i = U(ii)
                mix = m_old[i, 0]
                miy = m_old[i, 1]
                miz = m_old[i, 2]
                s0 = U(start[i])
                ncl = U(start[i + U(1)]) - s0
                lane0 = s0 * wu
                for a in range(ncl):  # (1) W consecutive rows per cluster
                    j0 = U(index[s0 + a]) * wu
                    for l in range(wu):
                        bx[a * wu + l] = m_old[j0 + l, 0]
                        by[a * wu + l] = m_old[j0 + l, 1]
                        bz[a * wu + l] = m_old[j0 + l, 2]
                for k in range(ncl * wu):  # (2) every lane
                    q = lane0 + k
                    ax = ux[q]
                    ay = uy[q]
                    az = uz[q]
                    inv_r = ir[q]
                    fx, fy, fz = dipole_field(bx[k], by[k], bz[k], ax, ay, az, inv_r, c)
                    hxs[k] = fx
                    hys[k] = fy
                    hzs[k] = fz
                    gx, gy, gz = dipole_field(mix, miy, miz, ax, ay, az, inv_r, c)
                    gxs[k] = gx
                    gys[k] = gy
                    gzs[k] = gz
                hx = c.zero
                hy = c.zero
                hz = c.zero
                for a in range(ncl):  # (3) lanes in order
                    jb = base + U(index[s0 + a]) * wu
                    for l in range(wu):
                        k = a * wu + l
                        hx += hxs[k]
                        hy += hys[k]
                        hz += hzs[k]
                        bufs[jb + l, 0] += gxs[k]
                        bufs[jb + l, 1] += gys[k]
                        bufs[jb + l, 2] += gzs[k]
                bufs[base + i, 0] += hx
                bufs[base + i, 1] += hy
                bufs[base + i, 2] += hz
    return sweep_cluster


# ---- forces: the pair force over the stored geometry ----------------------------------------
# signature: that of simcore.backends.cpu.kernels._forces plus mrow:
# (start, index, ux, uy, uz, ir, m, c, bufs, win, rep_inv_r, mrow)

def forces_plain_u(fm):
    @_jit(fm)
    def forces_plain_u(start, index, ux, uy, uz, ir, m, c, bufs, win, rep_inv_r, mrow):
        lo, hi, off = win
        n = m.shape[0]
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            for ii in range(i0, i1):
                i = U(ii)
                mix = m[i, 0]
                miy = m[i, 1]
                miz = m[i, 2]
                fx = c.zero
                fy = c.zero
                fz = c.zero
                for q in range(U(start[i]), U(start[i + U(1)])):
                    inv_r = ir[q]
                    if inv_r == c.zero:  # beyond R_c
                        continue
                    j = U(index[q])
                    r = c.one / inv_r if inv_r > rep_inv_r else c.inf
                    gx, gy, gz = pair_force(
                        mix, miy, miz, m[j, 0], m[j, 1], m[j, 2], ux[q], uy[q], uz[q], r, inv_r, c
                    )
                    fx += gx
                    fy += gy
                    fz += gz
                    bufs[base + j, 0] -= gx
                    bufs[base + j, 1] -= gy
                    bufs[base + j, 2] -= gz
                bufs[base + i, 0] += fx
                bufs[base + i, 1] += fy
                bufs[base + i, 2] += fz
    return forces_plain_u


def forces_gcs(fm):
    """The contact exponential, a call LLVM cannot vectorise without a vector maths library,
    is evaluated in the scalar gather loop (only where 1/r > rep_inv_r); exp(-inf) = 0 elsewhere,
    as in the plain loop."""
    @_jit(fm)
    def forces_gcs(start, index, ux, uy, uz, ir, m, c, bufs, win, rep_inv_r, mrow):
        lo, hi, off = win
        n = m.shape[0]
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            bx = np.empty(mrow, m.dtype)
            by = np.empty(mrow, m.dtype)
            bz = np.empty(mrow, m.dtype)
            ex = np.empty(mrow, m.dtype)
            ox = np.empty(mrow, m.dtype)
            oy = np.empty(mrow, m.dtype)
            oz = np.empty(mrow, m.dtype)
            for ii in range(i0, i1):
                i = U(ii)
                mix = m[i, 0]
                miy = m[i, 1]
                miz = m[i, 2]
                s0 = U(start[i])
                nk = U(start[i + U(1)]) - s0
                for k in range(nk):  # (1) gather m_j; the exponential
                    q = s0 + k
                    j = U(index[q])
                    bx[k] = m[j, 0]
                    by[k] = m[j, 1]
                    bz[k] = m[j, 2]
                    inv_r = ir[q]
                    ex[k] = math.exp(c.k - c.k_half * (c.one / inv_r)) if inv_r > rep_inv_r else c.zero
                for k in range(nk):  # (2) the force, element-wise (pair_force's arithmetic)
                    q = s0 + k
                    ax = ux[q]
                    ay = uy[q]
                    az = uz[q]
                    inv_r = ir[q]
                    mjx = bx[k]
                    mjy = by[k]
                    mjz = bz[k]
                    mi_u = mix * ax + miy * ay + miz * az
                    mj_u = mjx * ax + mjy * ay + mjz * az
                    mi_mj = mix * mjx + miy * mjy + miz * mjz
                    inv_r2 = inv_r * inv_r
                    inv_r4 = inv_r2 * inv_r2
                    radial = (mi_mj - c.five * mi_u * mj_u) * inv_r4 + c.q * mi_mj * ex[k]
                    ox[k] = (mi_u * mjx + mj_u * mix) * inv_r4 + radial * ax
                    oy[k] = (mi_u * mjy + mj_u * miy) * inv_r4 + radial * ay
                    oz[k] = (mi_u * mjz + mj_u * miz) * inv_r4 + radial * az
                fx = c.zero
                fy = c.zero
                fz = c.zero
                for k in range(nk):  # (3) sum and scatter, in list order
                    j = U(index[s0 + k])
                    gx = ox[k]
                    gy = oy[k]
                    gz = oz[k]
                    fx += gx
                    fy += gy
                    fz += gz
                    bufs[base + j, 0] -= gx
                    bufs[base + j, 1] -= gy
                    bufs[base + j, 2] -= gz
                bufs[base + i, 0] += fx
                bufs[base + i, 1] += fy
                bufs[base + i, 2] += fz
    return forces_gcs


# ---- geom: the stored geometry from positions -----------------------------------------------
# signature: that of simcore.backends.cpu.kernels._geometry plus mrow (fuse 0 or 1 only):
# (pos, start, index, c, c64, ux, uy, uz, ir, fuse, m_src, bufs, win, rmin2, mrow)

def geom_gcs(fm):
    """Step (2) writes the geometry straight to its list entries (contiguous stores); the
    smallest r^2 is taken in a scalar loop (a min reduction needs nnan to vectorise)."""
    @_jit(fm)
    def geom_gcs(pos, start, index, c, c64, ux, uy, uz, ir, fuse, m_src, bufs, win, rmin2, mrow):
        lo, hi, off = win
        h = c64.h
        hh = c64.h * c64.half
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(pos.shape[0], ch)
            if fuse:
                bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            best = c.rc2
            px = np.empty(mrow, pos.dtype)
            py = np.empty(mrow, pos.dtype)
            pz = np.empty(mrow, pos.dtype)
            rr = np.empty(mrow, ux.dtype)
            hxs = np.empty(mrow, ux.dtype)
            hys = np.empty(mrow, ux.dtype)
            hzs = np.empty(mrow, ux.dtype)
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
                if fuse == 1:
                    for k in range(nk):  # (2) geometry and the field of m = y, element-wise
                        q = s0 + k
                        dx = cast_like(_mimage(xi - px[k], h, hh), c.one)
                        dy = cast_like(yi - py[k], c.one)
                        dz = cast_like(_mimage(zi - pz[k], h, hh), c.one)
                        r2 = dx * dx + dy * dy + dz * dz
                        ok = r2 < c.rc2
                        inv_r = c.one / math.sqrt(r2 if ok else c.one)
                        ax = dx * inv_r if ok else c.zero
                        ay = dy * inv_r if ok else c.zero
                        az = dz * inv_r if ok else c.zero
                        inv_r = inv_r if ok else c.zero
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
                    for k in range(nk):  # (3) sum and scatter, in list order
                        j = U(index[s0 + k])
                        if rr[k] < best:
                            best = rr[k]
                        hx += hxs[k]
                        hy += hys[k]
                        hz += hzs[k]
                        bufs[base + j, 0] += hxs[k]
                        bufs[base + j, 1] += hys[k]
                        bufs[base + j, 2] += hzs[k]
                    bufs[base + i, 0] += hx
                    bufs[base + i, 1] += hy
                    bufs[base + i, 2] += hz
                else:
                    for k in range(nk):  # (2) geometry, element-wise
                        q = s0 + k
                        dx = cast_like(_mimage(xi - px[k], h, hh), c.one)
                        dy = cast_like(yi - py[k], c.one)
                        dz = cast_like(_mimage(zi - pz[k], h, hh), c.one)
                        r2 = dx * dx + dy * dy + dz * dz
                        ok = r2 < c.rc2
                        inv_r = c.one / math.sqrt(r2 if ok else c.one)
                        ux[q] = dx * inv_r if ok else c.zero
                        uy[q] = dy * inv_r if ok else c.zero
                        uz[q] = dz * inv_r if ok else c.zero
                        ir[q] = inv_r if ok else c.zero
                        rr[k] = r2
                    for k in range(nk):
                        if rr[k] < best:
                            best = rr[k]
            rmin2[ch] = best
    return geom_gcs


# ---- far: the far pairs' field and force in one pass (multirate) ----------------------------
# signature: that of simcore.backends.cpu.kernels._far plus mrow:
# (start, index, ux, uy, uz, ir, m, c, bufs, fbufs, win, rep_inv_r, ir_split, mrow)

def far_gcs(fm):
    """The plain loop skips near pairs and pairs beyond R_c (``continue``); here they are
    masked to 1/r = 0, which makes every term an exact zero."""
    @_jit(fm)
    def far_gcs(start, index, ux, uy, uz, ir, m, c, bufs, fbufs, win, rep_inv_r, ir_split, mrow):
        lo, hi, off = win
        n = m.shape[0]
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            fbufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            bx = np.empty(mrow, m.dtype)
            by = np.empty(mrow, m.dtype)
            bz = np.empty(mrow, m.dtype)
            ex = np.empty(mrow, m.dtype)
            hxs = np.empty(mrow, m.dtype)
            hys = np.empty(mrow, m.dtype)
            hzs = np.empty(mrow, m.dtype)
            gxs = np.empty(mrow, m.dtype)
            gys = np.empty(mrow, m.dtype)
            gzs = np.empty(mrow, m.dtype)
            ox = np.empty(mrow, m.dtype)
            oy = np.empty(mrow, m.dtype)
            oz = np.empty(mrow, m.dtype)
            for ii in range(i0, i1):
                i = U(ii)
                mix = m[i, 0]
                miy = m[i, 1]
                miz = m[i, 2]
                s0 = U(start[i])
                nk = U(start[i + U(1)]) - s0
                for k in range(nk):  # (1) gather m_j; the exponential
                    q = s0 + k
                    j = U(index[q])
                    bx[k] = m[j, 0]
                    by[k] = m[j, 1]
                    bz[k] = m[j, 2]
                    inv_r = ir[q]
                    far = inv_r <= ir_split
                    ex[k] = math.exp(c.k - c.k_half * (c.one / inv_r)) if far and inv_r > rep_inv_r else c.zero
                for k in range(nk):  # (2) both fields and the force, element-wise
                    q = s0 + k
                    inv_r = ir[q]
                    inv_r = inv_r if inv_r <= ir_split else c.zero
                    ax = ux[q]
                    ay = uy[q]
                    az = uz[q]
                    mjx = bx[k]
                    mjy = by[k]
                    mjz = bz[k]
                    fx, fy, fz = dipole_field(mjx, mjy, mjz, ax, ay, az, inv_r, c)
                    hxs[k] = fx
                    hys[k] = fy
                    hzs[k] = fz
                    fx, fy, fz = dipole_field(mix, miy, miz, ax, ay, az, inv_r, c)
                    gxs[k] = fx
                    gys[k] = fy
                    gzs[k] = fz
                    mi_u = mix * ax + miy * ay + miz * az
                    mj_u = mjx * ax + mjy * ay + mjz * az
                    mi_mj = mix * mjx + miy * mjy + miz * mjz
                    inv_r2 = inv_r * inv_r
                    inv_r4 = inv_r2 * inv_r2
                    radial = (mi_mj - c.five * mi_u * mj_u) * inv_r4 + c.q * mi_mj * ex[k]
                    ox[k] = (mi_u * mjx + mj_u * mix) * inv_r4 + radial * ax
                    oy[k] = (mi_u * mjy + mj_u * miy) * inv_r4 + radial * ay
                    oz[k] = (mi_u * mjz + mj_u * miz) * inv_r4 + radial * az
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
    return far_gcs


# ---- gcs2: the float64 separation in its own element-wise loop ------------------------------
# In a float32 run the separation is taken in float64 and rounded once; in one loop with the
# float32 arithmetic the vectoriser picks 4 lanes (the float64 width) for all of it. A loop
# for the float64 part, writing float32 scratch, lets the float32 loop run on 8 lanes.

def pforce_gcs2(fm):
    @_jit(fm)
    def pforce_gcs2(pos, start, index, m, c, c64, bufs, win, n, mrow):
        lo, hi, off = win
        h = c64.h
        hh = c64.h * c64.half
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            px = np.empty(mrow, pos.dtype)
            py = np.empty(mrow, pos.dtype)
            pz = np.empty(mrow, pos.dtype)
            dxs = np.empty(mrow, m.dtype)
            dys = np.empty(mrow, m.dtype)
            dzs = np.empty(mrow, m.dtype)
            qx = np.empty(mrow, m.dtype)
            qy = np.empty(mrow, m.dtype)
            qz = np.empty(mrow, m.dtype)
            ox = np.empty(mrow, m.dtype)
            oy = np.empty(mrow, m.dtype)
            oz = np.empty(mrow, m.dtype)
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
                for k in range(nk):  # (1) gather
                    j = U(index[s0 + k])
                    px[k] = pos[j, 0]
                    py[k] = pos[j, 1]
                    pz[k] = pos[j, 2]
                    qx[k] = m[j, 0]
                    qy[k] = m[j, 1]
                    qz[k] = m[j, 2]
                for k in range(nk):  # (2a) the separation, float64, rounded once
                    dxs[k] = cast_like(_mimage(xi - px[k], h, hh), c.one)
                    dys[k] = cast_like(yi - py[k], c.one)
                    dzs[k] = cast_like(_mimage(zi - pz[k], h, hh), c.one)
                for k in range(nk):  # (2b) the force in the run's precision
                    gx, gy, gz = _dipole_force(dxs[k], dys[k], dzs[k], mix, miy, miz, qx[k], qy[k], qz[k], True, c)
                    ox[k] = gx
                    oy[k] = gy
                    oz[k] = gz
                fx = c.zero
                fy = c.zero
                fz = c.zero
                for k in range(nk):  # (3) sum and scatter, in list order
                    j = U(index[s0 + k])
                    gx = ox[k]
                    gy = oy[k]
                    gz = oz[k]
                    fx += gx
                    fy += gy
                    fz += gz
                    bufs[base + j, 0] -= gx
                    bufs[base + j, 1] -= gy
                    bufs[base + j, 2] -= gz
                bufs[base + i, 0] += fx
                bufs[base + i, 1] += fy
                bufs[base + i, 2] += fz
    return pforce_gcs2


def geom_gcs2(fm):
    @_jit(fm)
    def geom_gcs2(pos, start, index, c, c64, ux, uy, uz, ir, fuse, m_src, bufs, win, rmin2, mrow):
        lo, hi, off = win
        h = c64.h
        hh = c64.h * c64.half
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(pos.shape[0], ch)
            if fuse:
                bufs[off[ch]:off[ch + 1], :] = c.zero
            base = U(off[ch] - lo[ch])
            best = c.rc2
            px = np.empty(mrow, pos.dtype)
            py = np.empty(mrow, pos.dtype)
            pz = np.empty(mrow, pos.dtype)
            dxs = np.empty(mrow, ux.dtype)
            dys = np.empty(mrow, ux.dtype)
            dzs = np.empty(mrow, ux.dtype)
            rr = np.empty(mrow, ux.dtype)
            hxs = np.empty(mrow, ux.dtype)
            hys = np.empty(mrow, ux.dtype)
            hzs = np.empty(mrow, ux.dtype)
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
                for k in range(nk):  # (2a) the separation, float64, rounded once
                    dxs[k] = cast_like(_mimage(xi - px[k], h, hh), c.one)
                    dys[k] = cast_like(yi - py[k], c.one)
                    dzs[k] = cast_like(_mimage(zi - pz[k], h, hh), c.one)
                if fuse == 1:
                    for k in range(nk):  # (2b) geometry and the field of m = y
                        q = s0 + k
                        dx = dxs[k]
                        dy = dys[k]
                        dz = dzs[k]
                        r2 = dx * dx + dy * dy + dz * dz
                        ok = r2 < c.rc2
                        inv_r = c.one / math.sqrt(r2 if ok else c.one)
                        ax = dx * inv_r if ok else c.zero
                        ay = dy * inv_r if ok else c.zero
                        az = dz * inv_r if ok else c.zero
                        inv_r = inv_r if ok else c.zero
                        ux[q] = ax
                        uy[q] = ay
                        uz[q] = az
                        ir[q] = inv_r
                        rr[k] = r2
                        fx, fy, fz = dipole_field(c.zero, c.one, c.zero, ax, ay, az, inv_r, c)
                        hxs[k] = fx
                        hys[k] = fy
                        hzs[k] = fz
                else:
                    for k in range(nk):  # (2b) geometry
                        q = s0 + k
                        dx = dxs[k]
                        dy = dys[k]
                        dz = dzs[k]
                        r2 = dx * dx + dy * dy + dz * dz
                        ok = r2 < c.rc2
                        inv_r = c.one / math.sqrt(r2 if ok else c.one)
                        ux[q] = dx * inv_r if ok else c.zero
                        uy[q] = dy * inv_r if ok else c.zero
                        uz[q] = dz * inv_r if ok else c.zero
                        ir[q] = inv_r if ok else c.zero
                        rr[k] = r2
                if fuse == 1:
                    hx = c.zero
                    hy = c.zero
                    hz = c.zero
                    for k in range(nk):  # (3) sum and scatter, in list order
                        j = U(index[s0 + k])
                        if rr[k] < best:
                            best = rr[k]
                        hx += hxs[k]
                        hy += hys[k]
                        hz += hzs[k]
                        bufs[base + j, 0] += hxs[k]
                        bufs[base + j, 1] += hys[k]
                        bufs[base + j, 2] += hzs[k]
                    bufs[base + i, 0] += hx
                    bufs[base + i, 1] += hy
                    bufs[base + i, 2] += hz
                else:
                    for k in range(nk):
                        if rr[k] < best:
                            best = rr[k]
            rmin2[ch] = best
    return geom_gcs2


# ---- the memory floor of a pass over the stored geometry ------------------------------------

def stream():
    """Reads what a stored-geometry pass must read per entry (index, ux, uy, uz, 1/r) and
    nothing else, in the blocks of the backend: the memory floor of the sweep and force passes."""
    @_jit(STRICT)
    def stream(start, index, ux, uy, uz, ir, out):
        n = start.shape[0] - 1
        for ch in prange(N_CHUNKS):
            i0, i1 = _chunk_rows(n, ch)
            sink = np.empty(1024, ux.dtype)
            for q in range(U(start[i0]), U(start[i1])):
                sink[q & U(1023)] = ux[q] + uy[q] + uz[q] + ir[q] + index[q]
            out[ch] = sink[0]
    return stream
