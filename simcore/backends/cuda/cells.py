"""Cell lists and the fixed-capacity neighbour list, built on the device.

Binning is a counting sort: each particle's cell (side >= r_list, periodic in
x and z, clamped in y, the same grid as the CPU backend) is counted with
atomics, the counts are scanned into cell starts, and particles are scattered
into their cell's slots. The order inside a cell depends on atomic timing;
it does not matter, because every neighbour row is then sorted by j. Sorted
rows make each per-particle sum run in ascending j, an order that does not
depend on the cell layout or on when the list was last rebuilt: a run is
bit-reproducible, also across a resume from a checkpoint.

The neighbour list is ``nbr`` (cap, N) int32, column-major so that the
threads of a warp read consecutive addresses at each step k of their rows,
and ``n_nbr`` (N,) int32. A build appends each row unsorted (one thread per
particle), then sorts it: one thread block per row, bitonic sort in shared
memory (rows up to SORT_MAX; longer rows, denser than any packing of hard
spheres, only occur in a blown-up state), or one thread per row by insertion
(rows longer than SORT_MAX, and the simulator). A row longer than ``cap`` only counts: the build reports the longest
row, and the host answers an overflow by reallocating with room to spare and
building the rows again.
"""

import math

import numpy as np
from numba import cuda, int32

from . import scan
from .device import BLOCK, SIMULATOR, SORT_MAX, SORT_THREADS, device, formulas, grid, kernel

separation = formulas.separation
INT32_MAX = np.iinfo(np.int32).max

ROW_SLACK = 1.15  # capacity over the mean row length of a uniform fluid
REALLOC_SLACK = 1.1  # capacity over the longest row seen at an overflow


@kernel
def fill(a, value):
    """a[:] = value for a 1-d device array."""
    i = cuda.grid(1)
    if i < a.shape[0]:
        a[i] = value


@device
def cell_of(v, size, n):
    """Cell of coordinate ``v`` [a] along one axis: floor(v / size) clamped to [0, n).

    Non-finite coordinates go to an edge cell (NaN to 0), so that a blown-up
    particle reaches the step's finiteness check instead of breaking the build.
    """
    if v >= size * n:
        return n - 1
    if v > 0:
        return min(int(v / size), n - 1)
    return 0


@kernel
def bin_count(pos, nc, size, cell, counts):
    """cell[i] = linear cell of particle i; counts[cell] += 1."""
    i = cuda.grid(1)
    if i < pos.shape[0]:
        cx = cell_of(pos[i, 0], size, nc)
        cy = cell_of(pos[i, 1], size, nc)
        cz = cell_of(pos[i, 2], size, nc)
        k = (cx * nc + cy) * nc + cz
        cell[i] = k
        cuda.atomic.add(counts, k, 1)


@kernel
def bin_fill(cell, cell_start, cursor, order):
    """Scatter particle indices into their cells' slots of ``order``."""
    i = cuda.grid(1)
    if i < cell.shape[0]:
        k = cell[i]
        order[cell_start[k] + cuda.atomic.add(cursor, k, 1)] = i


@device
def _skip_periodic(d, nc):
    """True when offset d (-1, 0, +1) repeats a cell already visited (boxes of < 3 cells)."""
    if nc == 1:
        return d != 0
    if nc == 2:
        return d == 1
    return False


