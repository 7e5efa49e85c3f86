"""The phases of one row of the half list that every fused CPU loop shares.

A fused loop (:mod:`simcore.backends.cpu.kernels`) handles row i of the CSR half
list, entries ``s0 .. s0 + nk`` (j = ``index[s0 + k]``, j > i), in the
gather-compute-sum pattern that LLVM vectorises without reassociation:

1. :func:`gather3`: the j values into contiguous scratch, a scalar loop;
2. the element-wise loop of the loop's own formula (vectorised, in the
   kernel itself), with :func:`contact_exps` for the entries that need the
   contact exponential (a libm call, scalar);
3. :func:`sum_scatter3`: the row's sums in list order into the block buffer
   at i, and each entry's own term into the buffer at j.

:func:`block_sum` then adds a particle's entries of the blocks' buffers.

Each helper is inlined into its caller's numba IR (``cpu_inline``), so a loop
compiles to the same machine code, and the same bits, as when the phases
were written out in every loop. Scratch arrays come from :func:`scratch3`.
Indices are ``uint64`` (:data:`U`): no negative-index wraparound, so that
LLVM vectorises the element-wise loops.
"""

import numpy as np

from ...jit import cpu_inline
from ...model.pairs import contact_exp, dipole_field, far_pair, pair_force_e, separation, unit_separation
from .vmath import cast_like

N_CHUNKS = 16  # fixed blocks of rows, independent of the thread count
U = np.uint64


@cpu_inline
def chunk_rows(n, ch):
    """Rows i0 .. i1 - 1 of block ``ch`` of ``n`` rows."""
    return (n * ch) // N_CHUNKS, (n * (ch + 1)) // N_CHUNKS


@cpu_inline
def longest_row(start, i0, i1):
    """The most entries in one of rows i0..i1-1 (the size of a block's scratch)."""
    w = 0
    for i in range(i0, i1):
        w = max(w, start[i + 1] - start[i])
    return w


@cpu_inline
def open_block(start, n, ch, win, bufs, zero, c):
    """(i0, i1, base, w) of block ``ch``: its rows, the offset of its rows in ``bufs`` (base + i
    is particle i's row) and its longest row; its rows of ``bufs`` are zeroed when ``zero``."""
    lo, hi, off = win
    i0, i1 = chunk_rows(n, ch)
    if zero:
        bufs[off[ch]:off[ch + 1], :] = c.zero
    return i0, i1, U(off[ch] - lo[ch]), longest_row(start, i0, i1)


@cpu_inline
def row_span(start, ii):
    """(i, s0, nk) of row ``ii`` of the CSR list: the particle, its first entry, its entry count (uint64)."""
    i = U(ii)
    s0 = U(start[i])
    return i, s0, U(start[i + U(1)]) - s0


@cpu_inline
def scratch3(w, dtype):
    """Three scratch rows of length ``w`` (x, y, z components), uninitialised."""
    return np.empty(w, dtype), np.empty(w, dtype), np.empty(w, dtype)


@cpu_inline
def gather3(src, index, s0, nk, bx, by, bz):
    """``(bx[k], by[k], bz[k]) = src[index[s0 + k]]`` for k < nk: row entries' j values (src (N, 3))."""
    for k in range(nk):
        j = U(index[s0 + k])
        bx[k] = src[j, 0]
        by[k] = src[j, 1]
        bz[k] = src[j, 2]


@cpu_inline
def contact_exps(ir, q0, nk, rep_inv_r, ex, near, c):
    """``ex[k]`` = the contact exponential of entry k (:func:`simcore.model.pairs.contact_exp`) where
    1/r = ``ir[q0 + k]`` > ``rep_inv_r``, 0 elsewhere [1/a].

    The entries that need it are first listed in ``near`` (no branch per entry),
    then the exponential, a libm call, runs over those alone.
    """
    ne = U(0)
    for k in range(nk):
        ex[k] = c.zero
        near[ne] = k
        ne += U(1) if ir[q0 + k] > rep_inv_r else U(0)
    for t in range(ne):
        k = near[t]
        ex[k] = contact_exp(ir[q0 + k], rep_inv_r, c)


@cpu_inline
def far_only(ir, s0, nk, ir_split, mir, c):
    """``mir[k]`` = 1/r of entry k if the pair is far in the multirate split
    (:func:`simcore.model.pairs.far_pair`), else 0 (a near pair then adds exact zeros)."""
    for k in range(nk):
        inv_r = ir[s0 + k]
        mir[k] = inv_r if far_pair(inv_r, ir_split) else c.zero


