"""Chains (connected components of the contact graph) on the device.

Lock-free union-find over the contact pairs, one thread per pair: two roots
are joined by hooking the larger index under the smaller with an atomic
compare-and-swap, so every component's root is its smallest particle index
(the labels of :func:`simcore.measure.metrics.chain_labels`) whatever order the
pairs are processed in. Finding a root halves the path as it goes; that is
safe concurrently because a non-root's parent only ever moves to another of
its ancestors. Then each particle adds itself to its root's size and marks
whether the root's chain touches the top or the bottom plate, and one
reduction gives what :func:`simcore.measure.metrics.chain_statistics` gives:
(chains of >= 2 particles, particles in them, chains touching both plates),
plus the numbers of pinned particles.
"""

from numba import cuda, float64

from .device import BLOCK, device, kernel
from .kernels import block_add2

# slots of the float64 result array
N_CHAINS, MEMBERS, SPANNING, PINNED_TOP, PINNED_BOTTOM = 0, 1, 2, 3, 4
RESULT_SIZE = 6  # block_add2 writes pairs of slots


@device
def find(parent, i):
    """Root of i, halving the path on the way."""
    while True:
        p = parent[i]
        if p == i:
            return i
        parent[i] = parent[p]
        i = p


@kernel
def init_parent(parent, size, top, bottom):
    i = cuda.grid(1)
    if i < parent.shape[0]:
        parent[i] = i
        size[i] = 0
        top[i] = 0
        bottom[i] = 0


@kernel
def union_pairs(pairs, n_pairs, parent):
    """Join the components of each contact pair (i, j) of ``pairs[:n_pairs]``."""
    q = cuda.grid(1)
    if q < n_pairs:
        a = find(parent, pairs[q, 0])
        b = find(parent, pairs[q, 1])
        while a != b:
            hi = max(a, b)
            lo = min(a, b)
            if cuda.atomic.cas(parent, hi, hi, lo) == hi:
                break
            a = find(parent, hi)  # hi was hooked meanwhile: retry from its new root
            b = find(parent, lo)


@kernel
def count_roots(parent, pinned, size, top, bottom, out):
    """size[root] += 1 per particle; top/bottom[root] = 1 for pinned members; pinned counts."""
    i = cuda.grid(1)
    t = 0.0
    b = 0.0
    if i < parent.shape[0]:
        r = find(parent, i)
        cuda.atomic.add(size, r, 1)
        if pinned[i] > 0:
            top[r] = 1
            t = 1.0
        elif pinned[i] < 0:
            bottom[r] = 1
            b = 1.0
    block_add2(t, b, out, PINNED_TOP)


@kernel
def chain_sums(size, top, bottom, out):
    """out[N_CHAINS], out[MEMBERS], out[SPANNING] += over roots of components with >= 2 particles."""
    i = cuda.grid(1)
    chain = 0.0
    members = 0.0
    spans = 0.0
    if i < size.shape[0] and size[i] >= 2:
        chain = 1.0
        members = float64(size[i])
        if top[i] != 0 and bottom[i] != 0:
            spans = 1.0
    block_add2(chain, members, out, N_CHAINS)
    block_add2(spans, 0.0, out, SPANNING)


def statistics(pairs, total, pinned, parent, size, top, bottom, out):
    """(n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom) of contact pairs
    ``pairs[:total]`` (device (>= total, 2) int32) and ``pinned`` (N,) int8.

    Work arrays (N,): ``parent``, ``size`` int32, ``top``, ``bottom`` int8;
    ``out`` float64 (RESULT_SIZE,). Afterwards ``parent`` leads every particle
    to the smallest index of its component.
    """
    from .cells import fill
    from .device import grid

    n = parent.shape[0]
    init_parent[grid(n), BLOCK](parent, size, top, bottom)
    fill[1, RESULT_SIZE](out, 0.0)
    if total:
        union_pairs[grid(total), BLOCK](pairs, total, parent)
    count_roots[grid(n), BLOCK](parent, pinned, size, top, bottom, out)
    chain_sums[grid(n), BLOCK](size, top, bottom, out)
    r = out.copy_to_host()
    return (int(r[N_CHAINS]), int(r[MEMBERS]), int(r[SPANNING]), int(r[PINNED_TOP]), int(r[PINNED_BOTTOM]))
