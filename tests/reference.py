"""A brute-force all-pairs implementation of docs/MODEL.md in SI units (numpy).

Independent of simcore's kernels: no neighbour lists, no scaled units, no
numba. O(N^2) memory, for a few hundred particles.
"""

import numpy as np

from simcore.geometry import minimum_image


def separations(pos, h):
    """r_i - r_j (N, N, 3) [m] with the minimum image in x and z."""
    return minimum_image(pos[:, None, :] - pos[None, :, :], h)


def moments(p, pos, sweeps, m_start=None, pairs=None, held_field=0.0):
    """Jacobi sweeps of m_i = C_p (H0 y + held_i + sum_{r_ij < R_c} H(r_ij; m_j)) [A m^2].

    ``pairs`` (N, N) bool, optional: only these pairs enter the sum (a
    multirate near list); ``held_field`` (N, 3) [A/m]: a field added at each i.
    """
    n = len(pos)
    d = separations(pos, p.h)
    r = np.linalg.norm(d, axis=-1)
    np.fill_diagonal(r, np.inf)
    inside = r < p.cutoff * p.a
    if pairs is not None:
        inside &= pairs
    u = d / r[..., None]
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
    d = separations(pos, p.h)
    r = np.linalg.norm(d, axis=-1)
    np.fill_diagonal(r, np.inf)
    inside = (r < p.cutoff * p.a) & pairs
    u = d / r[..., None]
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
    d = separations(pos, p.h)
    r = np.linalg.norm(d, axis=-1)
    np.fill_diagonal(r, np.inf)
    inside = r < p.cutoff * p.a
    if pairs is not None:
        inside &= pairs
    u = d / r[..., None]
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
