"""Measurements of one snapshot on the host: its contact pairs, its chains, its smallest gap.

What a study reads off a saved frame (Fig. 3's chains, the stability search's overlap test),
in SI units, so that no study computes geometry of its own. The per-sample metrics of a run
are :mod:`simcore.measure.metrics`'s, computed with the run.
"""

from __future__ import annotations

import numpy as np

from ..files.export import chain_index
from .metrics import contact_pairs


def label_chains(n: int, pairs: np.ndarray, pinned: np.ndarray):
    """The chains (connected components of >= 2 particles) of the contact graph ``pairs``.

    Returns ``chain`` (n,) int32: the chain of each particle, chains numbered by decreasing size
    (ties by smallest member), -1 for a particle in no chain; ``size`` (n_chains,) int64;
    ``spanning`` (n_chains,) bool: the chain holds a top-pinned (+1) and a bottom-pinned (-1)
    particle. The components are simcore's union-find (:func:`simcore.measure.metrics.chain_labels`).
    """
    pinned = np.asarray(pinned)
    chain = chain_index(n, np.asarray(pairs, np.int64).reshape(-1, 2))
    n_chains = int(chain.max()) + 1 if n else 0
    members = chain >= 0
    size = np.bincount(chain[members], minlength=n_chains).astype(np.int64)
    top = np.bincount(chain[members & (pinned > 0)], minlength=n_chains) > 0
    bottom = np.bincount(chain[members & (pinned < 0)], minlength=n_chains) > 0
    return chain.astype(np.int32), size, top & bottom


def min_gap(positions, h: float, a: float) -> float:
    """The smallest pair distance over 2a, min over frames: ``positions`` (F, N, 3) or (N, 3) [m],
    periodic (minimum image) in x and z, ``h`` [m] the box side, ``a`` [m] the radius."""
    from scipy.spatial import cKDTree

    frames = np.asarray(positions, np.float64)
    if frames.ndim == 2:
        frames = frames[None]
    best = np.inf
    for pos in frames:
        p = pos.copy()
        for k in (0, 2):
            p[:, k] = np.mod(p[:, k], h)
            p[p[:, k] >= h, k] = 0.0  # np.mod rounds a tiny negative up to h
        p[:, 1] = np.clip(p[:, 1], 0.0, 4.0 * h * (1 - 1e-12))
        d, _ = cKDTree(p, boxsize=(h, 4.0 * h, h)).query(p, k=2)  # y's period 4h never wraps a pair
        best = min(best, float(d[:, 1].min()))
    return best / (2.0 * a)


__all__ = ["contact_pairs", "label_chains", "min_gap"]
