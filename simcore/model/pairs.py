"""The pair formulas of the model, in kernel units (see :mod:`simcore.model.units`).

Each function is one formula of docs/MODEL.md, written once and compiled for
both backends: the CPU loops call the njit dispatchers, the CUDA kernels
compile ``fn.py_func`` as device functions. Arguments are scalars (a
particle's components are passed one by one) so that the same code runs on
both targets; ``c`` is the run's :class:`simcore.model.units.Consts`.

The CPU loops call them inside element-wise loops over a neighbour row that
LLVM vectorises (simcore/backends/cpu/kernels.py): a formula that such a loop calls
has no data-dependent control flow other than ``x if cond else y`` (a
select) and no call that LLVM cannot vectorise. The one such call, the
contact exponential, is a formula of its own (:func:`contact_exp`), which
the CPU evaluates in the scalar gather loop and passes to
:func:`pair_force_e`.
"""

import math

from ..jit import shared


@shared
def periodic_fold(d, c):
    """Fold a periodic difference ``d`` in (-h, h) into [-h/2, h/2] [a].

    Exact and antisymmetric: folding -d gives exactly -(folded d), so a pair
    seen from both sides has exactly opposite separations.
    """
    hh = c.h * c.half
    return d - c.h if d > hh else (d + c.h if d < -hh else d)


@shared
def separation(xi, yi, zi, xj, yj, zj, c):
    """r = r_i - r_j with the minimum image in x and z (walls in y) [a]."""
    return (periodic_fold(xi - xj, c), yi - yj, periodic_fold(zi - zj, c))


@shared
def in_contact(xi, yi, zi, xj, yj, zj, c):
    """True when particles i and j are connected: r_ij < contact (minimum image) [a].

    Called with the float64 constants, so that contacts are counted from the
    float64 positions in every precision, on both backends.
    """
    dx, dy, dz = separation(xi, yi, zi, xj, yj, zj, c)
    return dx * dx + dy * dy + dz * dz < c.contact2


@shared
def wrap(x, c):
    """Map a periodic coordinate in [-h, 2h) back into [0, h) [a].

    A particle moves far less than a box side per step; a larger jump is a
    blow-up that the run's finiteness and overlap guards report.
    """
    if x >= c.h:
        x = x - c.h
    elif x < c.zero:
        x = x + c.h
        if x >= c.h:  # -tiny + h rounds to h
            x = c.zero
    return x


@shared
def unit_separation(dx, dy, dz, c):
    """(u_x, u_y, u_z, 1/r, r^2) of the separation (dx, dy, dz) [a]: u = r_hat_ij, 1/r [1/a], r^2 [a^2].

    Zeros for u and 1/r when r >= R_c (or r^2 is NaN), so that every term of
    a pair beyond the cutoff is an exact zero; r^2 is returned as it is.
    """
    r2 = dx * dx + dy * dy + dz * dz
    ok = r2 < c.rc2
    inv_r = c.one / math.sqrt(r2 if ok else c.one)
    return (dx * inv_r if ok else c.zero, dy * inv_r if ok else c.zero, dz * inv_r if ok else c.zero,
            inv_r if ok else c.zero, r2)


@shared
def dipole_field(mjx, mjy, mjz, ux, uy, uz, inv_r, c):
    """Field of dipole m_j at r_i, without the prefactor beta.

    ``(3 (m_j . u) u - m_j) / r^3`` with u = r_hat_ij. In SI the field is
    ``beta`` times this in units of H0, beta = chi_eff / 3 (Eq. 4).
    """
    inv_r3 = inv_r * inv_r * inv_r
    t = c.three * (mjx * ux + mjy * uy + mjz * uz)
    return ((t * ux - mjx) * inv_r3, (t * uy - mjy) * inv_r3, (t * uz - mjz) * inv_r3)


@shared
def moment_from_field(hx, hy, hz, c):
    """The moment closed from the field at a particle (Eq. 12): m = y + beta h [m0].

    (h_x, h_y, h_z): the dipole field at the particle without the prefactor
    beta (:func:`dipole_field` summed, plus any held far field), in kernel
    units; y is the applied field's direction.
    """
    return c.beta * hx, c.one + c.beta * hy, c.beta * hz


