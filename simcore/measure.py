"""Measurements: plate stresses, connectivity, chains and spanning chains.

Definitions (docs/MODEL.md, "Measurements"), at step n from x_n and the
forces of the first Heun evaluation:

* tau      = -(1/h^2) sum_{i pinned top} F_i,x      [Pa]
* tau_bot  = +(1/h^2) sum_{i pinned bottom} F_i,x   [Pa]
* c        = number of pairs with r_ij < contact a;  c0 = N (1 - 2a/h)
* chains   = connected components of >= 2 particles; L = mean particles per
  chain (0 when there is none); L0 = h / (2a)
* spanning = chains holding a top- and a bottom-pinned particle

The graph work is a union-find over the contact pairs, O(N + c), compiled.
"""

import numpy as np

from .jit import cpu_func

METRICS = ("stress", "stress_bottom", "c", "c_over_c0", "L", "L_over_L0",
           "n_chains", "n_spanning", "n_pinned_top", "n_pinned_bottom")


@cpu_func
def _find(parent, i):
    root = i
    while parent[root] != root:
        root = parent[root]
    while parent[i] != root:  # path compression
        nxt = parent[i]
        parent[i] = root
        i = nxt
    return root


@cpu_func
def chain_labels(n, pairs):
    """Component label per particle from contact pairs (n_pairs, 2).

    Labels are the smallest particle index of each component, so they do
    not depend on the order of ``pairs``.
    """
    parent = np.arange(n)
    for q in range(pairs.shape[0]):
        ri = _find(parent, pairs[q, 0])
        rj = _find(parent, pairs[q, 1])
        if ri != rj:
            if ri < rj:
                parent[rj] = ri
            else:
                parent[ri] = rj
    labels = np.empty(n, np.int64)
    for i in range(n):
        labels[i] = _find(parent, i)
    return labels


@cpu_func
def chain_statistics(labels, pinned):
    """(n_chains, particles in chains, n_spanning) from component labels."""
    n = labels.shape[0]
    size = np.zeros(n, np.int64)
    top = np.zeros(n, np.bool_)
    bottom = np.zeros(n, np.bool_)
    for i in range(n):
        r = labels[i]
        size[r] += 1
        if pinned[i] > 0:
            top[r] = True
        elif pinned[i] < 0:
            bottom[r] = True
    n_chains = 0
    members = 0
    spanning = 0
    for r in range(n):
        if size[r] >= 2:
            n_chains += 1
            members += size[r]
            if top[r] and bottom[r]:
                spanning += 1
    return n_chains, members, spanning


def host_chain_counts(pairs, pinned):
    """(c, n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom) on the host.

    ``pairs`` (c, 2) contact pairs; ``pinned`` (N,) int8. The compiled
    union-find of :func:`chain_labels` and :func:`chain_statistics`.
    """
    pinned = np.asarray(pinned)
    labels = chain_labels(pinned.shape[0], np.ascontiguousarray(pairs, dtype=np.int64))
    n_chains, members, spanning = chain_statistics(labels, pinned)
    return (int(pairs.shape[0]), int(n_chains), int(members), int(spanning),
            int((pinned > 0).sum()), int((pinned < 0).sum()))


def assemble(p, plate_forces_si, counts):
    """The measurement dict of one sample, from its reductions (the one place it is built).

    ``plate_forces_si``: (sum F_x over top-pinned, over bottom-pinned) [N];
    ``counts``: (c, n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom).
    Keys: :data:`METRICS`; values Python scalars in SI.
    """
    top, bottom = plate_forces_si
    c, n_chains, members, spanning, n_top, n_bottom = counts
    L = members / n_chains if n_chains else 0.0
    h = p.h
    return {
        "stress": -float(top) / h**2,
        "stress_bottom": float(bottom) / h**2,
        "c": int(c),
        "c_over_c0": c / p.c0,
        "L": L,
        "L_over_L0": L / p.L0,
        "n_chains": int(n_chains),
        "n_spanning": int(spanning),
        "n_pinned_top": int(n_top),
        "n_pinned_bottom": int(n_bottom),
    }


def sample(p, backend):
    """The measurement sample of the backend's current step (after begin_step())."""
    from .units import Scales

    scale = Scales(p).force
    top, bottom = backend.plate_forces()
    return assemble(p, (top * scale, bottom * scale), backend.chain_counts())


def metrics(p, force_x_si, pinned, pairs):
    """All measurement values of one sample from host arrays, as a dict of Python scalars.

    ``force_x_si`` (N,) [N]: x-force on each particle; ``pinned`` (N,) int8;
    ``pairs`` (n_pairs, 2) contact pairs i < j.
    """
    pinned = np.asarray(pinned)
    fx = np.asarray(force_x_si, np.float64)
    plates = (float(np.sum(fx[pinned > 0])), float(np.sum(fx[pinned < 0])))
    return assemble(p, plates, host_chain_counts(np.asarray(pairs), pinned))


def contact_pairs(positions, h, r):
    """Pairs i < j with |r_i - r_j| < r, periodic (minimum image) in x and z.

    ``positions``: (N, 3) float [m], y in [0, h] between the walls; ``h`` [m]
    the box side; ``r`` [m] the contact distance (``contact * a``), r < h / 2.
    Returns (n_pairs, 2) int64, sorted. A k-d tree (scipy) over the box,
    periodic in x and z; y's period is 4 h, so no pair meets across the walls.
    """
    from scipy.spatial import cKDTree

    from .geometry import minimum_image

    pos = np.array(positions, np.float64, copy=True)
    for k in (0, 2):
        pos[:, k] = np.mod(pos[:, k], h)
        pos[pos[:, k] >= h, k] = 0.0  # np.mod rounds a tiny negative up to h
    tree = cKDTree(pos, boxsize=(h, 4.0 * h, h))
    pairs = tree.query_pairs(r, output_type="ndarray").astype(np.int64)
    if len(pairs):
        d = minimum_image(pos[pairs[:, 0]] - pos[pairs[:, 1]], h)
        pairs = pairs[np.einsum("ij,ij->i", d, d) < r * r]  # query_pairs keeps r_ij == r
        pairs = np.sort(pairs, axis=1)
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    return pairs.reshape(-1, 2)
