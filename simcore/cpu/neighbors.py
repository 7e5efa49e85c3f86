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

from ..jit import cpu_func, cpu_kernel
from ..pairs import separation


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

    Returns (n_cells_per_dim (3,), cell_start (n_cells+1,), cell_particles (N,)).
    Within a cell, particles keep their index order.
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


@cpu_kernel
def _scan_rows(pos, nc, size, cell_start, cell_particles, r_list2, c, row_start, index, fill, half):
    """Count (fill=False) or write (fill=True) each particle's neighbours within r_list."""
    n = pos.shape[0]
    for i in prange(n):
        xs = np.empty(3, np.int64)
        ys = np.empty(3, np.int64)
        zs = np.empty(3, np.int64)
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


@cpu_kernel
def max_displacement2(pos, ref, c):
    """Largest squared displacement of ``pos`` from ``ref`` (minimum image) [a^2]."""
    n = pos.shape[0]
    d2 = np.zeros(n, pos.dtype)
    for i in prange(n):
        dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], ref[i, 0], ref[i, 1], ref[i, 2], c)
        d2[i] = dx * dx + dy * dy + dz * dz
    return d2.max()


class VerletList:
    """A Verlet list with skin, rebuilt when a particle moved more than skin/2.

    ``skin`` is shrunk to fit the box: the list radius R_c + skin may not
    exceed h/2 (minimum image), so at h = 2 R_c the skin is zero and the list
    is rebuilt at every evaluation in which anything moved.
    """

    def __init__(self, cutoff, h, skin=0.5, half=True):
        self.cutoff = float(cutoff)
        self.skin = max(0.0, min(float(skin), 0.5 * float(h) - self.cutoff))
        self.r_list = self.cutoff + self.skin
        self.ref = None
        self.start = None
        self.index = None
        self.builds = 0
        self.half = half

    def update(self, pos, c):
        """Rebuild if needed for positions ``pos`` (N, 3) [a]; returns True if rebuilt."""
        if self.ref is not None:
            lim = 0.5 * self.skin
            if float(max_displacement2(pos, self.ref, c)) <= lim * lim:
                return False
        self.start, self.index = build_verlet(pos, self.r_list, c, self.half)
        self.ref = pos.copy()
        self.builds += 1
        return True
