"""Diagnostics on a state, for the studies: the spectral radius of the dipole
iteration, lattice clusters, the box geometry, and the stress of an ideal
chain lattice with the classical point-dipole scaling (:mod:`simcore.chain_lattice`).

Jacobi sweeps m <- y + beta T m converge only when the spectral radius
rho(beta T) < 1 (beta T is C_p T in SI, symmetric). :func:`spectral_radius`
estimates rho by power iteration with the backend's sweep, on positions in
metres; values near 1 mean slow convergence, above 1 divergence.
"""

from __future__ import annotations

import math

import numpy as np

from .chain_lattice import ChainLattice, chain_lattice_stress, point_dipole_prefactor, point_dipole_stress
from .geometry import distances, minimum_image
from .params import Params, make_params


def spectral_radius(config, positions, iterations=300, seed=0, tol=1e-6):
    """rho(C_p T) for positions (N, 3) [m] of run ``config``; returns (rho, iterations used).

    The largest |eigenvalue| of the symmetric operator v -> beta T v, by power
    iteration from a random start: ||beta T v|| for unit v (which converges
    also when +rho and -rho are both eigenvalues), stopped when it changes by
    less than ``tol`` relative. Computed on the CPU in float64 with the fixed
    dipole model's evaluation for the geometry (so a state where the mutual
    sweeps diverge can still be measured).
    """
    from .backends import create

    p = config if isinstance(config, Params) else make_params(config)
    p = make_params(dict(p.as_dict(), dipole_model="fixed", backend="cpu", precision="float64"))
    be = create("cpu", p, np.asarray(positions, np.float64) / p.a, np.zeros(p.N, np.int8))
    be.begin_step()
    y = np.zeros((p.N, 3))
    y[:, 1] = 1.0
    v = np.random.default_rng(seed).standard_normal((p.N, 3))
    v /= np.linalg.norm(v)
    rho_old = rho = 0.0
    for k in range(1, iterations + 1):
        w = be.sweep(v) - y  # beta T v
        rho = float(np.linalg.norm(w))
        if rho == 0:
            return 0.0, k
        v = w / rho
        if k > 10 and abs(rho - rho_old) <= tol * rho:
            return rho, k
        rho_old = rho
    return rho, iterations


LATTICES = ("chain", "sc", "fcc", "hcp", "bct")


def lattice_sites(lattice, radius, size=0):
    """Sites (n, 3) of a close-packed cluster, in units of the sphere diameter d = 2a.

    Nearest neighbours are 1 apart (touching spheres). ``chain``: ``size``
    sites along y (the field); otherwise the sites of the lattice (sc, fcc,
    hcp, or bct with chains along y: a = sqrt(6) R, c = 2R) within ``radius``
    [a] of a site at the origin.
    """
    if lattice == "chain":
        return np.stack([np.zeros(size), np.arange(size, dtype=float), np.zeros(size)], axis=1)
    if lattice == "fcc":
        s = math.sqrt(2.0)
        cell, basis = np.eye(3) * s, s * np.array([[0, 0, 0], [0, .5, .5], [.5, 0, .5], [.5, .5, 0]])
    elif lattice == "sc":
        cell, basis = np.eye(3), np.zeros((1, 3))
    elif lattice == "hcp":
        c = math.sqrt(8.0 / 3.0)
        cell = np.array([[1, 0, 0], [.5, math.sqrt(3) / 2, 0], [0, 0, c]])
        basis = np.array([[0, 0, 0], [1 / 3, 1 / 3, .5]]) @ cell
    elif lattice == "bct":
        w = math.sqrt(6.0) / 2.0
        cell = np.diag([w, 1.0, w])
        basis = np.array([[0, 0, 0], [w / 2, 0.5, w / 2]])
    else:
        raise ValueError(f"lattice: unknown {lattice!r} (known: {', '.join(LATTICES)})")
    n = int(math.ceil(radius / 0.5)) + 2
    rng = np.arange(-n, n + 1)
    cells = np.array(np.meshgrid(rng, rng, rng, indexing="ij")).reshape(3, -1).T @ cell
    sites = (cells[:, None, :] + basis[None, :, :]).reshape(-1, 3)
    keep = np.linalg.norm(sites, axis=1) <= radius / 2.0 + 1e-9  # radius is in a; sites in d = 2a
    return sites[keep]


def cluster_state(lattice, radius, size, physics):
    """(parameters, positions (n, 3) [m]) of a lattice cluster centred in a box of side >= 2 R_c.

    ``physics``: parameters of the model (a, cutoff, ... ; N and phi are set
    here: phi = n V_p / h^3 with h = 1.001 max(2 R_c, extent + 4a)). The
    parameters returned are a mapping with the mutual dipole model.
    """
    sites = lattice_sites(lattice, radius, size)
    a, cutoff = float(physics["a"]), float(physics["cutoff"])
    pos = sites * 2.0 * a
    pos -= pos.mean(axis=0)
    extent = 2.0 * np.abs(pos).max() + 4.0 * a
    h = 1.001 * max(2.0 * cutoff * a, extent)
    n = len(pos)
    prm = dict(physics, N=n, phi=n * 4.0 / 3.0 * math.pi * a**3 / h**3, dipole_model="mutual")
    p = make_params(prm)
    return prm, pos + p.h / 2.0


__all__ = ["spectral_radius", "lattice_sites", "cluster_state", "minimum_image", "distances", "LATTICES",
           "ChainLattice", "chain_lattice_stress", "point_dipole_stress", "point_dipole_prefactor"]
