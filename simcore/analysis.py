"""Diagnostics on a state: the spectral radius of the dipole iteration.

Jacobi sweeps m <- y + beta T m converge only when the spectral radius
rho(beta T) < 1 (beta T is C_p T in SI, symmetric). :func:`spectral_radius`
estimates rho by power iteration with the CPU sweep kernel, on positions in
metres; values near 1 mean slow convergence, above 1 divergence.
"""

import numpy as np

from .cpu.backend import CPUBackend
from .cpu import kernels
from .params import make_params


def spectral_radius(config, positions, iterations=300, seed=0, tol=1e-6):
    """rho(C_p T) for positions (N, 3) [m] of run ``config``; returns (rho, iterations used).

    The largest |eigenvalue| of the symmetric operator v -> beta T v, by power
    iteration from a random start: ||beta T v|| for unit v (which converges
    also when +rho and -rho are both eigenvalues), stopped when it changes by
    less than ``tol`` relative.
    """
    p = config if hasattr(config, "as_dict") else make_params(config)
    pos = np.asarray(positions, np.float64) / p.a
    be = CPUBackend(p, np.float64, pos, np.zeros(p.N, np.int8))
    be._update_list(at_step_start=True)
    nl = be.nl
    win = (nl.lo, nl.hi, nl.offset)
    kernels.pair_geometry(be.pos, nl.start, nl.index, be.c, be.geom, be.bufs, win)
    v = np.random.default_rng(seed).standard_normal((p.N, 3))
    v /= np.linalg.norm(v)
    out = np.empty_like(v)
    rho_old = 0.0
    for k in range(1, iterations + 1):
        kernels.dipole_sweep(nl.start, nl.index, be.geom, v, out, be.c, be.bufs, win)
        w = out - be.cold  # beta T v
        rho = float(np.linalg.norm(w))
        if rho == 0:
            return 0.0, k
        v = w / rho
        if k > 10 and abs(rho - rho_old) <= tol * rho:
            return rho, k
        rho_old = rho
    return rho, iterations
