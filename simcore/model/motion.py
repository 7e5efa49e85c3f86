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
pair axis (:func:`coupling_add`), at x_n and the step's first moments:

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
def coupling_add(tx, ty, tz, gx, gy, gz, ax, ay, az, x, j):
    """(tx, ty, tz) + g (g . d), d = (ax, ay, az) - x[j]: adds one pair's term
    g (g . d) = kappa (u . d) u of -W d, W the contact stiffness along u [F_u / a].

    ``g`` = sqrt(kappa) u, u the pair's unit vector and kappa its
    :func:`simcore.model.pairs.contact_stiffness`; (ax, ay, az) is particle i's entry of the
    vector W acts on, ``x`` (N, 3) that vector, j the pair's other particle.
    """
    dx = ax - x[j, 0]
    dy = ay - x[j, 1]
    dz = az - x[j, 2]
    t = gx * dx + gy * dy + gz * dz
    return tx + t * gx, ty + t * gy, tz + t * gz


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


# ---- the rows of the implicit stage's preconditioned CG (float64 (N, 3) vectors) ----------
# One free particle i per call; both backends run the iteration's passes over these, with
# p = ((I + s K) x)_i from their own contact rows, and add the returned dot-product terms in
# their fixed orders (simcore.backends.solvers.conjugate_gradients drives them).

@shared
def block_add(a00, a01, a02, a11, a12, a22, s, gx, gy, gz):
    """(a + s g g^T) as its six entries: one contact's term of a particle's diagonal block of
    I + s K (start from the identity, 1, 0, 0, 1, 0, 1; invert with :func:`sym3_inverse`)."""
    return (a00 + s * gx * gx, a01 + s * gx * gy, a02 + s * gx * gz,
            a11 + s * gy * gy, a12 + s * gy * gz, a22 + s * gz * gz)


@shared
def block_jacobi(minv, i, rx, ry, rz):
    """z_i = M_i r_i, M_i (the six entries of ``minv[i]``, :func:`sym3_inverse`) the inverse of
    particle i's diagonal block of I + s K."""
    return (minv[i, 0] * rx + minv[i, 1] * ry + minv[i, 2] * rz,
            minv[i, 1] * rx + minv[i, 3] * ry + minv[i, 4] * rz,
            minv[i, 2] * rx + minv[i, 4] * ry + minv[i, 5] * rz)


@shared
def residual_row(b, i, px, py, pz, minv, r, z):
    """r_i = b_i - p_i and z_i = M_i r_i, written to ``r`` and ``z``; returns particle i's
    terms (r.z, r.r, b.b)."""
    rx = b[i, 0] - px
    ry = b[i, 1] - py
    rw = b[i, 2] - pz
    zx, zy, zw = block_jacobi(minv, i, rx, ry, rw)
    r[i, 0] = rx
    r[i, 1] = ry
    r[i, 2] = rw
    z[i, 0] = zx
    z[i, 1] = zy
    z[i, 2] = zw
    return (rx * zx + ry * zy + rw * zw, rx * rx + ry * ry + rw * rw,
            b[i, 0] * b[i, 0] + b[i, 1] * b[i, 1] + b[i, 2] * b[i, 2])


@shared
def direction_row(z, d, q, i, beta, px, py, pz):
    """d_i = z_i + beta d_i and q_i = p_i + beta q_i (p = (I + s K) z, so q = (I + s K) d);
    returns the term d_i . q_i."""
    d[i, 0] = z[i, 0] + beta * d[i, 0]
    d[i, 1] = z[i, 1] + beta * d[i, 1]
    d[i, 2] = z[i, 2] + beta * d[i, 2]
    q[i, 0] = px + beta * q[i, 0]
    q[i, 1] = py + beta * q[i, 1]
    q[i, 2] = pz + beta * q[i, 2]
    return d[i, 0] * q[i, 0] + d[i, 1] * q[i, 1] + d[i, 2] * q[i, 2]


@shared
def update_row(x, r, z, d, q, i, alpha, minv):
    """x_i += alpha d_i, r_i -= alpha q_i, z_i = M_i r_i; returns the terms (r.z, r.r)."""
    for a in range(3):
        x[i, a] += alpha * d[i, a]
        r[i, a] -= alpha * q[i, a]
    zx, zy, zw = block_jacobi(minv, i, r[i, 0], r[i, 1], r[i, 2])
    z[i, 0] = zx
    z[i, 1] = zy
    z[i, 2] = zw
    return r[i, 0] * zx + r[i, 1] * zy + r[i, 2] * zw, r[i, 0] * r[i, 0] + r[i, 1] * r[i, 1] + r[i, 2] * r[i, 2]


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
