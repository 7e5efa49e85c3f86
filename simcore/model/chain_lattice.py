"""The shear stress of an ideal lattice of straight chains, and the point-dipole scaling.

The lattice: straight, single-width chains of n = round(h / 2a) touching
spheres along the field (y), spacing b = 2a, spanning a gap H = 2an (within
a of the study's h) from y = a to y = H - a, the bottom sphere pinned to the
bottom wall and the top one to the top wall, on a square lattice in the x-z
plane with the chain spacing d that gives the study's volume fraction,
phi = n V_p / (d^2 H). Affine shear by the strain gamma moves every sphere
to x = gamma y, so each chain tilts by theta = arctan(gamma) and its spheres
separate to b sqrt(1 + gamma^2). The moments are the model's mutual ones,
converged: every chain is the same, so the 3n unknowns m_k solve

    (I - C_p sum_{j, images} T(r_kj)) m = C_p H0 y,

T(r) = (3 r_hat r_hat - I) / (4 pi r^3), over every sphere of every chain
within R_c (or the fixed ones, m_k = C_p H0 y). The top-plate stress is the
model's measurement, tau = -F_x(top sphere) / d^2, with the dipole force
(Eq. 6) and the contact repulsion (Eqs. 14, 15) of :mod:`simcore.model.pairs` from
every sphere within R_c; tau_bottom = +F_x(bottom sphere) / d^2 equals it by
the lattice's point symmetry. The lattice's yield stress is tau's first
maximum over the strain (:func:`chain_lattice_stress`). Nothing relaxes: the
spheres do not move off the affine positions, so this bounds what straight
chains at this phi and H0 can carry, for the model's forces.

The classical point-dipole scaling (:func:`point_dipole_stress`): infinite
chains of fixed point dipoles m = 4 pi a^3 beta H0 (beta = chi_eff / 3),
every pair along the chain, no repulsion, tilted affinely. The force one
half of a chain exerts on the other across a plane y = const sums the pairs
that straddle it, s pairs at separation s r for each s, so it carries
sum_s s / s^4 = zeta(3); per chain area d^2 = V_p / (2 a phi):

    tau(theta) = (9/8) zeta(3) beta^2 phi mu_f H0^2 g(theta),
    g(theta) = cos^4(theta) sin(theta) (5 cos^2(theta) - 1),

dg/dtheta = cos^3 (35 cos^4 - 35 cos^2 + 4) vanishes at
cos^2(theta) = (35 + sqrt(665)) / 70 (theta = 0.3712, strain tan(theta) =
0.3893), where g = 0.914269: tau_max = 1.23638 beta^2 phi mu_f H0^2.

Both follow the run's ``force_convention``: under ``paper`` every force,
and so every stress here, is 4 pi larger (the lattice through the force
unit of :class:`simcore.model.units.Scales`, the scaling by
:attr:`simcore.model.params.Params.force_factor`); the moments are the same.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import cpu_func, cpu_inline
from .pairs import dipole_field, pair_force
from .params import Params, make_params
from .units import Scales, make_consts

ZETA3 = 1.2020569031595942


@cpu_inline
def _image_separation(pos, k, j, offsets, o):
    """r = pos[k] - (pos[j] + offsets[o]) [a] and r^2: sphere k from image o of sphere j."""
    rx = pos[k, 0] - pos[j, 0] - offsets[o, 0]
    ry = pos[k, 1] - pos[j, 1] - offsets[o, 1]
    rz = pos[k, 2] - pos[j, 2] - offsets[o, 2]
    return rx, ry, rz, rx * rx + ry * ry + rz * rz


@cpu_func
def _moment_matrix(pos, offsets, c):
    """sum over images of the dipole-field blocks: M (3n, 3n), field at k = sum_j M_kj m_j [m0/a^3]."""
    n = pos.shape[0]
    M = np.zeros((3 * n, 3 * n))
    for k in range(n):
        for j in range(n):
            for o in range(offsets.shape[0]):
                rx, ry, rz, r2 = _image_separation(pos, k, j, offsets, o)
                if r2 == 0.0 or r2 >= c.rc2:
                    continue
                inv_r = 1.0 / math.sqrt(r2)
                for col in range(3):
                    fx, fy, fz = dipole_field(1.0 if col == 0 else 0.0, 1.0 if col == 1 else 0.0,
                                              1.0 if col == 2 else 0.0, rx * inv_r, ry * inv_r, rz * inv_r,
                                              inv_r, c)
                    M[3 * k, 3 * j + col] += fx
                    M[3 * k + 1, 3 * j + col] += fy
                    M[3 * k + 2, 3 * j + col] += fz
    return M


@cpu_func
def _force_on(k, pos, m, offsets, c):
    """Force (3,) [F_u] on sphere k of the chain at the origin from every sphere within R_c."""
    f = np.zeros(3)
    for j in range(pos.shape[0]):
        for o in range(offsets.shape[0]):
            rx, ry, rz, r2 = _image_separation(pos, k, j, offsets, o)
            if r2 == 0.0 or r2 >= c.rc2:
                continue
            r = math.sqrt(r2)
            inv_r = 1.0 / r
            fx, fy, fz = pair_force(m[k, 0], m[k, 1], m[k, 2], m[j, 0], m[j, 1], m[j, 2],
                                    rx * inv_r, ry * inv_r, rz * inv_r, r, inv_r, c)
            f[0] += fx
            f[1] += fy
            f[2] += fz
    return f


class ChainLattice:
    """The ideal chain lattice of run parameters ``config`` (a mapping or :class:`Params`).

    ``n_per_chain`` overrides n = round(h / 2a) and ``spacing`` [m] the
    sphere spacing b = 2a (touching); the chain spans the gap
    H = (n - 1) b + 2a (= 2an, within a of h), and d follows from
    phi = n V_p / (d^2 H).
    ``dipole_model`` (mutual or fixed) overrides the config's. Attributes in
    SI: ``n``, ``b`` [m], ``d`` [m] (chain spacing), ``gap`` [m].
    """

    def __init__(self, config, n_per_chain=None, dipole_model=None, spacing=None):
        p = config if isinstance(config, Params) else make_params(config)
        self.p = p
        self.dipole_model = dipole_model or p.dipole_model
        if self.dipole_model not in ("mutual", "fixed"):
            raise ValueError(f"dipole_model: unknown {self.dipole_model!r} (mutual or fixed)")
        n = int(n_per_chain) if n_per_chain is not None else int(round(p.h / (2.0 * p.a)))
        if n < 2:
            raise ValueError(f"n_per_chain: a chain needs 2 or more spheres, got {n}")
        self.n = n
        self.b = 2.0 * p.a if spacing is None else float(spacing)
        if self.b < 2.0 * p.a * (1.0 - 1e-12):
            raise ValueError(f"spacing: spheres overlap at b = {self.b:g} m < 2a")
        self.gap = (n - 1) * self.b + 2.0 * p.a
        self.d = math.sqrt(n * p.V_p / (p.phi * self.gap))
        self.c = make_consts(p, np.float64)
        d_a = self.d / p.a
        reach = int(math.ceil(p.cutoff / d_a))
        grid = np.arange(-reach, reach + 1) * d_a
        ox, oz = np.meshgrid(grid, grid, indexing="ij")
        self.offsets = np.stack([ox.ravel(), np.zeros(ox.size), oz.ravel()], axis=1)  # image chains [a]

    def positions(self, strain):
        """Sphere centres (n, 3) [a] of the chain at the origin, sheared affinely: x = strain y."""
        y = (self.p.a + self.b * np.arange(self.n)) / self.p.a
        return np.stack([strain * y, y, np.zeros(self.n)], axis=1)

    def moments(self, strain):
        """Moments (n, 3) [m0]: converged mutual ones (a direct solve), or fixed (0, 1, 0)."""
        if self.dipole_model == "fixed":
            return np.tile([0.0, 1.0, 0.0], (self.n, 1))
        M = _moment_matrix(self.positions(strain), self.offsets, self.c)
        rhs = np.tile([0.0, 1.0, 0.0], self.n)
        return np.linalg.solve(np.eye(3 * self.n) - self.c.beta * M, rhs).reshape(self.n, 3)

    def forces(self, strain):
        """Force (n, 3) [N] on each sphere of a chain, from every sphere within R_c."""
        pos, m = self.positions(strain), self.moments(strain)
        f = np.array([_force_on(k, pos, m, self.offsets, self.c) for k in range(self.n)])
        return f * Scales(self.p).force

    def stresses(self, strain):
        """(tau_top, tau_bottom) [Pa] of the lattice at ``strain``."""
        pos, m = self.positions(strain), self.moments(strain)
        top = _force_on(self.n - 1, pos, m, self.offsets, self.c)
        bottom = _force_on(0, pos, m, self.offsets, self.c)
        area = (self.d / self.p.a) ** 2  # [a^2]
        s = Scales(self.p).stress
        return -top[0] / area * s, bottom[0] / area * s

    def stress(self, strain):
        """Top-plate shear stress tau [Pa] at ``strain``."""
        return self.stresses(strain)[0]


def chain_lattice_stress(config, strains=None, n_per_chain=None, dipole_model=None, spacing=None):
    """The yield stress of the ideal chain lattice: tau's first maximum over the strain.

    ``config``: run parameters (phi, H0, a, N through h, cutoff, k_rep,
    repulsion_Q, ...); ``strains``: the grid searched first (default 0 to 1
    by 0.01); the largest value before tau first turns negative is refined
    by golden-section search to 1e-6 in strain (tau has small jumps where
    pairs cross R_c, so the larger of the grid's and the refined value is
    kept). The first lobe, because beyond it the stress turns negative,
    and at the strain d / b every sphere sits above a
    sphere of the next chain: the affine lattice re-forms into new chains
    and tau rises again, which no real structure does. Returns a dict:
    ``stress_max`` [Pa], ``strain_at_max``, ``strains`` and ``stress`` [Pa]
    (the grid's curve), ``force_per_chain`` [N] (the plate force per chain
    at the maximum, stress_max d^2), ``chains_per_area`` [1/m^2] (1/d^2),
    ``n``, ``b`` [m], ``d`` [m], ``dipole_model``. ``n_per_chain``, ``dipole_model``, ``spacing``: as :class:`ChainLattice`.
    """
    lattice = ChainLattice(config, n_per_chain, dipole_model, spacing)
    grid = np.linspace(0.0, 1.0, 101) if strains is None else np.asarray(strains, np.float64)
    curve = np.array([lattice.stress(g) for g in grid])
    negative = np.nonzero((curve < 0) & (grid > 0))[0]
    end = int(negative[0]) if len(negative) else len(grid)
    i = int(np.argmax(curve[:max(end, 1)]))  # the largest value of the first positive lobe
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    x1, x2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    f1, f2 = lattice.stress(x1), lattice.stress(x2)
    while hi - lo > 1e-6:
        if f1 > f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - ratio * (hi - lo)
            f1 = lattice.stress(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + ratio * (hi - lo)
            f2 = lattice.stress(x2)
    best, value = (x1, f1) if f1 > f2 else (x2, f2)
    if curve[i] > value:  # the maximum sits on the grid's edge
        best, value = float(grid[i]), float(curve[i])
    return {"stress_max": float(value), "strain_at_max": float(best), "strains": grid, "stress": curve,
            "force_per_chain": float(value) * lattice.d**2, "chains_per_area": 1.0 / lattice.d**2,
            "n": lattice.n, "b": lattice.b, "d": lattice.d, "dipole_model": lattice.dipole_model}


POINT_DIPOLE_G_MAX_COS2 = (35.0 + math.sqrt(665.0)) / 70.0  # root of 35 c^4 - 35 c^2 + 4


def point_dipole_prefactor():
    """(9/8) zeta(3) max_theta g(theta), g = cos^4 sin (5 cos^2 - 1): 1.23638 (module docstring)."""
    c2 = POINT_DIPOLE_G_MAX_COS2
    g = c2 * c2 * math.sqrt(1.0 - c2) * (5.0 * c2 - 1.0)
    return 9.0 / 8.0 * ZETA3 * g


def point_dipole_stress(config):
    """Classical point-dipole yield stress [Pa]: f 1.23638 beta^2 phi mu_f H0^2, beta = chi_eff / 3,
    f = 1 (force_convention si) or 4 pi (paper)."""
    p = config if isinstance(config, Params) else make_params(config)
    beta = p.chi_eff / 3.0
    return p.force_factor * point_dipole_prefactor() * beta**2 * p.phi * p.mu_f * p.H0**2
