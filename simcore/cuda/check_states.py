"""States for the GPU check: random with pinned wall layers, chains along y, a jittered lattice.

All positions are (N, 3) float64 in units of the radius a, with y in
[a, h - a] (:mod:`simcore.units`); ``pinned`` (N,) int8 is -1 on the bottom
wall (y = 1), +1 on the top wall (y = h - 1), 0 elsewhere. Every state is
drawn from ``numpy.random.default_rng(seed)`` and has no overlap (r_ij >= 2a,
up to the 0.1 % tolerance of :func:`simcore.initial.remove_overlaps`).
"""

import math

import numpy as np

from ..initial import remove_overlaps
from ..units import make_consts

WALL_LAYER = 0.1  # [a]: particles this close to a wall are put on it and pinned
CHAIN_SPACING = 2.1  # [a]: centre distance along a chain, inside the contact distance 2.2 a
CHAIN_FRACTION = 0.5  # of the particles placed in chains


def _pin_walls(pos, h):
    """pinned (N,) int8 of the particles exactly on a wall (y = 1 or y = h - 1)."""
    pinned = np.zeros(pos.shape[0], np.int8)
    pinned[pos[:, 1] <= 1.0] = -1
    pinned[pos[:, 1] >= h - 1.0] = 1
    return pinned


def _uniform(rng, n, h):
    return np.column_stack([rng.uniform(0.0, h, n), rng.uniform(1.0, h - 1.0, n), rng.uniform(0.0, h, n)])


def random_pinned(p, seed=0):
    """A uniform random state whose wall layers (within 0.1 a of a wall) sit on the walls, pinned.

    As the first corrector step of a run would pin them, so that the plate
    forces of the very first evaluation are not empty. Returns (pos, pinned).
    """
    h = p.h / p.a
    pos = _uniform(np.random.default_rng(seed), p.N, h)
    pos[pos[:, 1] < 1.0 + WALL_LAYER, 1] = 1.0
    pos[pos[:, 1] > h - 1.0 - WALL_LAYER, 1] = h - 1.0
    pos = remove_overlaps(pos, make_consts(p, np.float64))
    return pos, _pin_walls(pos, h)


def _chain_columns(h):
    """y of the particles of one chain column, and whether the columns span the gap.

    Spanning: wall to wall, spacing (h - 2) / k within (2.01, 2.19) a. When no
    such k exists (small boxes), columns of spacing 2.1 a hang from one wall.
    """
    k = max(1, round((h - 2.0) / CHAIN_SPACING))
    s = (h - 2.0) / k
    if 2.01 <= s <= 2.19:
        return 1.0 + s * np.arange(k + 1), True
    m = int((h - 2.0) // CHAIN_SPACING) + 1
    return 1.0 + CHAIN_SPACING * np.arange(m), False


def chained(p, seed=0, fraction=CHAIN_FRACTION):
    """Half the particles in chains along the field (y), the rest random; returns (pos, pinned).

    Chains are columns on a square grid in x-z, particles 2.01..2.19 a apart
    (in contact: contact distance 2.2 a), wall to wall where the gap allows
    (else hanging alternately from the bottom and the top wall), x and z
    jittered by up to 0.05 a. The other particles are uniform; overlaps are
    then removed, which may push a few chain particles apart. Chain ends on a
    wall are pinned.
    """
    h = p.h / p.a
    rng = np.random.default_rng(seed)
    ys, spanning = _chain_columns(h)
    m = ys.size
    per_side = int(h // 2.3)  # columns at least 2.3 a apart
    n_col = min(int(fraction * p.N) // m, per_side**2)
    if n_col < 1:
        raise ValueError(f"N = {p.N}: no room for a chain of {m} particles")
    q = math.ceil(math.sqrt(n_col))
    d = h / q
    cols = np.array([(i, j) for i in range(q) for j in range(q)][:n_col], np.float64)
    chain = []
    for k, (i, j) in enumerate(cols):
        y = ys if spanning or k % 2 == 0 else (h - 1.0) - (ys - 1.0)
        x = (i + 0.5) * d + rng.uniform(-0.05, 0.05, m)
        z = (j + 0.5) * d + rng.uniform(-0.05, 0.05, m)
        chain.append(np.column_stack([x, y, z]))
    chain = np.concatenate(chain)
    pos = np.concatenate([chain, _uniform(rng, p.N - chain.shape[0], h)])
    pos = remove_overlaps(pos, make_consts(p, np.float64))
    return pos, _pin_walls(pos, h)


def lattice(p, seed=0):
    """A jittered simple-cubic state, N of the q^3 sites (q = ceil(N^(1/3))) drawn at random.

    For the timings at sizes where the push-off of the random state would
    take minutes: the same density, hence the same neighbour rows, in O(N).
    Site spacing >= (h - 2)/q (2.55 a at phi = 0.25), jitter +-j per
    coordinate with j = min(0.25, (spacing - 2)/2): no overlap. Nothing pinned.
    """
    h = p.h / p.a
    n = p.N
    q = math.ceil(n ** (1.0 / 3.0) - 1e-9)
    while q**3 < n:
        q += 1
    rng = np.random.default_rng(seed)
    site = rng.choice(q**3, size=n, replace=False)
    i, rest = np.divmod(site, q * q)
    j, k = np.divmod(rest, q)
    dx, dy = h / q, (h - 2.0) / q
    jit = max(0.0, min(0.25, 0.5 * (min(dx, dy) - 2.0) - 1e-3))
    pos = np.column_stack([(i + 0.5) * dx, 1.0 + (j + 0.5) * dy, (k + 0.5) * dx]).astype(np.float64)
    pos += rng.uniform(-jit, jit, (n, 3))
    pos[:, 0] %= h
    pos[:, 2] %= h
    return pos, np.zeros(n, np.int8)
