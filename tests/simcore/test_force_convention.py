"""force_convention: ``paper`` multiplies every magnetic and contact force by 4 pi
(docs/MODEL.md, "The force convention"), through the force unit of simcore.model.units.

Why ``paper`` at H0 is the dynamics of ``si`` at H0 sqrt(4 pi), exactly:

* The moments are linear in H0. Eq. 12's sweep m^{k+1} = C_p (H0 y + T(x) m^k)
  is linear in (H0, m^k), and it starts from m^0 = C_p H0 y (cold) or from the
  last moments (warm; by induction over the steps these scale with H0 too).
  So m_i(x; lambda H0) = lambda m_i(x; H0) at every sweep, for positions x.
  The force convention does not touch the moments.
* Every force is bilinear in the moments: the dipole force (Eq. 6) is
  3 mu_f / (4 pi r^4) times terms of the form (m_i.r) m_j, and the contact
  force is Q_ij exp(...) r with Q_ij proportional to m_i.m_j. Hence
  F^si(x; lambda H0) = lambda^2 F^si(x; H0), and with lambda^2 = 4 pi,
  F^si(x; sqrt(4 pi) H0) = 4 pi F^si(x; H0) = F^paper(x; H0).
* The motion depends on x only through the forces: v_i = shear_rate y_i x +
  F_i(x) / C_d (Eq. 18), the same for both, and the pinning rule is
  geometric. The initial state depends only on the geometry and the seed.
  So the trajectories x(t) are equal; the stresses are linear in the forces
  and equal too; the moments differ by sqrt(4 pi).

In kernel units the two runs are the same computation: m0 grows by
sqrt(4 pi), so the force unit F_u = f 3 mu_f m0^2 / (4 pi a^4) and the time
unit C_d a / F_u are the same, and every kernel constant agrees to rounding.
"""

import math

import numpy as np
import pytest

import reference
import simcore
from helpers import backend_for, first_evaluation, random_positions
from simcore.testing import rel_err
from simcore.model import timescales
from simcore.model.chain_lattice import ChainLattice, point_dipole_stress
from simcore.model.geometry import minimum_image
from simcore.model.params import ConfigError, make_params
from simcore.model.units import Scales, make_consts

FOUR_PI = 4.0 * math.pi
DT = 4.0e-7 / 13  # the quick study's dt over ceil(4 pi) (simcore.model.timescales.aligned_dt)
RUN = {"N": 300, "shear_rate": 500.0, "dt": DT, "t_end": 200 * DT, "metrics_every": 20,
       "snapshot_every": 100, "backend": "cpu"}
STRESSES = ("stress", "stress_bottom", "stress_bulk", "stress_normal")


@pytest.mark.parametrize("cfg", [
    {},                                                                         # the paper's method
    {"moment_init": "warm", "dipole_iterations": 1, "far_every": 8, "r_split": 4.0},  # the quick study's
])
def test_paper_at_H0_is_si_at_H0_sqrt_4pi(cfg):
    """200 steps: positions within 1e-10 a, stresses within 1e-9 (relative), moments x sqrt(4 pi)."""
    paper = simcore.run({**RUN, **cfg, "force_convention": "paper"})
    si = simcore.run({**RUN, **cfg, "H0": 1.0e5 * math.sqrt(FOUR_PI)})
    assert paper.attrs["force_convention"] == "paper" and si.attrs["force_convention"] == "si"
    p = make_params(RUN)
    d = minimum_image(paper["position"].values - si["position"].values, p.h)
    assert np.abs(d).max() / p.a < 1e-10
    moved = minimum_image(paper["position"].values[-1] - paper["position"].values[0], p.h)
    assert np.abs(moved).max() > 0.1 * p.a  # the runs did move
    assert paper["n_pinned_top"].values[-1] > 0 and paper["n_pinned_bottom"].values[-1] > 0
    for name in STRESSES + ("profile_stress", "profile_velocity_x"):
        assert rel_err(paper[name].values, si[name].values) < 1e-9, name
    assert np.abs(paper["stress"].values).max() > 10.0  # Pa: forces were measured
    for name in ("c", "n_chains", "n_spanning", "n_load_paths", "profile_particles"):
        np.testing.assert_array_equal(paper[name].values, si[name].values, err_msg=name)
    assert rel_err(paper["moment"].values * math.sqrt(FOUR_PI), si["moment"].values) < 1e-9


