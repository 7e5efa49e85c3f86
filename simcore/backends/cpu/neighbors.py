"""Cell lists and Verlet neighbour lists on the CPU.

A Verlet list holds, for every particle i, every j closer than the list
radius ``r_list = R_c + skin`` (minimum image in x, z). It is stored as CSR:
``start`` (N+1,) int64 and ``index`` (n_entries,) int32, each row sorted by j.
The run uses the half list (only j > i: each pair once, for Newton's third
law); ``half=False`` gives the full list (both directions). Sorted rows make
every sum independent of when the list was rebuilt and of the cell layout,
so runs are bit-reproducible across thread counts and across a resume.

Build cost is O(N): particles are binned into cells of side >= r_list
(periodic in x, z, clamped in y), and only the 27 (fewer in small boxes)
surrounding cells are searched.
"""

import numpy as np
from numba import prange

from ...jit import cpu_func, cpu_kernel
from ...model.pairs import separation


@cpu_func
def _cell_of(v, size, n):
    k = int(v / size)
    if k < 0:
        return 0
    if k >= n:
        return n - 1
    return k


@cpu_func
def _periodic_neighbours(cx, n, out):
    """Distinct cells among cx-1, cx, cx+1 (periodic, n cells); returns the count."""
    cnt = 0
    for d in (-1, 0, 1):
        k = (cx + d) % n
        dup = False
        for q in range(cnt):
            if out[q] == k:
                dup = True
        if not dup:
            out[cnt] = k
            cnt += 1
    return cnt


@cpu_func
def _clamped_neighbours(cy, n, out):
    cnt = 0
    for d in (-1, 0, 1):
        k = cy + d
        if 0 <= k < n:
            out[cnt] = k
            cnt += 1
    return cnt


@cpu_func
def bin_particles(pos, h, r_list):
    """Counting sort of particles into cells of side >= r_list.

    Returns (cells per side, cell side, cell_start (n_cells+1,), order (N,)):
    ``order`` lists the particles cell by cell, keeping index order within a cell.
    """
    n = pos.shape[0]
    nc = max(1, int(h / r_list))
    size = h / nc
    ncell = nc * nc * nc
    cell = np.empty(n, np.int64)
    counts = np.zeros(ncell + 1, np.int64)
    for i in range(n):
        cx = _cell_of(pos[i, 0], size, nc)
        cy = _cell_of(pos[i, 1], size, nc)
        cz = _cell_of(pos[i, 2], size, nc)
        cell[i] = (cx * nc + cy) * nc + cz
        counts[cell[i] + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return nc, size, start, order


SCAN_BLOCKS = 64  # the scans' parallel blocks: scratch allocated once per block, not per particle


@cpu_kernel
def _scan_rows(pos, nc, size, cell_start, cell_particles, r_list2, c, row_start, index, fill, half):
    """Count (fill=False) or write (fill=True) each particle's neighbours within r_list."""
    n = pos.shape[0]
    for blk in prange(SCAN_BLOCKS):
        xs = np.empty(3, np.int64)
        ys = np.empty(3, np.int64)
        zs = np.empty(3, np.int64)
        for i in range((n * blk) // SCAN_BLOCKS, (n * (blk + 1)) // SCAN_BLOCKS):
            cx = _cell_of(pos[i, 0], size, nc)
            cy = _cell_of(pos[i, 1], size, nc)
            cz = _cell_of(pos[i, 2], size, nc)
            nx = _periodic_neighbours(cx, nc, xs)
            ny = _clamped_neighbours(cy, nc, ys)
            nz = _periodic_neighbours(cz, nc, zs)
            k = row_start[i] if fill else 0
            for a in range(nx):
                for b in range(ny):
                    for d in range(nz):
                        cc = (xs[a] * nc + ys[b]) * nc + zs[d]
                        for q in range(cell_start[cc], cell_start[cc + 1]):
                            j = cell_particles[q]
                            if j == i or (half and j < i):
                                continue
                            dx, dy, dz = separation(
                                pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c
                            )
                            if dx * dx + dy * dy + dz * dz < r_list2:
                                if fill:
                                    index[k] = j
                                k += 1
            if fill:
                index[row_start[i]:k].sort()
            else:
                row_start[i + 1] = k


def build_verlet(pos, r_list, c, half=False):
    """Verlet list of ``pos`` (N, 3) [a] within ``r_list`` [a] (only j > i if ``half``).

    Returns ``(start (N+1,) int64, index (start[-1],) int32)``; row i is
    ``index[start[i]:start[i+1]]``, sorted ascending.
    """
    n = pos.shape[0]
    h = float(c.h)
    nc, size, cell_start, cell_particles = bin_particles(pos, h, r_list)
    r_list2 = pos.dtype.type(r_list * r_list)
    row_start = np.zeros(n + 1, np.int64)
    dummy = np.empty(0, np.int32)
    _scan_rows(pos, nc, size, cell_start, cell_particles, r_list2, c, row_start, dummy, False, half)
    row_start = np.cumsum(row_start)
    index = np.empty(row_start[-1], np.int32)
    _scan_rows(pos, nc, size, cell_start, cell_particles, r_list2, c, row_start, index, True, half)
    return row_start, index


@cpu_func
def count_within(pos, start, index, c):
    """Listed pairs (i < j) closer than R_c at ``pos`` [a] (minimum image in x and z)."""
    count = 0
    for i in range(pos.shape[0]):
        for q in range(start[i], start[i + 1]):
            j = index[q]
            dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c)
            if dx * dx + dy * dy + dz * dz < c.rc2:
                count += 1
    return count


@cpu_kernel
def max_displacement2(pos, ref, c):
    """Largest squared displacement of ``pos`` from ``ref`` (minimum image) [a^2]."""
    n = pos.shape[0]
    d2 = np.zeros(n, pos.dtype)
    for i in prange(n):
        dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], ref[i, 0], ref[i, 1], ref[i, 2], c)
        d2[i] = dx * dx + dy * dy + dz * dz
    return d2.max()


