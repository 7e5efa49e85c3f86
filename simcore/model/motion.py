"""The per-particle formulas of the motion, in kernel units (see :mod:`simcore.model.units`).

The overdamped velocity (Eq. 18), the two Heun stages and the wall pinning
of docs/MODEL.md, written once and compiled for both backends as the pair
formulas of :mod:`simcore.model.pairs` are: the CPU loops (:mod:`simcore.backends.cpu.integrate`,
:func:`simcore.backends.cpu.kernels.velocities`) call the njit dispatchers, the CUDA
kernels compile ``fn.py_func`` as device functions (:mod:`simcore.backends.cuda.device`).
Positions, velocities and the stages are float64 in every run: ``c`` is the
run's float64 :class:`simcore.model.units.Consts`, whatever the precision of the forces.

    v       = gamma y x + F                      (free; 0 bottom-pinned, gamma h x top-pinned)
    x~      = wrap(x_n + dt v1)                  (no pinning in the predictor)
    x_{n+1} = wrap(x_n + dt (v1 + v2) / 2), then free particles with
              y <= a are set to y = a and pinned to the bottom (-1), those with
              y >= h - a to y = h - a and pinned to the top (+1), for good.

``time_scheme: rosenbrock`` replaces the two Heun stages by the two stages of
the Rosenbrock-W method ROS2 (Verwer, Spee, Blom and Hundsdorfer, SIAM J.
Sci. Comput. 20, 1999), with W the contact repulsion's Jacobian along each
pair axis (:func:`contact_coupling`), at x_n and the step's first moments:

    (I - g dt W) k1 = v1 = V(x_n)
    x~      = wrap(x_n + dt k1)
    (I - g dt W) k2 = V(x~) - 2 k1
    x_{n+1} = wrap(x_n + (dt / 2) (3 k1 + k2)), then the same pinning,

g = :data:`ROS2_GAMMA` = 1 + 1/sqrt(2). With W = 0 this is Heun's step; it is
second order for any W (a W-method) and L-stable in the modes W holds, so
the stiff contact modes no longer bound dt. The stages reuse :func:`predict`
(with k1) and :func:`correct` (with 3 k1 and k2).
"""

import math

import numpy as np

from ..jit import shared
from .pairs import wrap


@shared
def velocity(pinned, y, fx, fy, fz, c):
    """Overdamped velocity (Eq. 18) [a / t_u] of a particle at height ``y`` [a] with force F [F_u].

    ``gamma y x + F`` when free (``pinned`` 0), ``gamma h x`` on the top wall
    (+1), 0 on the bottom wall (-1). F may be float32; the velocity is float64.
    """
    if pinned == 0:
        return c.gamma * y + np.float64(fx), np.float64(fy), np.float64(fz)
    if pinned > 0:
        return c.gamma * c.h, c.zero, c.zero
    return c.zero, c.zero, c.zero


ROS2_GAMMA = 1.0 + 1.0 / math.sqrt(2.0)  # the L-stable choice of ROS2's gamma


@shared
def contact_coupling(gx, gy, gz, dx, dy, dz):
    """g (g . d) = kappa (u . d) u: one pair's term of -W d, W the contact stiffness along u [F_u / a].

    ``g`` = sqrt(kappa) u, u the pair's unit vector and kappa its
    :func:`simcore.model.pairs.contact_stiffness`; ``d`` = d_i - d_j the difference of the two
    particles' entries of the vector W acts on.
    """
    t = gx * dx + gy * dy + gz * dz
    return t * gx, t * gy, t * gz


@shared
def sym3_inverse(a00, a01, a02, a11, a12, a22):
    """The inverse of the symmetric 3x3 matrix [[a00, a01, a02], [a01, a11, a12], [a02, a12, a22]]
    as its six entries (b00, b01, b02, b11, b12, b22), by the adjugate (the block-Jacobi
    preconditioner of the implicit stage: each particle's I + g dt sum kappa u u^T, SPD)."""
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    inv_det = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
    return (c00 * inv_det, c01 * inv_det, c02 * inv_det, (a00 * a22 - a02 * a02) * inv_det,
            (a01 * a02 - a00 * a12) * inv_det, (a00 * a11 - a01 * a01) * inv_det)


@shared
def predict(x, y, z, vx, vy, vz, c):
    """Heun predictor x~ = x_n + dt v1, wrapped in x and z [a]."""
    return wrap(x + c.dt * vx, c), y + c.dt * vy, wrap(z + c.dt * vz, c)


@shared
def correct(x, y, z, v1x, v1y, v1z, v2x, v2y, v2z, c):
    """Heun corrector x_{n+1} = x_n + dt (v1 + v2) / 2, wrapped in x and z [a] (before pinning)."""
    hdt = c.half * c.dt
    return wrap(x + hdt * (v1x + v2x), c), y + hdt * (v1y + v2y), wrap(z + hdt * (v1z + v2z), c)


@shared
def pin(y, pinned, c):
    """Wall pinning after the corrector: (y [a], pinned) of a particle at height ``y``.

    A free particle at y <= a is put at y = a and pinned to the bottom (-1),
    one at y >= h - a at y = h - a and pinned to the top (+1); a pinned one
    stays as it is (pinning is permanent).
    """
    if pinned == 0:
        if y <= c.ymin:
            return c.ymin, -1
        if y >= c.ymax:
            return c.ymax, 1
    return y, pinned