def test_paper_is_a_change_of_the_force_and_time_units():
    si, paper = make_params({}), make_params({"force_convention": "paper"})
    s_si, s_paper = Scales(si), Scales(paper)
    assert s_paper.force == pytest.approx(FOUR_PI * s_si.force, rel=1e-15)
    assert s_paper.time == pytest.approx(s_si.time / FOUR_PI, rel=1e-15)
    assert s_paper.moment == s_si.moment and s_paper.length == s_si.length
    assert paper.F0 == pytest.approx(FOUR_PI * si.F0, rel=1e-15)
    c_si, c_paper = make_consts(si, np.float64), make_consts(paper, np.float64)
    assert c_paper.dt == pytest.approx(FOUR_PI * c_si.dt, rel=1e-15)
    for field in ("beta", "q", "k", "rc2", "h", "gamma"):  # gamma: 0 at the default shear rate
        assert getattr(c_paper, field) == getattr(c_si, field), field


def test_paper_forces_are_4pi_the_reference_and_the_moments_unchanged():
    p = make_params({"N": 300, "force_convention": "paper"})
    pos = random_positions(p, seed=4)
    m, f = first_evaluation(backend_for(pos, N=300, force_convention="paper"))
    s = Scales(p)
    m_ref = reference.moments(p, pos * p.a, p.dipole_iterations)
    f_si = reference.forces(make_params({"N": 300}), pos * p.a, m_ref)
    assert rel_err(m * s.moment, m_ref) < 1e-12
    assert rel_err(f * s.force, FOUR_PI * f_si) < 1e-11
    assert rel_err(f * s.force, reference.forces(p, pos * p.a, m_ref)) < 1e-11


def test_paper_with_the_printed_eq15_is_refused_by_name():
    with pytest.raises(ConfigError, match="force_convention") as info:
        make_params({"force_convention": "paper", "repulsion_Q": "paper_eq15"})
    assert info.value.key == "force_convention" and "twice" in str(info.value)
    with pytest.raises(ConfigError, match="force_convention"):
        make_params({"force_convention": "cgs"})
    make_params({"force_convention": "si", "repulsion_Q": "paper_eq15"})  # as before


def test_time_scales_shrink_by_4pi():
    base = {"dt": 4.0e-7}
    paper = {"force_convention": "paper"}
    assert timescales.magnetic_time(paper) == pytest.approx(timescales.magnetic_time({}) / FOUR_PI, rel=1e-14)
    assert timescales.contact_time(paper) == pytest.approx(timescales.contact_time({}) / FOUR_PI, rel=1e-14)
    # the same factor as the printed Eq. 15's stiffer contacts
    assert timescales.contact_time(paper) == pytest.approx(
        timescales.contact_time({"repulsion_Q": "paper_eq15"}), rel=1e-14)
    assert timescales.scaled_dt(paper, base) == pytest.approx(4.0e-7 / FOUR_PI, rel=1e-14)
    assert timescales.aligned_dt(paper, base) == pytest.approx(4.0e-7 / 13, rel=1e-14)
    assert timescales.aligned_dt({}, base) == 4.0e-7


def test_reference_stresses_scale_by_4pi():
    si, paper = make_params({}), make_params({"force_convention": "paper"})
    assert point_dipole_stress(paper) == pytest.approx(FOUR_PI * point_dipole_stress(si), rel=1e-14)
    lat_si, lat_paper = ChainLattice(si, n_per_chain=6), ChainLattice(paper, n_per_chain=6)
    for strain in (0.1, 0.39):
        a, b = lat_si.stresses(strain), lat_paper.stresses(strain)
        assert b == pytest.approx(tuple(FOUR_PI * x for x in a), rel=1e-12)
    np.testing.assert_allclose(lat_paper.moments(0.3), lat_si.moments(0.3), rtol=1e-14)
