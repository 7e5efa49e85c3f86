"""Contact pairs and chains of one snapshot (networkx on a single frame).

Per-sample chain metrics stay in simcore's compiled union-find; this module
labels the chains of one final frame for Fig. 3 and cross-checks the core.
"""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np

from simcore.analysis import minimum_image


def _pair_distance2(pos, i, j, h):
    d = minimum_image(pos[i] - pos[j], h)  # x and z periodic; y is bounded by the walls
    return np.einsum("ij,ij->i", d, d)


def contact_pairs_brute(pos: np.ndarray, h: float, r: float) -> np.ndarray:
    """All pairs i < j with |r_i - r_j| < r, by brute force: (n_pairs, 2) int64."""
    n = len(pos)
    i, j = np.triu_indices(n, 1)
    keep = _pair_distance2(pos, i, j, h) < r * r
    return np.stack([i[keep], j[keep]], axis=1).astype(np.int64)


def contact_pairs(pos: np.ndarray, h: float, r: float) -> np.ndarray:
    """Pairs i < j closer than ``r`` [m], sorted; ``pos`` (N, 3) [m] in a box of side ``h``.

    Periodic (minimum image) in x and z, walls in y. A cell list with cells
    of side >= r visits each pair of neighbouring cells once (a half shell of
    13 offsets plus the cell itself), vectorised over particles.
    """
    pos = np.asarray(pos, np.float64)
    n_side = int(h // r)
    if n_side < 3:  # with fewer cells the periodic half shell would meet itself
        return contact_pairs_brute(pos, h, r)
    side = h / n_side
    cell3 = np.clip(np.floor(pos / side).astype(np.int64), 0, n_side - 1)
    cell = (cell3[:, 0] * n_side + cell3[:, 1]) * n_side + cell3[:, 2]
    order = np.argsort(cell, kind="stable")
    sorted_cell = cell[order]
    n_cells = n_side**3
    start = np.searchsorted(sorted_cell, np.arange(n_cells), side="left")
    stop = np.searchsorted(sorted_cell, np.arange(n_cells), side="right")
    max_occupancy = int((stop - start).max())
    offsets = [o for o in itertools.product((-1, 0, 1), repeat=3) if o > (0, 0, 0)]
    found_i, found_j = [], []
    rank = np.empty(len(pos), np.int64)
    rank[order] = np.arange(len(pos))
    for dx, dy, dz in [(0, 0, 0)] + offsets:
        cx = (cell3[:, 0] + dx) % n_side
        cy = cell3[:, 1] + dy
        cz = (cell3[:, 2] + dz) % n_side
        inside = (cy >= 0) & (cy < n_side)
        ii = np.nonzero(inside)[0]
        nb = (cx[ii] * n_side + cy[ii]) * n_side + cz[ii]
        for k in range(max_occupancy):
            slot = start[nb] + k
            ok = slot < stop[nb]
            i_k, slot = ii[ok], slot[ok]
            j_k = order[slot]
            if (dx, dy, dz) == (0, 0, 0):
                same = slot > rank[i_k]  # each pair of one cell once
                i_k, j_k = i_k[same], j_k[same]
            close = _pair_distance2(pos, i_k, j_k, h) < r * r
            found_i.append(i_k[close])
            found_j.append(j_k[close])
    i = np.concatenate(found_i)
    j = np.concatenate(found_j)
    pairs = np.stack([np.minimum(i, j), np.maximum(i, j)], axis=1)
    if len(pairs) == 0:
        return pairs.reshape(0, 2).astype(np.int64)
    return np.unique(pairs, axis=0).astype(np.int64)


def label_chains(n: int, pairs: np.ndarray, pinned: np.ndarray):
    """Chains (connected components of >= 2 particles) of the contact graph.

    Returns ``chain`` (n,) int32: the chain index of each particle, chains
    numbered by decreasing size (ties by smallest member), -1 for a particle in
    no chain; ``size`` (n_chains,) int64; ``spanning`` (n_chains,) bool: the
    chain holds a top-pinned (+1) and a bottom-pinned (-1) particle.
    """
    graph = nx.Graph()
    graph.add_edges_from(pairs.tolist())
    components = sorted((sorted(c) for c in nx.connected_components(graph)), key=lambda c: (-len(c), c[0]))
    chain = np.full(n, -1, np.int32)
    size = np.zeros(len(components), np.int64)
    spanning = np.zeros(len(components), bool)
    for k, members in enumerate(components):
        members = np.asarray(members, np.int64)
        chain[members] = k
        size[k] = len(members)
        spanning[k] = bool((pinned[members] > 0).any() and (pinned[members] < 0).any())
    return chain, size, spanning
