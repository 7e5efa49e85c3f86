"""Heun (explicit trapezoidal) stages and wall pinning on the CPU [kernel units].

    x~      = wrap(x_n + dt v1)                      (no pinning in the predictor)
    x_{n+1} = wrap(x_n + dt (v1 + v2) / 2), then free particles with
              y <= a are set to y = a and pinned to the bottom (-1), those with
              y >= h - a to y = h - a and pinned to the top (+1), for good.
"""

import numpy as np
from numba import prange

from ..jit import cpu_kernel
from ..pairs import wrap


@cpu_kernel
def predict(pos, v1, c, out):
    """out = wrap(pos + dt v1) in x and z."""
    n = pos.shape[0]
    for i in prange(n):
        out[i, 0] = wrap(pos[i, 0] + c.dt * v1[i, 0], c)
        out[i, 1] = pos[i, 1] + c.dt * v1[i, 1]
        out[i, 2] = wrap(pos[i, 2] + c.dt * v1[i, 2], c)


@cpu_kernel
def correct_and_pin(pos, v1, v2, pinned, c):
    """In place: the trapezoidal update, wrapping and permanent wall pinning.

    Returns the number of non-finite coordinates after the update.
    """
    n = pos.shape[0]
    bad = np.zeros(n, np.int64)
    hdt = c.half * c.dt
    for i in prange(n):
        x = wrap(pos[i, 0] + hdt * (v1[i, 0] + v2[i, 0]), c)
        y = pos[i, 1] + hdt * (v1[i, 1] + v2[i, 1])
        z = wrap(pos[i, 2] + hdt * (v1[i, 2] + v2[i, 2]), c)
        if pinned[i] == 0:
            if y <= c.ymin:
                y = c.ymin
                pinned[i] = -1
            elif y >= c.ymax:
                y = c.ymax
                pinned[i] = 1
        pos[i, 0] = x
        pos[i, 1] = y
        pos[i, 2] = z
        if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(z)):
            bad[i] = 1
    return bad.sum()