@kernel
def build_rows(pos, nc, size, cell_start, order, r_list2, cg, nbr, n_nbr, row_max):
    """Row i of the list: every j != i with r_ij < r_list, ascending j.

    ``pos`` (N, 3) float64 [a]; ``cg`` the float64 Consts (box geometry);
    ``row_max`` (1,) receives the longest row (atomic max).
    """
    i = cuda.grid(1)
    if i >= pos.shape[0]:
        return
    cap = nbr.shape[0]
    xi = pos[i, 0]
    yi = pos[i, 1]
    zi = pos[i, 2]
    cx = cell_of(xi, size, nc)
    cy = cell_of(yi, size, nc)
    cz = cell_of(zi, size, nc)
    cnt = 0
    for a in range(3):
        if _skip_periodic(a - 1, nc):
            continue
        kx = (cx + a - 1 + nc) % nc
        for b in range(3):
            ky = cy + b - 1
            if ky < 0 or ky >= nc:
                continue
            for d in range(3):
                if _skip_periodic(d - 1, nc):
                    continue
                kz = (cz + d - 1 + nc) % nc
                cc = (kx * nc + ky) * nc + kz
                for q in range(cell_start[cc], cell_start[cc + 1]):
                    j = order[q]
                    if j == i:
                        continue
                    dx, dy, dz = separation(xi, yi, zi, pos[j, 0], pos[j, 1], pos[j, 2], cg)
                    if dx * dx + dy * dy + dz * dz < r_list2:
                        if cnt < cap:
                            nbr[cnt, i] = j
                        cnt += 1
    n_nbr[i] = cnt
    cuda.atomic.max(row_max, 0, cnt)


