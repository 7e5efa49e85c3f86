"""The box: periodic in x and z (side h), bounded by the walls in y.

Every host-side distance in simcore, its studies and its tests goes through
:func:`minimum_image`; the kernels apply the same convention in
:mod:`simcore.model.pairs`.
"""

import numpy as np


def minimum_image(d, h):
    """Separations ``d`` (..., 3) folded to the nearest periodic image in x and z.

    d_x -> d_x - h rint(d_x / h), the same for z; y is left alone (walls).
    ``h`` is the box side in the units of ``d``. Returns a new float64 array.
    """
    d = np.array(d, np.float64)
    d[..., 0] -= h * np.rint(d[..., 0] / h)
    d[..., 2] -= h * np.rint(d[..., 2] / h)
    return d


def distances(a, b, h):
    """|a - b| per row [units of a], minimum image in x and z; a, b (N, 3)."""
    return np.sqrt((minimum_image(np.asarray(a, np.float64) - b, h) ** 2).sum(axis=-1))
