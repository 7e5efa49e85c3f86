"""The ideal chain lattice (simcore.measure.analysis.chain_lattice_stress) against analytic limits
derived here in SI from docs/MODEL.md, independent of simcore.model.pairs and the kernel units:

* an isolated chain of fixed dipoles: the force on its top sphere is a sum over the
  spheres below it, sum_s 1/s^4, which tends to zeta(4) = pi^4/90 for a long chain;
  the force its upper half exerts across the middle counts s straddling pairs per
  separation s: sum_s s/s^4, the zeta(3) of the classical point-dipole stress;
* two touching spheres with converged mutual moments: the pair's 3x3 system solved
  by hand (eigenvalues 2 and -1 of 3 u u - I), m/m0 = 1/(1 - chi_eff/12) along the field;
* the lattice's point symmetry: the top- and bottom-plate stresses are equal;
* the classical prefactor (9/8) zeta(3) max g against a brute-force maximum.

Tolerances: float64 throughout; 1e-12 relative where the same finite sums are
compared, the stated tail bound where a zeta limit is.
"""

import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from simcore.measure.analysis import ChainLattice, chain_lattice_stress, point_dipole_prefactor, point_dipole_stress
from simcore.model.params import make_params

ZETA3 = sum(1.0 / s**3 for s in range(1, 200001)) + 1.0 / (2 * 200000.0**2)  # + the tail's integral
ZETA4 = math.pi**4 / 90.0

# an isolated chain: phi so small that the next chain (d ~ 46a) stays beyond R_c = 30a;
# sheared, the nearest sphere of the next chain is d / sqrt(1 + strain^2) away
SPARSE = {"N": 2000, "phi": 0.001, "cutoff": 30.0, "dipole_model": "fixed"}


def dipole_force_x(p, m_top, m_low, u, r):
    """x-force on the upper sphere (Eq. 6, SI): 3 mu_f/(4 pi r^4) [(mi.u) mj + (mj.u) mi + (mi.mj) u - 5 (mi.u)(mj.u) u]."""
    mi_u, mj_u, mi_mj = m_top @ u, m_low @ u, m_top @ m_low
    f = 3.0 * p.mu_f / (4.0 * math.pi * r**4) * (mi_u * m_low + mj_u * m_top + mi_mj * u - 5.0 * mi_u * mj_u * u)
    return f[0]


def repulsion_x(p, m_top, m_low, u, r):
    """x of the contact repulsion (Eqs. 14, 15, contact Q): 3 mu_f (mi.mj)/(32 pi a^4) exp(-k (r/2a - 1)) u."""
    q = 3.0 * p.mu_f * (m_top @ m_low) / (32.0 * math.pi * p.a**4)
    return q * math.exp(-p.k_rep * (r / (2.0 * p.a) - 1.0)) * u[0]


@pytest.mark.parametrize("strain", [0.1, 0.35, 0.7])
def test_isolated_fixed_chain_top_sphere(strain):
    p = make_params(SPARSE)
    lat = ChainLattice(p, n_per_chain=60, spacing=2.0 * p.a)
    assert lat.d / math.sqrt(1.0 + strain**2) > p.cutoff * p.a  # no other chain inside R_c
    theta = math.atan(strain)
    u = np.array([math.sin(theta), math.cos(theta), 0.0])  # from a lower sphere to the top one
    r1 = 2.0 * p.a * math.sqrt(1.0 + strain**2)
    m = np.array([0.0, p.m0, 0.0])
    fx = 0.0
    for s in range(1, lat.n):
        if s * r1 < p.cutoff * p.a:
            fx += dipole_force_x(p, m, m, u, s * r1) + repulsion_x(p, m, m, u, s * r1)
    want = -fx / lat.d**2
    assert lat.stress(strain) == pytest.approx(want, rel=1e-12)
    # the zeta(4) limit: every dipole term is the nearest one over s^4; the sum stops at
    # S = floor(R_c / r1), short of zeta(4) by less than 1/(3 S^3); repulsion beyond s = 1 < 1e-9
    S = math.floor(p.cutoff * p.a / r1)
    nearest = dipole_force_x(p, m, m, u, r1)
    limit = -(nearest * ZETA4 + repulsion_x(p, m, m, u, r1)) / lat.d**2
    assert lat.stress(strain) == pytest.approx(limit, rel=1.5 * abs(nearest) / (3 * S**3) / abs(limit * lat.d**2) + 1e-9)
    top, bottom = lat.stresses(strain)
    assert bottom == pytest.approx(top, rel=1e-12)


