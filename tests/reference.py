"""A brute-force all-pairs implementation of docs/MODEL.md in SI units (numpy).

Independent of simcore's kernels: no neighbour lists, no scaled units, no
numba. O(N^2) memory, for a few hundred particles.
"""

import networkx as nx
import numpy as np

from simcore.model.geometry import minimum_image


def separations(pos, h):
    """r_i - r_j (N, N, 3) [m] with the minimum image in x and z."""
    return minimum_image(pos[:, None, :] - pos[None, :, :], h)


def pair_geometry(p, pos, pairs=None):
    """(d, r, u, inside) of every pair: d (N, N, 3) [m] minimum image, r (N, N) [m] inf on
    the diagonal, u = d / r, inside (N, N) bool: r < R_c (and ``pairs`` where given)."""
    d = separations(pos, p.h)
    r = np.linalg.norm(d, axis=-1)
    np.fill_diagonal(r, np.inf)
    inside = r < p.cutoff * p.a
    if pairs is not None:
        inside &= pairs
    return d, r, d / r[..., None], inside


def moments(p, pos, sweeps, m_start=None, pairs=None, held_field=0.0):
    """Jacobi sweeps of m_i = C_p (H0 y + held_i + sum_{r_ij < R_c} H(r_ij; m_j)) [A m^2].

    ``pairs`` (N, N) bool, optional: only these pairs enter the sum (a
    multirate near list); ``held_field`` (N, 3) [A/m]: a field added at each i.
    """
    n = len(pos)
    _, r, u, inside = pair_geometry(p, pos, pairs)
    m = np.tile([0.0, p.m0, 0.0], (n, 1)) if m_start is None else m_start.copy()
    if p.dipole_model == "fixed":
        return m
    for _ in range(sweeps):
        mu = np.einsum("ijk,jk->ij", u, m)
        field = (3 * mu[..., None] * u - m[None, :, :]) / (4 * np.pi * r[..., None] ** 3)
        field = np.where(inside[..., None], field, 0.0).sum(axis=1)
        m = p.C_p * (np.array([0.0, p.H0, 0.0]) + held_field + field)
    return m


def field(p, pos, m, pairs):
    """sum_j H(r_ij; m_j) (N, 3) [A/m] over the pairs ``pairs`` (N, N) bool inside R_c."""
    _, r, u, inside = pair_geometry(p, pos, pairs)
    mu = np.einsum("ijk,jk->ij", u, m)
    h = (3 * mu[..., None] * u - m[None, :, :]) / (4 * np.pi * r[..., None] ** 3)
    return np.where(inside[..., None], h, 0.0).sum(axis=1)


def distances(p, pos):
    """|r_i - r_j| (N, N) [m], minimum image, inf on the diagonal."""
    r = np.linalg.norm(separations(pos, p.h), axis=-1)
    np.fill_diagonal(r, np.inf)
    return r


def forces(p, pos, m, pairs=None):
    """Pair forces F_i (N, 3) [N]: Eq. 6 plus the contact exponential, inside R_c.

    ``pairs`` (N, N) bool, optional: only these pairs are summed.
    """
    return pair_forces(p, pos, m, pairs).sum(axis=1)


def pair_forces(p, pos, m, pairs=None):
    """F_ij (N, N, 3) [N]: the force on i from j (Eq. 6 plus the contact exponential)
    inside R_c, zero on the diagonal and outside; ``pairs`` as in :func:`forces`.
    Under force_convention paper every term carries 4 pi."""
    _, r, u, inside = pair_geometry(p, pos, pairs)
    mi = m[:, None, :]
    mj = m[None, :, :]
    mi_u = (mi * u).sum(-1)[..., None]
    mj_u = (mj * u).sum(-1)[..., None]
    mi_mj = (mi * mj).sum(-1)[..., None]
    fm = 3 * p.mu_f / (4 * np.pi * r[..., None] ** 4) * (mi_u * mj + mj_u * mi + mi_mj * u - 5 * mi_u * mj_u * u)
    if p.repulsion_Q == "contact":
        Q = 3 * p.mu_f * mi_mj / (32 * np.pi * p.a**4)
    else:
        Q = 3 * p.mu_f * mi_mj / (8 * p.a**4)
    fc = Q * np.exp(-p.k_rep * (r[..., None] / (2 * p.a) - 1)) * u
    factor = 4 * np.pi if p.force_convention == "paper" else 1.0
    return np.where(inside[..., None], factor * (fm + fc), 0.0)


# ---- one snapshot's contacts and chains, by brute force and networkx (simcore.measure.snapshot's references) ----

def _pair_distance2(pos, i, j, h):
    d = minimum_image(pos[i] - pos[j], h)  # x and z periodic; y is bounded by the walls
    return np.einsum("ij,ij->i", d, d)


def contact_pairs_brute(pos: np.ndarray, h: float, r: float) -> np.ndarray:
    """All pairs i < j with |r_i - r_j| < r, by brute force: (n_pairs, 2) int64."""
    n = len(pos)
    i, j = np.triu_indices(n, 1)
    keep = _pair_distance2(pos, i, j, h) < r * r
    return np.stack([i[keep], j[keep]], axis=1).astype(np.int64)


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
