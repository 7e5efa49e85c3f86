"""The random initial state and its overlap removal.

Draw order (fixed, so a seed always gives the same state): with
``rng = numpy.random.default_rng(seed)``, x = rng.uniform(0, h, N), then
y = rng.uniform(a, h - a, N), then z = rng.uniform(0, h, N).

Overlaps (r_ij < 2a) are then removed by a linear-spring push-off: in each
sweep every overlapping pair pushes each of its particles apart by half the
overlap along r_hat_ij (displacements of all pairs summed, then applied at
once, y clamped to [a, h - a]), until the largest overlap is below 0.1 % of
2a. Nothing is pinned at t = 0.

Each particle's displacement sums its pairs in ascending order of the other
particle's index. The push-off works on the particles in cell order (so
that a particle's neighbours are near in memory; the drawn order is random
in space) with each row still in ascending original index, so the result is
the same, bit for bit, as in the drawn order.
"""

import numpy as np
from numba import prange

from ..backends.cpu.neighbors import bin_particles, build_verlet, max_displacement2
from ..jit import cpu_kernel
from .pairs import separation, wrap

MAX_SWEEPS = 100_000
TOLERANCE = 1e-3  # of the contact distance 2a


@cpu_kernel
def _sort_rows(start, index, ident):
    """Sort each row of a CSR list by ``ident`` of its entries (insertion sort: rows are short)."""
    for i in prange(start.shape[0] - 1):
        for q in range(start[i] + 1, start[i + 1]):
            j = index[q]
            k = q
            while k > start[i] and ident[index[k - 1]] > ident[j]:
                index[k] = index[k - 1]
                k -= 1
            index[k] = j


@cpu_kernel
def _push_off(pos, start, index, ident, c, out):
    """One push-off sweep; returns the largest overlap 2 - r before it [a].

    ``ident`` (N,): each particle's index in the drawn order (coincident pairs
    separate by it)."""
    n = pos.shape[0]
    worst = np.zeros(n)
    for i in prange(n):
        sx = 0.0
        sy = 0.0
        sz = 0.0
        w = 0.0
        for k in range(start[i], start[i + 1]):
            j = index[k]
            dx, dy, dz = separation(pos[i, 0], pos[i, 1], pos[i, 2], pos[j, 0], pos[j, 1], pos[j, 2], c)
            r = np.sqrt(dx * dx + dy * dy + dz * dz)
            ov = 2.0 - r
            if ov > 0.0:
                if r > 0.0:
                    s = 0.5 * ov / r
                    sx += s * dx
                    sy += s * dy
                    sz += s * dz
                else:  # coincident: separate along y, by index order
                    sy += 0.5 * ov if ident[i] > ident[j] else -0.5 * ov
                if ov > w:
                    w = ov
        out[i, 0] = wrap(pos[i, 0] + sx, c)
        out[i, 1] = min(max(pos[i, 1] + sy, c.ymin), c.ymax)
        out[i, 2] = wrap(pos[i, 2] + sz, c)
        worst[i] = w
    return worst.max()


def remove_overlaps(pos, c):
    """Push overlapping spheres apart until every overlap is < 0.1 % of 2a.

    ``pos`` (N, 3) float64 [a] is not modified; returns the new positions.
    Raises RuntimeError when the push-off does not converge (phi too high).
    """
    # list radius 3a, valid while nobody moved 0.5a: any list that holds every
    # pair within 2a gives the same sums in the same order (rows sorted by
    # drawn index), so the radius changes only the cost: at N = 10^6, 3a took
    # 0.7x the time of 2.5a (fewer rebuilds outweigh the longer rows)
    r_list, ref = 3.0, None
    drawn = np.array(pos, dtype=np.float64)
    order = bin_particles(drawn, float(c.h), r_list)[3]  # cell order, kept for the whole push-off
    pos = np.ascontiguousarray(drawn[order])
    out = np.empty_like(pos)
    tol = TOLERANCE * 2.0
    for sweep in range(MAX_SWEEPS):
        if ref is None or max_displacement2(pos, ref, c) > (0.5 * (r_list - 2.0))**2:
            start, index = build_verlet(pos, r_list, c)
            _sort_rows(start, index, order)  # each row in ascending drawn index
            ref = pos.copy()
        worst = _push_off(pos, start, index, order, c, out)
        if worst < tol:
            drawn[order] = pos
            return drawn
        pos, out = out, pos
    raise RuntimeError(f"overlap removal did not converge in {MAX_SWEEPS} sweeps")


def random_state(p, c):
    """Random positions (N, 3) float64 [a] of run ``p`` without overlaps (see module doc)."""
    rng = np.random.default_rng(p.seed)
    h = p.h / p.a
    x = rng.uniform(0.0, h, p.N)
    y = rng.uniform(1.0, h - 1.0, p.N)
    z = rng.uniform(0.0, h, p.N)
    pos = np.stack([x, y, z], axis=1)
    pos[:, 0] = np.where(pos[:, 0] >= h, 0.0, pos[:, 0])
    pos[:, 2] = np.where(pos[:, 2] >= h, 0.0, pos[:, 2])
    return remove_overlaps(pos, c)