def test_isolated_fixed_chain_transmits_the_zeta3_sum():
    """The force the upper half of a long chain feels from the lower half: s straddling pairs
    at separation s r1 for s < S, so sum_s s F_x(s r1): zeta(3)'s sum, truncated by R_c."""
    p = make_params(SPARSE)
    lat = ChainLattice(p, n_per_chain=60, spacing=2.0 * p.a)
    strain = 0.39
    assert lat.d / math.sqrt(1.0 + strain**2) > p.cutoff * p.a
    f = lat.forces(strain)
    upper = f[30:, 0].sum()  # spheres 30..59; the pairs inside the upper half cancel (Newton's third law)
    theta = math.atan(strain)
    u = np.array([math.sin(theta), math.cos(theta), 0.0])
    r1 = 2.0 * p.a * math.sqrt(1.0 + strain**2)
    m = np.array([0.0, p.m0, 0.0])
    S = math.floor(p.cutoff * p.a / r1)
    assert S < 30  # every separation inside R_c straddles the middle s times
    want = sum(s * (dipole_force_x(p, m, m, u, s * r1) + repulsion_x(p, m, m, u, s * r1)) for s in range(1, S + 1))
    assert upper == pytest.approx(want, rel=1e-12)
    dipole_limit = dipole_force_x(p, m, m, u, r1) * ZETA3  # an infinite chain, all pairs
    tail = abs(dipole_force_x(p, m, m, u, r1)) / S  # sum_{s > S} s^-3 < 1/(2 S^2) < 1/S
    assert abs(want - repulsion_x(p, m, m, u, r1) - dipole_limit) < tail


@pytest.mark.parametrize("strain", [0.0, 0.25, 0.6])
def test_two_touching_spheres_mutual(strain):
    p = make_params({"N": 2000, "phi": 0.001, "cutoff": 8.0, "dipole_model": "mutual"})
    lat = ChainLattice(p, n_per_chain=2, spacing=2.0 * p.a)
    assert lat.d > p.cutoff * p.a
    theta = math.atan(strain)
    u = np.array([math.sin(theta), math.cos(theta), 0.0])
    r = 2.0 * p.a * math.sqrt(1.0 + strain**2)
    # m = m0 y + C_p T m, T = (3 u u - I)/(4 pi r^3): eigenvalue 2/(4 pi r^3) along u, -1/(4 pi r^3) across;
    # C_p/(4 pi r^3) = chi_eff a^3 / (3 r^3)
    e = p.chi_eff * p.a**3 / (3.0 * r**3)
    y = np.array([0.0, 1.0, 0.0])
    along = (y @ u) * u
    m = p.m0 * (along / (1.0 - 2.0 * e) + (y - along) / (1.0 + e))
    np.testing.assert_allclose(lat.moments(strain) * p.m0, np.tile(m, (2, 1)), rtol=1e-12, atol=1e-12 * p.m0)
    if strain == 0.0:
        assert m[1] / p.m0 == pytest.approx(1.0 / (1.0 - p.chi_eff / 12.0), rel=1e-14)
        assert m[1] / p.m0 == pytest.approx(1.332668, abs=5e-7)  # docs/MODEL.md
    fx = dipole_force_x(p, m, m, u, r) + repulsion_x(p, m, m, u, r)
    assert lat.stress(strain) == pytest.approx(-fx / lat.d**2, rel=1e-12, abs=1e-12)


def study_fixed():
    with open(Path(__file__).resolve().parents[2] / "config" / "config.yaml") as fh:
        return yaml.safe_load(fh)["fixed"]


def test_study_lattice_symmetry_and_maximum():
    cfg = dict(study_fixed(), N=1380)
    lat = ChainLattice(cfg)
    assert lat.n == 14 and lat.b == 2.0 * lat.p.a and abs(lat.gap - lat.p.h) < lat.p.a
    p = lat.p
    assert lat.n * p.V_p / (lat.d**2 * lat.gap) == pytest.approx(p.phi, rel=1e-12)  # the study's phi
    assert abs(lat.stress(0.0)) < 1e-9  # no tilt, no shear stress
    for strain in (0.2, 0.5):
        top, bottom = lat.stresses(strain)
        assert bottom == pytest.approx(top, rel=1e-9)
    res = chain_lattice_stress(cfg, strains=np.linspace(0.0, 1.0, 51))
    assert 0.0 < res["strain_at_max"] < 1.0
    assert res["stress_max"] >= res["stress"].max() - 1e-9  # refined value never below the grid's
    assert res["stress_max"] == pytest.approx(lat.stress(res["strain_at_max"]), rel=1e-12)
    negative = np.nonzero((res["stress"] < 0) & (res["strains"] > 0))[0]
    assert len(negative) and res["strains"][negative[0]] > res["strain_at_max"]  # the first lobe


def test_point_dipole_prefactor_brute_force():
    theta = np.linspace(0.0, 0.5 * math.pi, 2_000_001)
    g = np.cos(theta) ** 4 * np.sin(theta) * (5.0 * np.cos(theta) ** 2 - 1.0)
    assert point_dipole_prefactor() == pytest.approx(9.0 / 8.0 * ZETA3 * g.max(), rel=1e-9)
    # the formula from its parts: chains per area 2 a phi / V_p, nearest-neighbour force at contact
    # 3 mu_f m^2 / (4 pi (2a)^4) with m = 4 pi a^3 beta H0, times zeta(3) g(theta)
    p = make_params(study_fixed())
    beta = p.chi_eff / 3.0
    m = 4.0 * math.pi * p.a**3 * beta * p.H0
    assert m == pytest.approx(p.m0, rel=1e-12)
    f_contact = 3.0 * p.mu_f * m**2 / (4.0 * math.pi * (2.0 * p.a) ** 4)
    want = 2.0 * p.a * p.phi / p.V_p * f_contact * ZETA3 * g.max()
    assert point_dipole_stress(p) == pytest.approx(want, rel=1e-9)