@cpu_func
def _forward_cells(cx, cy, cz, nc, out):
    """Distinct neighbour cells with an index >= the own cell's, ascending; returns the count."""
    xs = np.empty(3, np.int64)
    ys = np.empty(3, np.int64)
    zs = np.empty(3, np.int64)
    nx = _periodic_neighbours(cx, nc, xs)
    ny = _clamped_neighbours(cy, nc, ys)
    nz = _periodic_neighbours(cz, nc, zs)
    own = (cx * nc + cy) * nc + cz
    cnt = 0
    for a in range(nx):
        for b in range(ny):
            for d in range(nz):
                cc = (xs[a] * nc + ys[b]) * nc + zs[d]
                if cc >= own:
                    k = cnt  # insertion sort: at most 27 cells
                    while k > 0 and out[k - 1] > cc:
                        out[k] = out[k - 1]
                        k -= 1
                    out[k] = cc
                    cnt += 1
    return cnt


@cpu_kernel
def _scan_sorted(pos, nc, size, cell_start, r_list2, c, row_start, index, fill):
    """Half-list rows of cell-ordered particles: j > i, ascending without sorting."""
    n = pos.shape[0]
    for blk in prange(SCAN_BLOCKS):
        cells = np.empty(27, np.int64)
        last = -1
        ncl = 0
        for i in range((n * blk) // SCAN_BLOCKS, (n * (blk + 1)) // SCAN_BLOCKS):
            cx = _cell_of(pos[i, 0], size, nc)
            cy = _cell_of(pos[i, 1], size, nc)
            cz = _cell_of(pos[i, 2], size, nc)
            own = (cx * nc + cy) * nc + cz
            if own != last:  # particles come cell by cell: the same cells as the one before
                ncl = _forward_cells(cx, cy, cz, nc, cells)
                last = own
            k = row_start[i] if fill else 0
            for a in range(ncl):
                cc = cells[a]
                for j in range(max(cell_start[cc], i + 1), cell_start[cc + 1]):
                    dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c)
                    if dx * dx + dy * dy + dz * dz < r_list2:
                        if fill:
                            index[k] = j
                        k += 1
            if not fill:
                row_start[i + 1] = k


