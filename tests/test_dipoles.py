"""Mutual-dipole solvers: Jacobi to a tolerance, conjugate gradients, divergence guard."""

import numpy as np
import pytest

import reference
import simcore
from helpers import backend_for, first_evaluation, random_positions, rel_err
from simcore.params import make_params
from simcore.units import Scales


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
    from simcore.analysis import spectral_radius

    cfg = {"N": 2, "phi": 0.001}
    p = make_params(cfg)
    h = p.h
    pos = np.array([[h / 2, h / 2 - p.a, h / 2], [h / 2, h / 2 + p.a, h / 2]])
    rho, _ = spectral_radius(cfg, pos, tol=1e-12)
    assert rho == pytest.approx(p.chi_eff / 12, rel=1e-6)


def test_spectral_radius_flags_the_dense_chain():
    from simcore.analysis import spectral_radius

    pos, cfg = dense_chain()
    rho, _ = spectral_radius(cfg, pos * 3.5e-6)
    assert rho > 1
