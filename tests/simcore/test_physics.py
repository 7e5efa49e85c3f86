"""Pair physics against analytic references (docs/MODEL.md)."""

import numpy as np
import pytest

from helpers import backend_for, first_evaluation, random_positions
from simcore.backends.cpu import kernels
from simcore.model.params import make_params
from simcore.testing import rel_err
from simcore.model.units import Scales

DILUTE = {"N": 2, "phi": 0.001}  # a 2-particle box wider than 2 R_c


def two_sphere_moments(direction, sweeps):
    """Moments [m0] of two touching spheres, centres 2a apart along ``direction``."""
    h = make_params(DILUTE).h / 3.5e-6
    c0 = np.array([h / 2, h / 2, h / 2])
    d = np.asarray(direction, float)
    pos = np.stack([c0 - d, c0 + d])
    be = backend_for(pos, dipole_iterations=sweeps, **DILUTE)
    return first_evaluation(be)[0]


def test_two_spheres_along_field_converge_to_analytic():
    # field of the partner at contact along y: 2 m / (4 pi (2a)^3) = m chi_eff / (12 C_p)
    # => m = C_p H0 / (1 - chi_eff/12)
    p = make_params(DILUTE)
    m = two_sphere_moments([0, 1, 0], 200)
    expect = 1.0 / (1.0 - p.chi_eff / 12.0)
    assert expect == pytest.approx(1.332668, abs=1e-6)
    np.testing.assert_allclose(m[:, 1], expect, rtol=1e-9)
    np.testing.assert_allclose(m[:, [0, 2]], 0.0, atol=1e-12)


def test_two_spheres_across_field_converge_to_analytic():
    # across the field the partner's field is -m / (4 pi (2a)^3) => m = C_p H0 / (1 + chi_eff/24)
    p = make_params(DILUTE)
    m = two_sphere_moments([1, 0, 0], 200)
    expect = 1.0 / (1.0 + p.chi_eff / 24.0)
    assert expect == pytest.approx(0.889037, abs=1e-6)
    np.testing.assert_allclose(m[:, 1], expect, rtol=1e-9)


def test_attraction_gain_of_mutual_dipoles():
    # head-to-tail force scales with m^2: 1.332668^2 = 1.7760 (paper: 16/9 for chi -> infinity)
    m = two_sphere_moments([0, 1, 0], 200)
    assert m[0, 1] ** 2 == pytest.approx(1.7760, abs=1e-4)


def test_fixed_model_moment_is_Cp_H0():
    p = make_params({})
    ds_m = two_sphere_moments([0, 1, 0], 0)  # zero sweeps: the fixed moment
    assert Scales(p).moment == pytest.approx(5.3798e-11, rel=1e-4)
    np.testing.assert_array_equal(ds_m, [[0, 1, 0], [0, 1, 0]])


def test_aligned_pair_rests_at_contact():
    # Q_ij (contact) equals the head-to-tail attraction at r = 2a, so the fixed-dipole
    # pair force vanishes there: [2 m^2 - 5 m^2 + m^2 ... ] / r^4 -> -2/16 + 1/8 = 0
    h = make_params(DILUTE).h / 3.5e-6
    pos = np.array([[h / 2, h / 2 - 1, h / 2], [h / 2, h / 2 + 1, h / 2]])
    be = backend_for(pos, dipole_model="fixed", **DILUTE)
    _, f = first_evaluation(be)
    assert np.abs(f).max() < 1e-14
    # paper_eq15: 4 pi times stronger repulsion pushes the pair apart
    be = backend_for(pos, dipole_model="fixed", repulsion_Q="paper_eq15", **DILUTE)
    _, f = first_evaluation(be)
    assert f[1, 1] > 0 and f[0, 1] < 0


def test_pair_force_in_SI_matches_formula():
    # one pair across the field at r = 3a, fixed moments: F = 3 mu_f m0^2 / (4 pi r^4) * (+1) x_hat
    p = make_params(DILUTE)
    h = p.h / p.a
    pos = np.array([[h / 2, h / 2, h / 2], [h / 2 + 3, h / 2, h / 2]])
    be = backend_for(pos, dipole_model="fixed", **DILUTE)
    _, f = first_evaluation(be)
    r = 3 * p.a
    magnetic = 3 * p.mu_f * p.m0**2 / (4 * np.pi * r**4)  # side by side: repulsive, on 0 along -x
    contact = 3 * p.mu_f * p.m0**2 / (32 * np.pi * p.a**4) * np.exp(-p.k_rep * (r / (2 * p.a) - 1))
    f_si = f * Scales(p).force
    assert f_si[0, 0] == pytest.approx(-(magnetic + contact), rel=1e-12)
    assert f_si[1, 0] == pytest.approx(magnetic + contact, rel=1e-12)


@pytest.mark.parametrize("model", ["fixed", "mutual"])
def test_newtons_third_law(model):
    p = make_params({"N": 400, "dipole_model": model})
    pos = random_positions(p, seed=3)
    be = backend_for(pos, N=400, dipole_model=model)
    _, f = first_evaluation(be)
    total = f.sum(axis=0)
    assert np.abs(total).max() < 1e-12 * np.abs(f).sum()