def build_sorted(pos, r_list, c):
    """Cell-order the particles, then build the half list (j > i) of the ordered set.

    Returns ``(order (N,), start, index)``: ``pos[order]`` is the new order,
    and the list refers to it. Neighbours are then near in memory, and rows
    come out ascending without a sort.
    """
    n = pos.shape[0]
    nc, size, cell_start, order = bin_particles(pos, float(c.h), r_list)
    ps = np.ascontiguousarray(pos[order])
    r_list2 = pos.dtype.type(r_list * r_list)
    row_start = np.zeros(n + 1, np.int64)
    _scan_sorted(ps, nc, size, cell_start, r_list2, c, row_start, np.empty(0, np.int32), False)
    row_start = np.cumsum(row_start)
    index = np.empty(row_start[-1], np.int32)
    _scan_sorted(ps, nc, size, cell_start, r_list2, c, row_start, index, True)
    return order, row_start, index


@cpu_func
def scatter_windows(start, index, n, n_chunks):
    """Per block of rows, the particle range its scatters touch.

    Block k holds rows [n k / K, n (k+1) / K) and writes to particles in
    [lo_k, hi_k) (its rows and their j > i). Returns (lo, hi, offset): block
    k's buffer slice is ``offset[k]:offset[k+1]``, particle j at
    ``offset[k] + j - lo[k]``.
    """
    lo = np.empty(n_chunks, np.int64)
    hi = np.empty(n_chunks, np.int64)
    off = np.zeros(n_chunks + 1, np.int64)
    for k in range(n_chunks):
        i0 = (n * k) // n_chunks
        i1 = (n * (k + 1)) // n_chunks
        top = i1
        for q in range(start[i0], start[i1]):
            if index[q] + 1 > top:
                top = index[q] + 1
        lo[k] = i0
        hi[k] = top
        off[k + 1] = off[k] + (top - i0)
    return lo, hi, off


class VerletList:
    """A half Verlet list with skin, rebuilt when a particle moved more than skin/2.

    ``skin`` is shrunk to fit the box: the list radius R_c + skin may not
    exceed h/2 (minimum image), so at h = 2 R_c the skin is zero and the list
    is rebuilt at every evaluation in which anything moved.

    :meth:`update` may reorder the particles (cell order, for memory
    locality) when ``allow_sort``; it then returns the permutation, which
    the caller applies to every per-particle array.
    """

    def __init__(self, cutoff, h, skin=0.5, n_chunks=16):
        self.cutoff = float(cutoff)
        self.skin = max(0.0, min(float(skin), 0.5 * float(h) - self.cutoff))
        self.r_list = self.cutoff + self.skin
        self.n_chunks = n_chunks
        self.ref = None
        self.start = None
        self.index = None
        self.builds = 0

    def needs_rebuild(self, pos, c):
        if self.ref is None:
            return True
        lim = 0.5 * self.skin
        return float(max_displacement2(pos, self.ref, c)) > lim * lim

    def update(self, pos, c, allow_sort=True):
        """Rebuild if needed at ``pos`` (N, 3) [a].

        Returns None (no rebuild), True (rebuilt, order kept) or the
        permutation ``order`` (rebuilt in the new order ``pos[order]``).
        """
        if not self.needs_rebuild(pos, c):
            return None
        if not allow_sort:
            self.rebuild_in_place(pos, c)
            return True
        order, self.start, self.index = build_sorted(pos, self.r_list, c)
        self.ref = np.ascontiguousarray(pos[order])
        self._windows(pos.shape[0])
        self.builds += 1
        return order

    def rebuild_in_place(self, pos, c):
        """Rebuild at ``pos`` keeping the particle order (rows sorted ascending)."""
        self.start, self.index = build_verlet(pos, self.r_list, c, half=True)
        self.ref = pos.copy()
        self._windows(pos.shape[0])
        self.builds += 1

    def _windows(self, n):
        self.lo, self.hi, self.offset = scatter_windows(self.start, self.index, n, self.n_chunks)