@kernel
def sort_rows(nbr, n_nbr, width):
    """Sort row ``blockIdx.x`` of the list ascending: bitonic sort in shared memory.

    ``width``: a power of two >= the longest row, <= SORT_MAX; the row is
    padded with INT32_MAX. Launch with one block of SORT_THREADS per row.
    """
    buf = cuda.shared.array(SORT_MAX, int32)
    i = cuda.blockIdx.x
    t = cuda.threadIdx.x
    nt = cuda.blockDim.x
    cnt = n_nbr[i]
    k = t
    while k < width:
        buf[k] = nbr[k, i] if k < cnt else INT32_MAX
        k += nt
    cuda.syncthreads()
    size = 2
    while size <= width:
        stride = size // 2
        while stride > 0:
            q = t
            while q < width // 2:
                lo = 2 * stride * (q // stride) + q % stride
                hi = lo + stride
                a = buf[lo]
                b = buf[hi]
                if (a > b) == ((lo & size) == 0):
                    buf[lo] = b
                    buf[hi] = a
                q += nt
            cuda.syncthreads()
            stride //= 2
        size *= 2
    k = t
    while k < cnt:
        nbr[k, i] = buf[k]
        k += nt


@kernel
def sort_rows_long(nbr, n_nbr):
    """Sort every row ascending by insertion, one thread per row."""
    i = cuda.grid(1)
    if i < n_nbr.shape[0]:
        for m in range(1, n_nbr[i]):
            j = nbr[m, i]
            k = m
            while k > 0 and nbr[k - 1, i] > j:
                nbr[k, i] = nbr[k - 1, i]
                k -= 1
            nbr[k, i] = j


def sort_list(nbr, n_nbr, longest, method=None):
    """Sort every row of the list (device arrays) whose longest row is ``longest``.

    ``method``: "bitonic" (one block per row, the default on a GPU) or
    "insertion" (one thread per row; the default under the simulator, where
    every block barrier costs milliseconds; always used for rows > SORT_MAX).
    Both give the same sorted rows.
    """
    if longest < 2:
        return
    width = 1 << (int(longest) - 1).bit_length()
    method = method or ("insertion" if SIMULATOR else "bitonic")
    if method == "bitonic" and width <= SORT_MAX:
        sort_rows[n_nbr.shape[0], SORT_THREADS](nbr, n_nbr, width)
    else:
        sort_rows_long[grid(n_nbr.shape[0]), BLOCK](nbr, n_nbr)


def _round_up(n, m=8):
    return int(m * math.ceil(n / m))


class DeviceNeighbourList:
    """A Verlet list with skin on the device, rebuilt when a particle moved > skin/2.

    ``n`` particles in a box of side ``h`` [a], cutoff R_c and skin [a] as on
    the CPU (the skin shrinks so that R_c + skin <= h/2). ``capacity`` is the
    initial row capacity (default: ROW_SLACK times the mean row of a uniform
    fluid). The rebuild decision is made by the step kernels, which flag any
    particle that left its skin; :meth:`build` makes a list for positions.
    """

    def __init__(self, n, cutoff, h, skin=0.5, capacity=None):
        self.n = int(n)
        self.cutoff = float(cutoff)
        self.skin = max(0.0, min(float(skin), 0.5 * float(h) - self.cutoff))
        self.r_list = self.cutoff + self.skin
        self.lim2 = (0.5 * self.skin) ** 2
        self.nc = max(1, int(h / self.r_list))
        self.size = h / self.nc
        ncell = self.nc**3
        if capacity is None:
            capacity = self.default_capacity(n, cutoff, h, skin)
        self.cap = max(1, int(capacity))
        self.cell = cuda.device_array(self.n, np.int32)
        self.order = cuda.device_array(self.n, np.int32)
        self.counts = cuda.device_array(ncell, np.int32)
        self.cursor = cuda.device_array(ncell, np.int32)
        self.cell_start = cuda.device_array(ncell + 1, np.int32)
        self.nbr = cuda.device_array((self.cap, self.n), np.int32)
        self.n_nbr = cuda.device_array(self.n, np.int32)
        self.ref = cuda.device_array((self.n, 3), np.float64)
        self.flag = cuda.device_array(1, np.int32)
        self.builds = 0
        self.reallocations = 0
        self.longest_row = 0

    def build(self, pos, cg):
        """Build the list for ``pos`` (N, 3) float64 device array [a]."""
        n, ncell = self.n, self.counts.shape[0]
        fill[grid(ncell), BLOCK](self.counts, 0)
        fill[grid(ncell), BLOCK](self.cursor, 0)
        bin_count[grid(n), BLOCK](pos, self.nc, self.size, self.cell, self.counts)
        scan.exclusive_scan(self.counts, self.cell_start, ncell)
        bin_fill[grid(n), BLOCK](self.cell, self.cell_start, self.cursor, self.order)
        r_list2 = self.r_list * self.r_list
        while True:
            fill[1, 1](self.flag, 0)
            build_rows[grid(n), BLOCK](
                pos, self.nc, self.size, self.cell_start, self.order, r_list2, cg,
                self.nbr, self.n_nbr, self.flag,
            )
            longest = int(self.flag.copy_to_host()[0])
            if longest <= self.cap:
                break
            self.cap = _round_up(REALLOC_SLACK * longest + 8)
            self.nbr = cuda.device_array((self.cap, n), np.int32)
            self.reallocations += 1
        self.longest_row = longest
        sort_list(self.nbr, self.n_nbr, longest)
        self.ref.copy_to_device(pos)
        self.builds += 1

    def host_rows(self):
        """The list as host CSR ``(start (N+1,) int64, index int32)``, for tests."""
        cnt = self.n_nbr.copy_to_host().astype(np.int64)
        nbr = self.nbr.copy_to_host()
        start = np.concatenate([[0], np.cumsum(cnt)])
        index = np.concatenate([nbr[: cnt[i], i] for i in range(self.n)]).astype(np.int32)
        return start, index

    @staticmethod
    def default_capacity(n, cutoff, h, skin=0.5):
        """Initial row capacity: ROW_SLACK times the mean row of a uniform fluid, + 16."""
        r_list = float(cutoff) + max(0.0, min(float(skin), 0.5 * float(h) - float(cutoff)))
        mean = min(n - 1, n * 4.0 / 3.0 * math.pi * r_list**3 / h**3)
        return _round_up(ROW_SLACK * mean + 16)

    def nbytes(self):
        """Device bytes held by the list."""
        arrs = (self.cell, self.order, self.counts, self.cursor, self.cell_start, self.nbr, self.n_nbr, self.ref)
        return int(sum(a.size * a.dtype.itemsize for a in arrs))
