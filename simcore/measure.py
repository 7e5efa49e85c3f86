"""Measurements: plate stresses, connectivity, chains and spanning chains.

Definitions (docs/MODEL.md, "Measurements"), at step n from x_n and the
forces of the first Heun evaluation:

* tau      = -(1/h^2) sum_{i pinned top} F_i,x      [Pa]
* tau_bot  = +(1/h^2) sum_{i pinned bottom} F_i,x   [Pa]
* c        = number of pairs with r_ij < contact a;  c0 = N (1 - 2a/h)
* chains   = connected components of >= 2 particles; L = mean particles per
  chain (0 when there is none); L0 = h / (2a)
* spanning = chains holding a top- and a bottom-pinned particle
* the topology of the contact graph (:mod:`simcore.topology`): branch points
  (>= 3 contacts), cycle rank c - members + n_chains, load paths (max flow
  from the top- to the bottom-pinned particles, unit capacity per contact)
  and the largest chain's share of the particles

The graph work is a union-find over the contact pairs, O(N + c), and a
max flow (Dinic), compiled.
"""

import numpy as np

from .jit import cpu_func
from .topology import chain_labels, topology

METRICS = ("stress", "stress_bottom", "c", "c_over_c0", "L", "L_over_L0",
           "n_chains", "n_spanning", "n_pinned_top", "n_pinned_bottom",
           "n_branch_points", "cycle_rank", "n_load_paths", "largest_chain_fraction")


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


def assemble(p, plate_forces_si, counts, topo):
    """The measurement dict of one sample, from its reductions (the one place it is built).

    ``plate_forces_si``: (sum F_x over top-pinned, over bottom-pinned) [N];
    ``counts``: (c, n_chains, members, n_spanning, n_pinned_top, n_pinned_bottom);
    ``topo``: (n_branch_points, largest_chain, n_load_paths) of
    :func:`simcore.topology.topology`.
    Keys: :data:`METRICS`; values Python scalars in SI.
    """
    top, bottom = plate_forces_si
    c, n_chains, members, spanning, n_top, n_bottom = counts
    n_branch, largest, n_paths = topo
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
        "n_branch_points": int(n_branch),
        "cycle_rank": int(c) - int(members) + int(n_chains),  # E - V + C over the chains
        "n_load_paths": int(n_paths),
        "largest_chain_fraction": largest / p.N,
    }


def sample(p, backend):
    """The measurement sample of the backend's current step (after begin_step()).

    The chain counts come from the backend (on the device for CUDA); the
    topology from the contact pairs and the pinning copied to the host.
    """
    from .units import Scales

    scale = Scales(p).force
    top, bottom = backend.plate_forces()
    topo = topology(p.N, backend.contact_pairs(), backend.state()[1])
    return assemble(p, (top * scale, bottom * scale), backend.chain_counts(), topo)


def metrics(p, force_x_si, pinned, pairs):
    """All measurement values of one sample from host arrays, as a dict of Python scalars.

    ``force_x_si`` (N,) [N]: x-force on each particle; ``pinned`` (N,) int8;
    ``pairs`` (n_pairs, 2) contact pairs i < j.
    """
    pinned = np.asarray(pinned)
    fx = np.asarray(force_x_si, np.float64)
    plates = (float(np.sum(fx[pinned > 0])), float(np.sum(fx[pinned < 0])))
    pairs = np.asarray(pairs)
    return assemble(p, plates, host_chain_counts(pairs, pinned), topology(pinned.shape[0], pairs, pinned))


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