def test_force_is_minus_energy_gradient():
    # fixed dipoles: F_i = -dU/dr_i, checked by central differences
    p = make_params({"N": 300, "dipole_model": "fixed"})
    pos = random_positions(p, seed=1)
    be = backend_for(pos, N=300, dipole_model="fixed")
    _, f = first_evaluation(be)
    f = f.copy()
    eps = 1e-6
    for i, ax in [(0, 0), (17, 1), (123, 2)]:
        e = []
        for s in (+1, -1):
            q = pos.copy()
            q[i, ax] += s * eps
            b = backend_for(q, N=300, dipole_model="fixed")
            b.begin_step()
            e.append(kernels.pair_energies(b.pos, b.cold, b.nl.start, b.nl.index, b.c))
        assert -(e[0] - e[1]) / (2 * eps) == pytest.approx(f[i, ax], rel=1e-5, abs=1e-9)


def test_float32_forces_match_float64():
    # Same state in both precisions. Measured: 1.5e-5 (forces) and 8e-7 (moments) of the
    # largest value. Tolerances 1e-4 and 1e-5: float32 rounds positions to 6e-8 relative
    # (~2e-6 a at h ~ 28 a), and the contact repulsion exp(-k r / 2) turns a position
    # error dr into a relative force error k dr / 2 ~ 2e-5.
    p = make_params({"N": 1380})
    pos = random_positions(p)
    f64 = first_evaluation(backend_for(pos, N=1380))[1].copy()
    b64 = backend_for(pos, N=1380)
    m64 = first_evaluation(b64)[0].copy()
    b32 = backend_for(pos, np.float32, N=1380)
    m32, f32 = first_evaluation(b32)
    assert b32.dtype == np.float32 and b32.force[0].dtype == np.float32  # computed in float32
    assert np.array_equal(f32, f32.astype(np.float32))  # and returned exactly, as float64
    assert rel_err(f32, f64) < 1e-4
    assert rel_err(m32, m64) < 1e-5


@pytest.mark.parametrize("cfg", [
    {"dipole_model": "mutual", "dipole_iterations": 3},
    {"dipole_model": "mutual", "dipole_iterations": 1},
    {"dipole_model": "fixed"},
    {"dipole_model": "mutual", "repulsion_Q": "paper_eq15", "cutoff": 5.0},
])
def test_kernels_match_brute_force_reference(cfg):
    # float64: the list/scaled-unit path against the all-pairs SI reference to 1e-12
    import reference

    p = make_params({"N": 300, **cfg})
    pos = random_positions(p, seed=11)
    be = backend_for(pos, N=300, **cfg)
    m, f = first_evaluation(be)
    s = Scales(p)
    m_ref = reference.moments(p, pos * p.a, p.dipole_iterations)
    f_ref = reference.forces(p, pos * p.a, m_ref)
    assert rel_err(m * s.moment, m_ref) < 1e-12
    assert rel_err(f * s.force, f_ref) < 1e-11


def test_warm_start_continues_from_the_last_moments():
    import reference

    p = make_params({"N": 300, "moment_init": "warm", "dipole_iterations": 2})
    pos = random_positions(p, seed=2)
    be = backend_for(pos, N=300, moment_init="warm", dipole_iterations=2)
    m1 = first_evaluation(be)[0].copy()   # first evaluation: cold
    m2 = first_evaluation(be)[0].copy()   # second, same positions: 2 more sweeps from m1
    s = Scales(p)
    np.testing.assert_allclose(m1 * s.moment, reference.moments(p, pos * p.a, 2), rtol=1e-12, atol=1e-24)
    np.testing.assert_allclose(m2 * s.moment, reference.moments(p, pos * p.a, 4), rtol=1e-11, atol=1e-24)


def test_repulsion_cutoff_changes_forces_below_1e6():
    # each dropped pair term is < e^-16.1 = 1e-7 of Q (k = 20, r > 3.61a); summed over a
    # particle's neighbours the change measured 1.06e-7 of the largest force
    p = make_params({"N": 300})
    pos = random_positions(p, seed=5)
    f_full = first_evaluation(backend_for(pos, N=300, repulsion_cutoff=8.0))[1].copy()
    f_cut = first_evaluation(backend_for(pos, N=300, repulsion_cutoff=3.61))[1]
    assert 0 < rel_err(f_cut, f_full) < 1e-6


def test_default_repulsion_range_is_below_float64_rounding():
    # default: the exponential is dropped where it is < 2.2e-16 of Q (r > 5.61a at k = 20)
    from simcore.model.units import repulsion_inv_range

    p = make_params({"N": 300})
    assert 1 / repulsion_inv_range(p, np.float64) == pytest.approx(2 * (1 + 36.04365 / 20), rel=1e-6)
    assert 1 / repulsion_inv_range(p, np.float32) == pytest.approx(2 * (1 + 15.9424 / 20), rel=1e-6)
    assert repulsion_inv_range(make_params({"N": 300, "repulsion_cutoff": 8.0}), np.float64) == 0.0
    pos = random_positions(p, seed=5)
    f_full = first_evaluation(backend_for(pos, N=300, repulsion_cutoff=8.0))[1].copy()
    f_auto = first_evaluation(backend_for(pos, N=300))[1]
    assert rel_err(f_auto, f_full) < 1e-14