@shared
def far_pair(inv_r, ir_split):
    """Whether a pair at 1/r = ``inv_r`` [1/a] is far in the multirate split: r >= r_split, 1/r <= ``ir_split``.

    A pair beyond R_c has 1/r = 0 (:func:`unit_separation`) and counts as far, so
    that the far sums add its exact zeros; 1/r is never NaN there.
    """
    return inv_r <= ir_split


@shared
def contact_exp(inv_r, rep_inv_r, c):
    """The contact exponential exp(k - k r / 2) at r = 1 / ``inv_r`` [a], or 0 where 1/r <= ``rep_inv_r``.

    ``rep_inv_r`` (:func:`simcore.model.units.repulsion_inv_range`): beyond that
    range the term is below the rounding of the dipole force and is dropped
    (0 is what exp(-inf) gives, so the force is the same bits as with r = inf).
    """
    return math.exp(c.k - c.k_half * (c.one / inv_r)) if inv_r > rep_inv_r else c.zero


@shared
def pair_force_e(mix, miy, miz, mjx, mjy, mjz, ux, uy, uz, inv_r, e, c):
    """:func:`pair_force` with the contact exponential ``e`` = exp(k - k r / 2) given [F_u].

    No call and no branch: the form the CPU's element-wise force loops vectorise.
    With u = 0 and 1/r = 0 (a pair beyond R_c) and e = 0 every component is an exact zero.
    """
    mi_u = mix * ux + miy * uy + miz * uz
    mj_u = mjx * ux + mjy * uy + mjz * uz
    mi_mj = mix * mjx + miy * mjy + miz * mjz
    inv_r2 = inv_r * inv_r
    inv_r4 = inv_r2 * inv_r2
    radial = (mi_mj - c.five * mi_u * mj_u) * inv_r4 + c.q * mi_mj * e
    return (
        (mi_u * mjx + mj_u * mix) * inv_r4 + radial * ux,
        (mi_u * mjy + mj_u * miy) * inv_r4 + radial * uy,
        (mi_u * mjz + mj_u * miz) * inv_r4 + radial * uz,
    )


@shared
def pair_force(mix, miy, miz, mjx, mjy, mjz, ux, uy, uz, r, inv_r, c):
    """Force on particle i from j: dipole force (Eq. 6) plus contact repulsion.

    ``F = [(m_i.u) m_j + (m_j.u) m_i + (m_i.m_j) u - 5 (m_i.u)(m_j.u) u] / r^4
        + q (m_i.m_j) exp(k - k r / 2) u``  [F_u], u = r_hat_ij, r [a].
    Swapping i and j with u -> -u gives exactly the opposite force.
    """
    return pair_force_e(mix, miy, miz, mjx, mjy, mjz, ux, uy, uz, inv_r, math.exp(c.k - c.k_half * r), c)


@shared
def pair_energy(mix, miy, miz, mjx, mjy, mjz, ux, uy, uz, r, inv_r, c):
    """Potential energy of a fixed-dipole pair [F_u a] (for tests and diagnostics).

    ``U = [m_i.m_j - 3 (m_i.u)(m_j.u)] / (3 r^3) + (2/k) q (m_i.m_j) exp(k - k r / 2)``;
    ``-dU/dr_i`` is :func:`pair_force` when the moments do not depend on r.
    """
    mi_u = mix * ux + miy * uy + miz * uz
    mj_u = mjx * ux + mjy * uy + mjz * uz
    mi_mj = mix * mjx + miy * mjy + miz * mjz
    inv_r3 = inv_r * inv_r * inv_r
    return (mi_mj - c.three * mi_u * mj_u) * inv_r3 / c.three + c.two / c.k * c.q * mi_mj * math.exp(
        c.k - c.k_half * r
    )


@shared
def contact_stiffness(mi_mj, r, c):
    """The contact repulsion's stiffness along the pair axis, kappa = -dF_r/dr [F_u / a], at r [a].

    ``kappa = (k/2) q (m_i.m_j) exp(k - k r / 2)``, the derivative of the radial
    repulsion q (m_i.m_j) exp(k - k r / 2) of :func:`pair_force`, with the moments
    held; 0 where m_i.m_j <= 0, so that the implicit stage's matrix
    I + gamma dt sum kappa u u^T stays symmetric positive definite
    (:mod:`simcore.model.motion`, time_scheme rosenbrock).
    """
    kappa = c.k_half * c.q * mi_mj * math.exp(c.k - c.k_half * r)
    return kappa if kappa > c.zero else c.zero
