"""Mutual-dipole solvers: Jacobi to a tolerance, conjugate gradients, divergence guard."""

import numpy as np
import pytest

import reference
import simcore
from helpers import backend_for, first_evaluation, random_positions
from simcore.model.params import make_params
from simcore.testing import rel_err
from simcore.model.units import Scales


@pytest.fixture(scope="module")
def state():
    p = make_params({"N": 300})
    return p, random_positions(p, seed=7)


def converged_reference(p, pos):
    return reference.moments(p, pos * p.a, 400)


@pytest.mark.parametrize("solver", ["jacobi", "cg"])
def test_solvers_reach_the_converged_moments(state, solver):
    p, pos = state
    cfg = {"N": 300, "dipole_solver": solver, "dipole_tolerance": 1e-12, "dipole_iterations": 400}
    be = backend_for(pos, **cfg)
    m = first_evaluation(be)[0]
    m_ref = converged_reference(p, pos)
    assert rel_err(m * Scales(p).moment, m_ref) < 1e-10
    if solver == "cg":
        assert be.sweeps < 40  # CG needs far fewer products than Jacobi sweeps here


def test_three_sweeps_error_against_converged(state):
    # the paper's 3 sweeps: small but non-zero error against the converged moments
    p, pos = state
    m3 = first_evaluation(backend_for(pos, N=300))[0] * Scales(p).moment
    err = rel_err(m3, converged_reference(p, pos))
    assert 1e-6 < err < 0.2


def test_tolerance_that_cannot_be_met_is_reported(state):
    _, pos = state
    be = backend_for(pos, N=300, dipole_tolerance=1e-14, dipole_iterations=4)
    with pytest.raises(simcore.SimulationError, match="did not reach"):
        be.begin_step()


def dense_chain():
    """A line of particles 1.2a apart along the field: beta T has spectral radius > 1."""
    cfg = {"N": 12, "phi": 0.002}
    h = make_params(cfg).h / 3.5e-6
    pos = np.zeros((12, 3)) + h / 2
    pos[:, 1] = h / 2 + 1.2 * (np.arange(12) - 5.5)
    return pos, cfg


def test_diverging_sweeps_stop_with_a_clear_error():
    pos, cfg = dense_chain()
    be = backend_for(pos, dipole_iterations=30, **cfg)
    with pytest.raises(simcore.SimulationError, match="diverge"):
        be.begin_step()


def test_cg_refuses_an_indefinite_system():
    pos, cfg = dense_chain()
    be = backend_for(pos, dipole_solver="cg", dipole_tolerance=1e-10, dipole_iterations=100, **cfg)
    with pytest.raises(simcore.SimulationError, match="positive definite"):
        be.begin_step()


def test_spectral_radius_of_two_spheres_is_analytic():
    # along the field: beta T on the pair has eigenvalues +-chi_eff/12 (y) and -+chi_eff/24 (x, z)
    from simcore.measure.analysis import spectral_radius

    cfg = {"N": 2, "phi": 0.001}
    p = make_params(cfg)
    h = p.h
    pos = np.array([[h / 2, h / 2 - p.a, h / 2], [h / 2, h / 2 + p.a, h / 2]])
    rho, _ = spectral_radius(cfg, pos, tol=1e-12)
    assert rho == pytest.approx(p.chi_eff / 12, rel=1e-6)


def test_spectral_radius_flags_the_dense_chain():
    from simcore.measure.analysis import spectral_radius

    pos, cfg = dense_chain()
    rho, _ = spectral_radius(cfg, pos * 3.5e-6)
    assert rho > 1


def test_divergence_guard_ignores_rounding_of_the_precision():
    from simcore.backends.guard import sweep_grew

    # a float32 warm start near convergence: the change moves at the rounding level of ||m|| = 3.3
    assert not sweep_grew(3.94e-9, 1.19e-7, 3.3, np.float32)
    assert sweep_grew(3.94e-9, 1.19e-7, 3.3, np.float64)  # far above float64 rounding: growth
    assert sweep_grew(1e-3, 2e-3, 3.3, np.float32)  # real growth in either precision
    assert not sweep_grew(None, 2e-3, 3.3) and not sweep_grew(2e-3, 1e-3, 3.3)


def test_float32_warm_sweeps_near_convergence_run_on():
    # found by the property test of test_studies.py: 11 dilute particles, float32, 3 warm sweeps;
    # the guard once read the float32 rounding of the sweep change as divergence at step 1
    pos = np.array([[9.14257294, 14.27831433, 2.95628239], [7.05873858, 6.94252144, 7.9746127],
                    [2.06768426, 14.36505581, 0.11746241], [2.75331647, 9.88931687, 8.37832837],
                    [8.40955351, 4.30130683, 14.33039897], [14.36873642, 13.517523, 4.31217506],
                    [15.22403992, 5.87820079, 6.29871217], [8.25480545, 14.72362081, 15.82691786],
                    [5.29550939, 3.62679762, 1.78500703], [5.4890493, 4.6027014, 9.51336869],
                    [3.94380255, 8.37347594, 2.18958914]])
    cfg = dict(N=11, phi=0.01079401874049761, H0=5e4, shear_rate=1258.75, k_rep=15.0, cutoff=6.0,
               precision="float32", moment_init="warm", backend="cpu", dt=1.6e-6, t_end=3.2e-6,
               metrics_every=1)
    ds = simcore.run(cfg, (pos * 3.5e-6, np.zeros(11, np.int8)), progress=False)
    assert np.isfinite(ds["stress"].values).all() and ds.sizes["time"] == 3