@cpu_inline
def separations(xi, yi, zi, px, py, pz, nk, c64, c, dxs, dys, dzs):
    """``d[k]`` = r_i - r_j of entry k (periodic in x and z), in float64 and rounded once to
    the run's precision [a]; (px, py, pz) the gathered r_j, float64."""
    for k in range(nk):
        sx, sy, sz = separation(xi, yi, zi, px[k], py[k], pz[k], c64)
        dxs[k] = cast_like(sx, c.one)
        dys[k] = cast_like(sy, c.one)
        dzs[k] = cast_like(sz, c.one)


@cpu_inline
def unit_rows(dxs, dys, dzs, nk, c, ux, uy, uz, ir, q0, rr):
    """The stored geometry of entries k < nk at ``q0 + k``: u = r_hat_ij and 1/r (zeros beyond
    R_c, :func:`simcore.model.pairs.unit_separation`); r^2 [a^2] into ``rr[k]``."""
    for k in range(nk):
        q = q0 + k
        ax, ay, az, inv_r, r2 = unit_separation(dxs[k], dys[k], dzs[k], c)
        ux[q] = ax
        uy[q] = ay
        uz[q] = az
        ir[q] = inv_r
        rr[k] = r2


@cpu_inline
def both_fields(mix, miy, miz, bx, by, bz, ux, uy, uz, qu, ir, qr, nk, c, hxs, hys, hzs, gxs, gys, gzs):
    """Per entry, the field at i from m_j = (bx, by, bz)[k] into ``h``, and at j from m_i into ``g``
    (:func:`simcore.model.pairs.dipole_field`; the tensor is even in u), element-wise.

    u at ``qu + k``, 1/r at ``ir[qr + k]``.
    """
    for k in range(nk):
        q = qu + k
        ax = ux[q]
        ay = uy[q]
        az = uz[q]
        inv_r = ir[qr + k]
        fx, fy, fz = dipole_field(bx[k], by[k], bz[k], ax, ay, az, inv_r, c)
        hxs[k] = fx
        hys[k] = fy
        hzs[k] = fz
        fx, fy, fz = dipole_field(mix, miy, miz, ax, ay, az, inv_r, c)
        gxs[k] = fx
        gys[k] = fy
        gzs[k] = fz


@cpu_inline
def row_forces(mix, miy, miz, bx, by, bz, ux, uy, uz, qu, ir, qr, ex, nk, c, ox, oy, oz):
    """Per entry, the pair force on i from j (:func:`simcore.model.pairs.pair_force_e`) [F_u], element-wise;
    exact zeros beyond R_c. u at ``qu + k``, 1/r at ``ir[qr + k]``, the contact exponential ``ex[k]``."""
    for k in range(nk):
        q = qu + k
        gx, gy, gz = pair_force_e(mix, miy, miz, bx[k], by[k], bz[k], ux[q], uy[q], uz[q], ir[qr + k], ex[k], c)
        ox[k] = gx
        oy[k] = gy
        oz[k] = gz


@cpu_inline
def sum_scatter3(index, s0, nk, base, i, sx, sy, sz, tx, ty, tz, sign, bufs, c):
    """Row i's sums and scatters, in list order, into a block buffer ``bufs`` (rows offset by ``base``).

    ``bufs[base + i] += sum_k s[k]``; ``bufs[base + j_k] += sign * t[k]``.
    ``sign`` is +1 for a field (the dipole tensor is even in u) and -1 for a
    force (Newton's third law); ``a + (-1) * b`` is ``a - b`` exactly.
    """
    hx = c.zero
    hy = c.zero
    hz = c.zero
    for k in range(nk):
        j = base + U(index[s0 + k])
        hx += sx[k]
        hy += sy[k]
        hz += sz[k]
        bufs[j, 0] += sign * tx[k]
        bufs[j, 1] += sign * ty[k]
        bufs[j, 2] += sign * tz[k]
    bufs[base + i, 0] += hx
    bufs[base + i, 1] += hy
    bufs[base + i, 2] += hz


@cpu_inline
def block_sum(bufs, win, i, extra):
    """extra_i + the block buffers' entries at particle i, in block order: (x, y, z).

    ``win`` = (lo, hi, off): block ch holds particles lo[ch] .. hi[ch] - 1 in
    rows off[ch] .. of ``bufs``; the fixed block order makes the sum the same
    bits whatever the number of threads.
    """
    lo, hi, off = win
    sx = extra[i, 0]
    sy = extra[i, 1]
    sz = extra[i, 2]
    for ch in range(lo.shape[0]):
        if lo[ch] <= i < hi[ch]:
            q = off[ch] - lo[ch] + i
            sx += bufs[q, 0]
            sy += bufs[q, 1]
            sz += bufs[q, 2]
    return sx, sy, sz


@cpu_inline
def row_min(rr, nk, best):
    """min(best, rr[0..nk)): the closest pair's r^2 so far [a^2] (a NaN entry is passed over)."""
    for k in range(nk):
        best = rr[k] if rr[k] < best else best
    return best
