"""The multirate far field (far_every > 1) against the all-pairs reference.

The scheme (simcore/backends/cpu/backend.py): at a far evaluation at x_0 the moments
m_0 come from the whole list; the pairs closer than r_split at x_0 form the
near set S, and the far field H_far,i = sum_{j not in S} H(r_ij(x_0); m_0,j)
and the far force F_far,i = sum_{j not in S} F_ij(x_0, m_0) are held. A later
evaluation at x solves m = C_p (H0 y + H_far + sum_{j in S} H(r_ij(x); m_j))
and returns F = sum_{j in S} F_ij(x, m) + F_far. The reference below builds
exactly that from tests/reference.py, in SI, with no lists and no numba.
"""

import numpy as np
import pytest

import reference
from helpers import backend_for, first_evaluation, random_positions
from simcore.backends.cpu.backend import CPUBackend
from simcore.measure.metrics import gap_volume, sample
from simcore.model.params import ConfigError, make_params
from simcore.testing import rel_err
from simcore.model.units import Scales

CFG = {"N": 300, "shear_rate": 500.0, "dt": 4e-7, "far_every": 4, "r_split": 3.0}


def test_a_far_evaluation_equals_the_full_one():
    # near + far is every pair once: equal to the plain evaluation to rounding
    p = make_params(CFG)
    pos = random_positions(p, seed=3)
    m1, f1 = first_evaluation(backend_for(pos, **{**CFG, "far_every": 1}))
    m4, f4 = first_evaluation(backend_for(pos, **CFG))
    assert rel_err(m4, m1) == 0.0  # the same sweeps over the same list
    assert rel_err(f4, f1) < 1e-13


@pytest.mark.parametrize("cfg", [
    {},                                                   # 3 cold sweeps
    {"moment_init": "warm", "dipole_iterations": 1},      # the quick study's sweep
    {"r_split": 4.0, "far_every": 2},
])
def test_near_evaluations_hold_the_far_part(cfg):
    cfg = {**CFG, **cfg}
    p = make_params(cfg)
    s = Scales(p)
    be = backend_for(random_positions(p, seed=7), **cfg)
    x0 = be.state()[0] * p.a
    be.begin_step()                       # step 0: far evaluation at x0
    m0 = be.moments() * s.moment
    be.finish_step()
    be.begin_step()                       # step 1: near evaluation at x1
    x1 = be.state()[0] * p.a
    m1, f1 = be.moments() * s.moment, be.forces() * s.force

    r0 = reference.distances(p, x0)
    near = r0 < p.r_split * p.a
    far = ~near
    # the far step's moments: the full solve (cold also for warm: nothing to start from yet)
    m0_ref = reference.moments(p, x0, p.dipole_iterations)
    assert rel_err(m0, m0_ref) < 1e-12
    h_far = reference.field(p, x0, m0_ref, far)
    f_far = reference.forces(p, x0, m0_ref, far)
    # step 1 (the predictor of step 0 also ran warm sweeps: follow the backend's chain of starts)
    if p.moment_init == "warm":
        # the predictor stage of step 0 did one near evaluation at x~ from m0; its moments
        # started step 1's sweeps. Rebuild them: x~ = x0 + dt v(x0).
        m_start = _predictor_moments(p, x0, m0_ref, near, h_far)
        m1_ref = reference.moments(p, x1, p.dipole_iterations, m_start=m_start, pairs=near, held_field=h_far)
    else:
        m1_ref = reference.moments(p, x1, p.dipole_iterations, pairs=near, held_field=h_far)
    f1_ref = reference.forces(p, x1, m1_ref, near) + f_far
    assert rel_err(m1, m1_ref) < 1e-10
    assert rel_err(f1, f1_ref) < 1e-10
    # and the held part matters: the plain evaluation at x1 differs by far more than rounding
    plain = first_evaluation(backend_for(x1 / p.a, **{**cfg, "far_every": 1}))[1] * s.force
    assert rel_err(f1, plain) > 1e-8
    # the bulk stress of the sample is the virial of these forces, the held far force included
    V = gap_volume(p)
    scale = np.sum(np.abs(x1[:, 1] * f1_ref[:, 0])) / V
    bulk = sample(p, be)["stress_bulk"]
    assert abs(bulk + np.sum(x1[:, 1] * f1_ref[:, 0]) / V) <= 1e-9 * scale
    near_only = -np.sum(x1[:, 1] * reference.forces(p, x1, m1_ref, near)[:, 0]) / V
    assert abs(bulk - near_only) > 1e-6 * scale


