"""Heun (explicit trapezoidal) stages and wall pinning on the CPU [kernel units].

The loops over particles; the formulas are :mod:`simcore.model.motion`'s, shared
with the CUDA kernels:

    x~      = wrap(x_n + dt v1)                      (no pinning in the predictor)
    x_{n+1} = wrap(x_n + dt (v1 + v2) / 2), then free particles with
              y <= a are set to y = a and pinned to the bottom (-1), those with
              y >= h - a to y = h - a and pinned to the top (+1), for good.
"""

import numpy as np
from numba import prange

from ...jit import cpu_kernel
from ...model import motion


@cpu_kernel
def predict(pos, v1, c, out):
    """out = wrap(pos + dt v1) in x and z."""
    n = pos.shape[0]
    for i in prange(n):
        x, y, z = motion.predict(pos[i, 0], pos[i, 1], pos[i, 2], v1[i, 0], v1[i, 1], v1[i, 2], c)
        out[i, 0] = x
        out[i, 1] = y
        out[i, 2] = z


@cpu_kernel
def correct_and_pin(pos, v1, v2, pinned, c):
    """In place: the trapezoidal update, wrapping and permanent wall pinning.

    Returns the number of non-finite coordinates after the update.
    """
    n = pos.shape[0]
    bad = np.zeros(n, np.int64)
    for i in prange(n):
        x, y, z = motion.correct(pos[i, 0], pos[i, 1], pos[i, 2], v1[i, 0], v1[i, 1], v1[i, 2],
                                 v2[i, 0], v2[i, 1], v2[i, 2], c)
        y, p = motion.pin(y, pinned[i], c)
        pinned[i] = p
        pos[i, 0] = x
        pos[i, 1] = y
        pos[i, 2] = z
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
            bad[i] = 1
    return bad.sum()