def _predictor_moments(p, x0, m0, near, h_far):
    """Moments of the predictor stage of step 0 (the warm start of step 1), by the reference.

    x~ = x0 + dt v, v = F / (6 pi eta a) + shear_rate y x_hat (Eq. 18, free particles).
    """
    v = reference.forces(p, x0, m0) / (6 * np.pi * p.eta * p.a)
    v[:, 0] += p.shear_rate * x0[:, 1]
    xp = x0 + p.dt * v
    xp[:, [0, 2]] %= p.h
    return reference.moments(p, xp, p.dipole_iterations, m_start=m0, pairs=near, held_field=h_far)


def test_resume_of_a_multirate_run_is_bit_identical():
    # a checkpoint between two far evaluations carries the held far part and the near list
    cfg = {**CFG, "far_every": 3, "moment_init": "warm", "dipole_iterations": 1}
    p = make_params(cfg)
    pos = random_positions(p, seed=5)
    whole = backend_for(pos, **cfg)
    part = backend_for(pos, **cfg)
    for _ in range(4):
        part.begin_step()
        part.finish_step()
    resumed = CPUBackend.restore(p, np.float64, part.checkpoint_state())
    resumed.step_index = part.step_index
    for be, n in ((whole, 9), (resumed, 5)):
        for _ in range(n):
            be.begin_step()
            be.finish_step()
    np.testing.assert_array_equal(whole.state()[0], resumed.state()[0])
    np.testing.assert_array_equal(whole.moments(), resumed.moments())


def test_cg_solves_the_near_system_with_the_held_field():
    # a near evaluation solves (I - beta T_near) m = y + beta h_far: one more sweep of the
    # near list with the held field gives m back (CG once took y alone as the right-hand side
    # and could not converge)
    from simcore.backends.cpu import kernels

    cfg = {**CFG, "dipole_solver": "cg", "dipole_tolerance": 1e-10, "dipole_iterations": 200}
    p = make_params(cfg)
    be = backend_for(random_positions(p, seed=7), **cfg)
    be.begin_step()
    be.finish_step()
    be.begin_step()  # a near evaluation
    far, m = be.far, be._m
    again = np.empty_like(m)
    kernels.dipole_sweep(far["start"], far["index"], be.near_geom, m, again, be.c, be.bufs, be.near_win,
                         far["h_far"])
    assert np.abs(again - m).max() < 1e-8
    assert be.c.beta * np.abs(far["h_far"]).max() > 0.01  # the held field is not negligible


def test_float32_multirate_agrees_with_float64():
    p = make_params(CFG)
    pos = random_positions(p, seed=9)
    out = []
    for dtype in (np.float64, np.float32):
        be = backend_for(pos, dtype, **CFG)
        for _ in range(3):
            be.begin_step()
            be.finish_step()
        be.begin_step()
        out.append(be.forces())
    assert rel_err(out[1], out[0]) < 1e-4


def test_bad_split_radius_is_refused_by_name():
    with pytest.raises(ConfigError, match="r_split"):
        make_params({"far_every": 2, "r_split": 8.0, "cutoff": 8.0})
    with pytest.raises(ConfigError, match="far_every"):
        make_params({"far_every": 0})
    make_params({"far_every": 1, "r_split": 9.0})  # unused without multirate: accepted
